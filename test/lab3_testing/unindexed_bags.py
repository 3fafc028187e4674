"""Bags left without an index, made the ways recorders leave them, and what rosbag reads.

Test plumbing for bag_recover.py. The complete bags are written with rosbag
(test/lab3_testing/bagsurgery.py); the unindexed ones are cut from them with bagsurgery's
own record walker, or written record by record from the bag format 2.0 spec, as the C++
recorder lays them out (one connection per publisher). Nothing here uses the package's
reader of the format: the references are what rosbag reads of the complete bag.
"""
import bz2
import struct
from typing import List, NamedTuple

import rosbag

from lab3_testing import bagsurgery as surgery

VERSION_LINE = b'#ROSBAG V2.0\n'


class Read(NamedTuple):
    """One message as rosbag reads it: topic, serialized bytes, time, connection header."""

    topic: str
    data: bytes
    time_ns: int
    header: dict
    end: int  # where its record ends in the file (its chunk's end if compressed)


def rosbag_messages(path: str) -> List[Read]:
    """Every message of an indexed bag, in file order, as rosbag reads it raw."""
    with open(path, 'rb') as f:
        buf = f.read()
    read = []
    with rosbag.Bag(path) as bag:
        for topic, raw, t, header in bag.read_messages(raw=True, return_connection_header=True):
            chunk = surgery.read_record(buf, raw[3][0])
            end = chunk.end
            if chunk.field(b'compression').value == b'none':
                end = surgery.read_record(buf, chunk.data_pos + raw[3][1]).end
            read.append(Read(topic, raw[1], t.to_nsec(), dict(header), end))
    return sorted(read, key=lambda message: message.end)


def complete(path: str, compression: str = 'none', chunk_threshold: int = 8192,
             seconds: float = 6.0):
    """A chase bag of many chunks: (its path, its bytes, its layout as rosbag reads it)."""
    surgery.write_chase_bag(path, compression, seconds=seconds, chunk_threshold=chunk_threshold)
    with open(path, 'rb') as f:
        buf = bytearray(f.read())
    return path, buf, surgery.layout(path)


def compressed_open_chunk(buf: bytearray, layout: surgery.Layout, compression: str,
                          first_open: int = 2) -> bytes:
    """The (uncompressed) bag without its index, its chunks from ``first_open`` on made one
    open chunk, compressed as rosbag compresses (lz4 in blocks of 1 MiB; bz2 here in blocks
    of 100 kB): a cut stream then still decompresses in part, as a recorder's does once its
    open chunk outgrows a block."""
    chunk = layout.chunks[first_open]
    data = b''.join(bytes(buf[chunk.data_pos:chunk.end]) for chunk in layout.chunks[first_open:])
    if compression == 'bz2':
        compressor = bz2.BZ2Compressor(1)
    else:
        import roslz4
        compressor = roslz4.LZ4Compressor()
    stream = compressor.compress(data) + compressor.flush()
    header = surgery.encode_fields([(b'compression', compression.encode()), (b'op', b'\x05'),
                                    (b'size', struct.pack('<I', 0))])
    opened = struct.pack('<I', len(header)) + header + struct.pack('<I', 0)
    return bytes(surgery.drop_index(buf, layout)[:chunk.pos]) + opened + stream


def file_header() -> bytes:
    """The version line and a file header with index_pos 0, padded as the C++ recorder pads."""
    fields = [(b'chunk_count', struct.pack('<I', 0)), (b'conn_count', struct.pack('<I', 0)),
              (b'index_pos', struct.pack('<Q', 0)), (b'op', b'\x03')]
    header = surgery.encode_fields(fields)
    padding = 4096 - 8 - len(header) - len(VERSION_LINE)
    return (VERSION_LINE + struct.pack('<I', len(header)) + header
            + struct.pack('<I', padding) + b' ' * padding)


def connection(conn: int, header: dict) -> bytes:
    """A connection record of ``header`` (names and values as text)."""
    fields = [(name.encode(), value.encode()) for name, value in sorted(header.items())]
    return surgery.encode_record([(b'conn', struct.pack('<I', conn)), (b'op', b'\x07'),
                                  (b'topic', header['topic'].encode())],
                                 surgery.encode_fields(fields))


def message(conn: int, time_ns: int, data: bytes) -> bytes:
    """A message data record, its header fields in the C++ recorder's order."""
    return surgery.encode_record([(b'conn', struct.pack('<I', conn)), (b'op', b'\x02'),
                                  (b'time', struct.pack('<II', *divmod(time_ns, 10**9)))],
                                 data)


def left_open(records: List[bytes]) -> bytes:
    """A recording the C++ recorder left with its first chunk open, holding ``records``."""
    header = surgery.encode_fields([(b'compression', b'none'), (b'op', b'\x05'),
                                    (b'size', struct.pack('<I', 0))])
    return (file_header() + struct.pack('<I', len(header)) + header + struct.pack('<I', 0)
            + b''.join(records))
