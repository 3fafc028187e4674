"""roslz4's interface and stream, built on PyPI's ``lz4.frame``, for the Noetic lane.

roslz4 (what rosbag compresses lz4 chunks with) is a compiled module, built here for the
machine's own Python only. The Noetic lane of make test runs another Python: it links this
file in as ``roslz4`` on that Python's path alone (tools/noetic_lane.sh), so that rosbag
reads and writes lz4 chunks there too. test/unit/plumbing/test_lz4_stream.py checks it
against the machine's roslz4: the same bytes written, the same bytes read or errors raised.

roslz4 writes one kind of LZ4 frame: independent blocks of at most 1 MiB, a content
checksum, no content size, no block checksums, no dictionary; each block compressed at
the fast level, or stored when it does not shrink. ``lz4.frame`` writes the same frame
with those options. roslz4 reads only that kind, and only whole pieces: a block is decoded
when all of it is there, the checksum checked when its four bytes are, and what follows
the frame's end is ignored. The decompressor here hands ``lz4.frame`` its input in those
pieces, returns their output when roslz4 would, and raises roslz4's errors.
"""
import struct

import lz4.frame

_MAGIC = b'\x04\x22\x4d\x18'
_HEADER_SIZE = 7
# FLG: version 1, independent blocks, content checksum. BD: the block size id in bits 4-6.
_FLG = 0x64
_BLOCK_SIZE_IDS = (4, 5, 6, 7)
_BLOCK_SIZE_ID = 6   # 1 MiB, what roslz4's compressor uses
_UNCOMPRESSED = 0x80000000
_SIZE = struct.Struct('<I')


def _malformed() -> OSError:
    return OSError('malformed data to decompress')


class LZ4Compressor:
    """A stream compressor with roslz4.LZ4Compressor's interface."""

    def __init__(self) -> None:
        """Start a stream; its header is written with the first data (or at flush)."""
        self._frame = lz4.frame.LZ4FrameCompressor(
            block_size=lz4.frame.BLOCKSIZE_MAX1MB, block_linked=False,
            compression_level=0, content_checksum=True, block_checksum=False,
            auto_flush=False)
        self._started = False
        self._finished = False

    def _begin(self) -> bytes:
        if self._finished:
            raise OSError('error compressing')
        if self._started:
            return b''
        self._started = True
        return self._frame.begin()

    def compress(self, data: bytes) -> bytes:
        """Return the compressed bytes ready so far (whole blocks)."""
        if not data:
            return b''
        return self._begin() + self._frame.compress(bytes(data))

    def flush(self) -> bytes:
        """Return the rest: the last block, the end mark and the checksum."""
        head = self._begin()
        self._finished = True
        return head + self._frame.flush()


class LZ4Decompressor:
    """A stream decompressor with roslz4.LZ4Decompressor's interface and limits."""

    def __init__(self) -> None:
        """Start reading a stream."""
        self._frame = lz4.frame.LZ4FrameDecompressor()
        self._pending = b''      # input not handed over yet: an incomplete piece
        self._block_max = 0      # the header's largest block, once read
        self._held = None        # a block read but not returned yet (see decompress)
        self._broken = False     # a damaged block found at the end of the input
        self._finished = False

    def decompress(self, data: bytes) -> bytes:
        """Return what the input completes: whole blocks, nothing of a partial one.

        As roslz4 does, each call starts with room for one block and grows it while input
        is left; a block that does not fit when the input ends with it is returned by the
        next call that brings input (so is the error of a damaged one).

        Raises:
            OSError: malformed data, or input after the end of the stream.
        """
        if not data:
            return b''
        if self._finished:
            raise OSError('error decompressing')
        if self._broken:
            raise _malformed()
        room = self._block_max or _block_max(_BLOCK_SIZE_ID)
        buffer = self._pending + bytes(data)
        out = [self._held] if self._held is not None else []
        self._held = None
        position = 0
        if not self._block_max:
            if len(buffer) < _HEADER_SIZE:
                self._pending = buffer
                return b''
            self._block_max = self._check_header(buffer[:_HEADER_SIZE])
            self._decode(buffer[:_HEADER_SIZE])
            position = _HEADER_SIZE
        while position + 4 <= len(buffer):
            size = _SIZE.unpack_from(buffer, position)[0] & ~_UNCOMPRESSED
            end = position + 4 + (size or 4)   # the end mark is followed by the checksum
            if end > len(buffer):
                break
            piece, position = buffer[position:end], end
            if not size:
                # The end: lz4.frame checks the checksum; what follows is ignored.
                self._decode(piece)
                self._finished = True
                self._pending = b''
                return b''.join(out)
            written = sum(len(block) for block in out)
            try:
                block = self._decode(piece)
            except OSError:
                if room - written < self._block_max and position == len(buffer):
                    self._broken = True   # roslz4 runs out of input before it finds out
                    break
                raise
            while written + len(block) > room and position < len(buffer):
                room += room // 8 + 6
            if written + len(block) > room:
                self._held = block
                break
            out.append(block)
        self._pending = buffer[position:]
        return b''.join(out)

    def _decode(self, piece: bytes) -> bytes:
        try:
            # Room for the whole block given: lz4.frame then holds none of it back.
            return self._frame.decompress(piece, max_length=self._block_max + 1)
        except (RuntimeError, EOFError, ValueError) as err:
            raise _malformed() from err

    @staticmethod
    def _check_header(header: bytes) -> int:
        """Return the largest block size of a stream whose header roslz4 reads."""
        # roslz4 reads only the frames it writes; lz4.frame would take more kinds.
        block_size_id = (header[5] >> 4) & 0x07
        if (header[:4] != _MAGIC or header[4] != _FLG or header[5] & 0x8F
                or block_size_id not in _BLOCK_SIZE_IDS):
            raise _malformed()
        return _block_max(block_size_id)


def _block_max(block_size_id: int) -> int:
    return 1 << (8 + 2 * block_size_id)


def compress(data: bytes) -> bytes:
    """Return ``data`` as one roslz4 stream."""
    compressor = LZ4Compressor()
    return compressor.compress(data) + compressor.flush()


def decompress(data: bytes) -> bytes:
    """Return what one roslz4 stream in ``data`` decompresses to (see LZ4Decompressor)."""
    return LZ4Decompressor().decompress(data)
