"""The same lz4 work done by two roslz4s, to compare them (test/unit/plumbing/test_lz4_stream.py).

:func:`outcomes` runs cases through a roslz4-like module: streams compressed piece by
piece, streams decompressed whole and fed in pieces (damaged ones too), calls after the
end. :func:`write_bag` writes the same lz4 bag with whichever roslz4 rosbag imports.
``python3 -m lab3_testing.lz4_checks`` runs both with the machine's own roslz4 (the
compiled one): the cases come pickled on stdin, the outcomes go pickled to stdout;
``--bag PATH`` writes the bag instead.
"""
import hashlib
import pickle
import random
import sys

# Pieces of a stream fed to a decompressor: not a multiple of any block or header size.
FEED = 4093


def _data(rng: random.Random, size: int, compressible: bool) -> bytes:
    if not compressible:
        return bytes(rng.getrandbits(8) for _ in range(size))
    runs = b''.join(bytes([rng.randrange(8)]) * rng.randrange(1, 20) for _ in range(size // 8))
    return (runs * 2)[:size]


def streams() -> list:
    """Return the streams to compress, each a list of pieces (seeded, a few MB in all)."""
    rng = random.Random(11)
    mib = 1 << 20
    whole = [[], [b'x' * 100]] + [[_data(rng, size, True)] for size in (mib - 1, mib, mib + 1)]
    stored = [[_data(rng, 300000, False)]]   # incompressible: blocks stored as they are
    pieces = []
    for _ in range(600):
        pieces.append(_data(rng, rng.randrange(1, 6000), rng.random() < 0.8))
    return whole + stored + [pieces]


def damaged(stream: bytes) -> list:
    """Return cut, extended and bit-flipped copies of a compressed stream."""
    rng = random.Random(12)
    copies = [stream, stream[:6], stream[:len(stream) // 2], stream[:-1], stream[:-4],
              stream[:-5], stream[:-8], stream + b'xyz', stream + stream]
    for position in [4, 5, 6, 7, 8, 10] + [rng.randrange(len(stream)) for _ in range(24)]:
        copy = bytearray(stream)
        copy[position] ^= 1 << rng.randrange(8)
        copies.append(bytes(copy))
    return copies


def _digest(data: bytes) -> str:
    return '%d bytes %s' % (len(data), hashlib.sha1(data).hexdigest())


def _try(call) -> str:
    try:
        return _digest(call())
    except Exception as err:  # what each raises is what is compared
        return '%s: %s' % (type(err).__name__, err)


def _fed(lz4, data: bytes) -> str:
    decompressor = lz4.LZ4Decompressor()
    out = []
    for start in range(0, len(data), FEED):
        try:
            out.append(decompressor.decompress(data[start:start + FEED]))
        except Exception as err:
            return '%s: %s after %s' % (type(err).__name__, err, _digest(b''.join(out)))
    return _digest(b''.join(out))


def outcomes(lz4, cases: dict) -> dict:
    """Run ``cases`` (``streams`` and ``damaged``) through the roslz4-like module ``lz4``."""
    out = {}
    for index, pieces in enumerate(cases['streams']):
        compressor = lz4.LZ4Compressor()
        written = [compressor.compress(piece) for piece in pieces] + [compressor.flush()]
        out['stream %d' % index] = [_digest(part) for part in written]
    for index, data in enumerate(cases['damaged']):
        out['decompress %d' % index] = _try(lambda: lz4.decompress(data))
        out['fed %d' % index] = _fed(lz4, data)
    compressor = lz4.LZ4Compressor()
    compressor.compress(b'a')
    compressor.flush()
    out['compress after the end'] = [_try(lambda: compressor.compress(b'')),
                                     _try(lambda: compressor.compress(b'b')),
                                     _try(compressor.flush)]
    decompressor = lz4.LZ4Decompressor()
    decompressor.decompress(lz4.compress(b'abc'))
    out['decompress after the end'] = [_try(lambda: decompressor.decompress(b'')),
                                       _try(lambda: decompressor.decompress(b'x'))]
    return out


def write_bag(path: str) -> None:
    """Write an lz4 bag of several chunks, the same each time, with rosbag."""
    import genpy
    import rosbag
    from std_msgs.msg import String

    rng = random.Random(13)
    with rosbag.Bag(path, 'w', compression='lz4', chunk_threshold=64 * 1024) as bag:
        for index in range(3000):
            text = ''.join(rng.choice('abcdefgh ') for _ in range(rng.randrange(200)))
            bag.write('/text', String(text), genpy.Time(1000 + index // 100, index % 100))


def main() -> None:
    """Run the cases (or write the bag) with the machine's compiled roslz4."""
    import roslz4
    assert hasattr(roslz4, '_roslz4'), roslz4.__file__   # not the Noetic lane's stand-in
    if sys.argv[1:2] == ['--bag']:
        write_bag(sys.argv[2])
        return
    cases = pickle.load(sys.stdin.buffer)
    pickle.dump(outcomes(roslz4, cases), sys.stdout.buffer)


if __name__ == '__main__':
    main()
