"""The fuzz of bag_recover.py: damaged recordings, with an index and without.

test/bagfuzz.py's damages (``damage``, ``KINDS``) applied to its bases: those without an
index ('unindexed': a killed Python writer; 'left open': a killed ``rosbag record`` with its
last chunk open), and the indexed ones, whose damage may leave an index rosbag cannot read
(a file cut short, a damaged index: the commands send such a bag to bag_recover.py too).
Each runs through bag_recover.py's main() in this process with a deadline. A run ends one
of these ways:

- recovered: exit 0, nothing on stderr, one line on stdout, the input unchanged and beside
  it only the recovered bag, which rosbag opens and reads whole (every message, raw) with
  the messages and topics the line counts;
- refused: exit 1, one line on stderr naming the bag, nothing on stdout, nothing beside it;
- a failure: a traceback, a timeout, other output (unclear), a file left behind or
  unreadable (leftover), or the process's peak resident memory over 1 GiB (memory).
"""
import os
import random
import re
import resource
import shutil
import tempfile
import time
from typing import Callable, List, NamedTuple, Optional

from lab3_testing import bagsurgery as surgery

OUTCOMES = ('recovered', 'refused', 'traceback', 'timeout', 'unclear', 'leftover', 'memory')
FAILURES = OUTCOMES[2:]
MOST_MEMORY_KIB = 1024 * 1024
NAME = 'rec.bag.active'
_LINE = re.compile(r'bag_recover\.py: wrote (.+): (\d+) messages on (\d+) topics?, [0-9.]+ s of '
                   r'recording; left out .+')


class Result(NamedTuple):
    seed: int
    base: str
    kind: str
    outcome: str
    seconds: float
    detail: str


def classify(run: surgery.Run, bag_path: str, data: bytes) -> tuple:
    """Return (outcome, detail) of one run on ``bag_path`` (alone in its folder, ``data``)."""
    folder = os.path.dirname(bag_path)
    beside = sorted(set(os.listdir(folder)) - {NAME})
    if run.traceback is not None:
        return 'traceback', run.traceback.strip().splitlines()[-1]
    if run.timed_out:
        return 'timeout', ''
    with open(bag_path, 'rb') as f:
        if f.read() != data:
            return 'leftover', 'the input was changed'
    if run.status == 1:
        lines = run.stderr.splitlines()
        if (run.stdout or len(lines) != 1 or bag_path not in lines[0]
                or not lines[0].startswith('bag_recover.py: error: ')):
            return 'unclear', run.stderr.strip()
        if beside:
            return 'leftover', 'a refused run left %s' % ', '.join(beside)
        return 'refused', lines[0].split(': error: ', 1)[1].replace(bag_path, 'BAG')
    match = _LINE.fullmatch(run.stdout.rstrip('\n'))
    if run.status != 0 or run.stderr or match is None or '\n' in run.stdout.rstrip('\n'):
        return 'unclear', 'exit status %r: %s %s' % (run.status, run.stdout, run.stderr)
    if beside != [os.path.basename(match.group(1))]:
        return 'leftover', 'files beside the input: %s' % ', '.join(beside)
    return _read_whole(match.group(1), int(match.group(2)), int(match.group(3)))


def _read_whole(output: str, messages: int, topics: int) -> tuple:
    import rosbag
    try:
        with rosbag.Bag(output) as bag:
            read = [topic for topic, _, _ in bag.read_messages(raw=True)]
    except Exception as err:  # noqa: B902 - any failure of rosbag means unreadable
        return 'leftover', 'rosbag cannot read the output: %r' % err
    if (len(read), len(set(read))) != (messages, topics):
        return 'leftover', 'rosbag reads %d messages on %d topics, the line says %d on %d' % (
            len(read), len(set(read)), messages, topics)
    return 'recovered', ''


def run_one(main, base, kind: str, damage: Callable, seed: int, work: str,
            timeout: float) -> Result:
    """Damage a base with ``seed``, run bag_recover.py on it, classify what happened."""
    folder = os.path.join(work, 'run%d' % seed)
    os.mkdir(folder)
    bag_path = os.path.join(folder, NAME)
    data = damage(base, kind, random.Random(seed))
    with open(bag_path, 'wb') as f:
        f.write(data)
    started = time.monotonic()
    run = surgery.run_main(main, [bag_path], timeout)
    seconds = time.monotonic() - started
    outcome, detail = classify(run, bag_path, data)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB, this process's peak
    if outcome in ('recovered', 'refused') and peak > MOST_MEMORY_KIB:
        outcome, detail = 'memory', 'peak resident memory %d MiB' % (peak // 1024)
    if outcome in ('recovered', 'refused'):
        shutil.rmtree(folder)
    return Result(seed, base.name, kind, outcome, seconds, detail)


def fuzz(make_bases: Callable, damage: Callable, kinds, count: int, first_seed: int = 0,
         timeout: float = 30.0, work: Optional[str] = None) -> List[Result]:
    """Run ``count`` damaged recordings through bag_recover.py's main() in this process."""
    own_work = work is None
    work = tempfile.mkdtemp(prefix='recoverfuzz_') if own_work else os.path.join(work,
                                                                                 'recover')
    os.makedirs(work, exist_ok=True)
    results: List[Result] = []
    try:
        bases = make_bases(work)
        import bag_recover  # scripts/ is on the path: test/conftest.py, make fuzz
        for seed in range(first_seed, first_seed + count):
            base = bases[seed % len(bases)]
            kind = kinds[(seed // len(bases)) % len(kinds)]
            results.append(run_one(bag_recover.main, base, kind, damage, seed, work, timeout))
        return results
    finally:
        if own_work and not any(result.outcome in FAILURES for result in results):
            shutil.rmtree(work, ignore_errors=True)


def summary(results: List[Result], timeout: float, kinds) -> List[str]:
    """The lines ``make fuzz`` prints for bag_recover.py."""
    if not results:
        return []
    counts = {outcome: sum(r.outcome == outcome for r in results) for outcome in OUTCOMES}
    lines = ['bag_recover.py fuzz: %d damaged recordings (seeds %d-%d; bases: %s)'
             % (len(results), results[0].seed, results[-1].seed,
                ', '.join(sorted({result.base for result in results}))),
             '  recovered, rosbag reads it whole %5d' % counts['recovered'],
             '  refused with one clear line     %5d' % counts['refused'],
             '  tracebacks                      %5d' % counts['traceback'],
             '  timeouts (over %g s)            %5d' % (timeout, counts['timeout']),
             '  unclear output or exit status   %5d' % counts['unclear'],
             '  leftover or unreadable output   %5d' % counts['leftover'],
             '  over 1 GiB of memory            %5d' % counts['memory']]
    for kind in kinds:
        of_kind = [r for r in results if r.kind == kind]
        lines.append('    %-10s %4d runs: %4d recovered, %4d refused' % (
            kind, len(of_kind), sum(r.outcome == 'recovered' for r in of_kind),
            sum(r.outcome == 'refused' for r in of_kind)))
    slowest = max(results, key=lambda r: r.seconds)
    lines.append('  slowest run: %.2f s (seed %d, %s, %s); peak memory of the process: %d MiB'
                 % (slowest.seconds, slowest.seed, slowest.base, slowest.kind,
                    resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024))
    lines += ['  FAILED seed %d (%s, %s): %s: %s' % (r.seed, r.base, r.kind, r.outcome, r.detail)
              for r in results if r.outcome in FAILURES]
    return lines
