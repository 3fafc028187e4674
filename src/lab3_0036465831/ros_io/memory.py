"""Flat resident memory for a node that publishes ever larger messages (glibc).

glibc serves a large allocation (128 KiB and more at first) with its own mmap, returned to
the system when freed; but freeing one raises that threshold to the block's size (up to
32 MiB), so that the next large blocks come from the heap, where they stay. A node that
serialises a growing map marker for every scan, replay after replay, then gains some MiB
of resident memory every few replays (measured: +24 % from the 3rd to the 20th replay of a
bag, and still growing). A fixed threshold stops the adjustment: memory stays flat.
"""
import ctypes

_M_MMAP_THRESHOLD = -3  # mallopt's parameter number (malloc.h)
MMAP_THRESHOLD = 128 * 1024  # bytes: glibc's own starting value


def keep_large_blocks_mapped(threshold: int = MMAP_THRESHOLD) -> bool:
    """Serve every allocation of ``threshold`` bytes or more with its own mapping.

    Returns:
        Whether the C library took the setting (False where it is not glibc).
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    return mallopt(_M_MMAP_THRESHOLD, int(threshold)) == 1
