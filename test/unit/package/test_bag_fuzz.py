"""A sample of the bag fuzz test (make fuzz runs 1000): damaged bags, never a traceback.

The runs are test/bagfuzz.py's first seeds, so every base bag (none, bz2, lz4, without an
index, left open by a killed recorder, the real recording when present) meets every kind
of damage; two more go through the script as a user runs it.
"""
import sys

# test/ is on the path (conftest.py): make fuzz's script, sampled here.
import bagfuzz

SAMPLE = 144  # four runs of each (base, kind) pair with six bases


def test_a_sample_of_damaged_bags_ends_well(tmp_path):
    results = bagfuzz.fuzz(SAMPLE, executable=2, timeout=30.0, work=str(tmp_path))
    failures = [line for line in bagfuzz.summary(results, 30.0) if 'FAILED' in line]
    assert failures == []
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
