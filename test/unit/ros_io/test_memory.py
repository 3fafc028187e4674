"""memory: large blocks keep their own mappings after a large block was freed (glibc)."""
import subprocess
import sys

import pytest

# A child allocates 4 MiB, frees it, allocates 4 MiB again, and says whether the second
# block got a mapping of its own (it is then returned to the system when freed).
PROBE = '''
import sys
from lab3_0036465831.ros_io.memory import keep_large_blocks_mapped

def mappings():
    with open('/proc/self/maps') as maps:
        return sum(1 for _ in maps)

if sys.argv[1] == 'fixed':
    assert keep_large_blocks_mapped()
first = bytearray(4 << 20)
del first
before = mappings()
second = bytearray(4 << 20)
print(mappings() > before)
'''


def _second_block_mapped(mode):
    result = subprocess.run([sys.executable, '-c', PROBE, mode], stdout=subprocess.PIPE,
                            universal_newlines=True, check=True, timeout=60)
    return result.stdout.strip() == 'True'


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='glibc and /proc only')
def test_large_blocks_keep_their_own_mappings():
    assert _second_block_mapped('fixed')


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='glibc and /proc only')
def test_without_it_glibc_takes_the_second_block_from_the_heap():
    # The behaviour the setting undoes: a freed large block raised the threshold.
    assert not _second_block_mapped('default')
