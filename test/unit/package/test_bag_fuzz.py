"""A sample of the bag fuzz test (make fuzz runs 1000): damaged bags, never a traceback.

The runs are test/bagfuzz.py's first seeds, so every base bag (none, bz2, lz4, without an
index, left open by a killed recorder, the real recording when present) meets every kind
of damage; two more go through the script as a user runs it. Then the same bases, damaged
the same ways, go through bag_recover.py. The sample runs in a fresh
interpreter, as make fuzz does, so that its peak memory is its own.
"""
import json
import os
import subprocess
import sys

# test/ is on the path (conftest.py): make fuzz's script, sampled here.
import bagfuzz
from lab3_testing.paths import REPO

SAMPLE = 72  # two runs of each (base, kind) pair with six bases
RECOVER_SAMPLE = 36  # every (base, kind) pair once, with six bases


def test_a_sample_of_damaged_bags_ends_well(tmp_path):
    report = str(tmp_path / 'fuzz.json')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(REPO, 'scripts'), os.path.join(REPO, 'test'),
         os.environ.get('PYTHONPATH', '')]))
    done = subprocess.run([sys.executable, os.path.join(REPO, 'test', 'bagfuzz.py'),
                           '--count', str(SAMPLE), '--executable', '2', '--timeout', '30',
                           '--recover-count', str(RECOVER_SAMPLE),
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
    assert outcomes.count('processed') >= 1 and outcomes.count('refused') >= 50
    pairs = {(result.base, result.kind) for result in results}
    assert len(pairs) == len({r.base for r in results}) * len(bagfuzz.KINDS)
    # Each run within its deadline (--timeout 30): a run past it is a 'timeout', not a time.
    assert 'timeout' not in outcomes
    recovered = [bagfuzz.recovery_fuzz.Result(**result) for result in found['recovered']]
    assert len(recovered) == RECOVER_SAMPLE
    outcomes = [result.outcome for result in recovered]
    assert outcomes.count('recovered') >= 5 and outcomes.count('refused') >= 15
    assert len({(r.base, r.kind) for r in recovered}) == len(
        {r.base for r in recovered}) * len(bagfuzz.KINDS)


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


def test_the_recovery_fuzz_classifies_a_half_written_output_and_a_leftover(tmp_path):
    """The driver must be able to fail: an output rosbag cannot read, a temporary file left
    behind, a line that counts other messages than the bag holds."""
    fuzz = bagfuzz.recovery_fuzz
    bag = tmp_path / fuzz.NAME
    bag.write_bytes(b'#ROSBAG V2.0\n')
    out = tmp_path / 'rec.bag'

    def half_written(argv):
        out.write_bytes(b'#ROSBAG V2.0\n')
        print('bag_recover.py: wrote %s: 3 messages on 1 topic, 1.00 s of recording; left out '
              'nothing' % out)
        return 0

    def leaving(argv):
        (tmp_path / '.rec.tmp.bag').write_bytes(b'half')
        print('bag_recover.py: error: %s is damaged' % argv[0], file=sys.stderr)
        return 1

    def raising(argv):
        raise KeyError(b'conn')

    for main, outcome in ((half_written, 'leftover'), (leaving, 'leftover'),
                          (raising, 'traceback')):
        run = bagfuzz.surgery.run_main(main, [str(bag)])
        assert fuzz.classify(run, str(bag), b'#ROSBAG V2.0\n')[0] == outcome
        for name in os.listdir(str(tmp_path)):
            if name != fuzz.NAME:
                os.remove(str(tmp_path / name))
    bagfuzz.surgery.write_chase_bag(str(out))
    run = bagfuzz.surgery.run_main(
        lambda argv: print('bag_recover.py: wrote %s: 3 messages on 1 topic, 1.00 s of '
                           'recording; left out nothing' % out), [str(bag)])
    assert fuzz.classify(run, str(bag), b'#ROSBAG V2.0\n')[0] == 'leftover'
