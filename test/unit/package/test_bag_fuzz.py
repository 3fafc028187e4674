"""A sample of the bag fuzz test (make fuzz runs 1000): damaged bags, never a traceback.

The runs are test/bagfuzz.py's first seeds, so every base bag (none, bz2, lz4, without an
index, left open by a killed recorder, the real recording when present) meets every kind
of damage; two more go through the script as a user runs it. The sample runs in a fresh
interpreter, as make fuzz does, so that its peak memory is its own.
"""
import json
import os
import subprocess
import sys

# test/ is on the path (conftest.py): make fuzz's script, sampled here.
import bagfuzz
from lab3_testing.paths import REPO

SAMPLE = 144  # four runs of each (base, kind) pair with six bases


def test_a_sample_of_damaged_bags_ends_well(tmp_path):
    report = str(tmp_path / 'fuzz.json')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(REPO, 'scripts'), os.path.join(REPO, 'test'),
         os.environ.get('PYTHONPATH', '')]))
    done = subprocess.run([sys.executable, os.path.join(REPO, 'test', 'bagfuzz.py'),
                           '--count', str(SAMPLE), '--executable', '2', '--timeout', '30',
                           '--keep', str(tmp_path / 'work'), '--json', report],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, env=env, timeout=1800)
    assert done.returncode == 0, done.stdout
    with open(report) as f:
        found = json.load(f)
    results = [bagfuzz.Result(**result) for result in found['results']]
    assert len(results) == SAMPLE + 2
    assert max(found['peak_memory_mb']) <= bagfuzz.MEMORY_LIMIT_MB, done.stdout
    outcomes = [result.outcome for result in results]
    # Both ends are reached: the sample is not all refusals, nor all harmless damage.
    assert outcomes.count('processed') >= 10 and outcomes.count('refused') >= 100
    pairs = {(result.base, result.kind) for result in results}
    assert len(pairs) == len({r.base for r in results}) * len(bagfuzz.KINDS)
    assert all(result.seconds < 30.0 for result in results)


def test_the_fuzz_classifies_a_traceback_and_a_leftover(tmp_path):
    """The driver must be able to fail: a main() that raises, one that leaves a file."""
    bag = tmp_path / 'chase.bag'
    bag.write_bytes(b'#ROSBAG V2.0\n')

    def raising(argv):
        raise KeyError(b'conn')

    def leaving(argv):
        (tmp_path / '.chase_processed.bag.tmp').write_bytes(b'half')
        print('process_turtle_chase.py: error: %s is damaged' % argv[0], file=sys.stderr)
        return 1

    run = bagfuzz.surgery.run_main(raising, [str(bag), '/t'])
    assert bagfuzz.classify(run, str(bag))[0] == 'traceback'
    run = bagfuzz.surgery.run_main(leaving, [str(bag), '/t'])
    assert bagfuzz.classify(run, str(bag))[0] == 'leftover'


def test_the_memory_limit_is_checked(monkeypatch):
    """A run that took the process over 1 GB fails the fuzz."""
    monkeypatch.setattr(bagfuzz, 'peak_memory_mb', lambda: (bagfuzz.MEMORY_LIMIT_MB + 1, 0))
    assert bagfuzz.over_memory_limit()
