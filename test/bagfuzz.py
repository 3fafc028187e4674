#!/usr/bin/env python3
"""The project's fuzz test of its bag readers: process_turtle_chase.py on damaged bags.

    make fuzz FUZZ_COUNT=1000 FUZZ_FIRST_SEED=0
    (or, in the sourced workspace with scripts/ on PYTHONPATH: python3 test/bagfuzz.py
    [--count 1000] [--first-seed 0] [--executable 5] [--timeout 30] [--keep DIR])

``make fuzz`` runs it; test/unit/package/test_bag_fuzz.py runs a sample in ``make test``.

Bases (written here with rosbag, small chunks so a bag has many): a chase recording with
uncompressed, bz2 and lz4 chunks; the uncompressed one without its index (a killed
Python writer) and with its last chunk left open (a killed ``rosbag record``); and the real
recording ``../shared/data/real/turtle_tf_chase_2014-03-31.bag`` (C++ recorder) when it is
there. Kinds of damage: bits flipped, bytes overwritten, the file truncated, a run zeroed,
a record-header length field overwritten (of a record in the file or in an uncompressed
chunk), a run of bytes duplicated. Run ``i`` takes base ``i mod bases``, kind ``(i div
bases) mod kinds``, and random numbers seeded with ``i``: the same runs every time.

Each damaged bag goes through the script's main() in this process (stderr captured, a
deadline of --timeout seconds); --executable runs go through the script itself instead.
A run ends one of these ways:

- processed: exit 0, only warning lines on stderr, and a processed bag that rosbag reads
  whole and that holds the messages the script says it wrote;
- refused: exit 1, one line on stderr, an error naming the bag, nothing left behind;
- a failure: a traceback, a timeout, other output (unclear), or an output or temporary
  file left behind or unreadable.

Each bag is also read whole, every topic deserialized, with ``bagio.open_bag`` and
``read_messages`` (what make_answers.py, the benches and bag_to_map.py do): that must end
in all messages or a Lab3Error, never another exception.

rosbag's own warnings on stderr (a definition that does not match its md5sum) are allowed
beside the script's lines. No damaged bag may take the process over 1 GB of memory: the
peak of the process (the runs in it) and of the script's own runs is printed and checked.

Then --recover-count damaged bags of every base go through
bag_recover.py (test/lab3_testing/recovery_fuzz.py says how its runs end).

Prints the counts; exits 1 if any run failed.
"""
import argparse
import collections
import json
import os
import random
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, NamedTuple, Optional

from lab3_testing import bagsurgery as surgery
from lab3_testing import recovery_fuzz
from lab3_testing.paths import REAL_DATA

REAL_BAG = os.path.join(REAL_DATA, 'turtle_tf_chase_2014-03-31.bag')
KINDS = ('bits', 'overwrite', 'truncate', 'zeros', 'length', 'duplicate')
OUTCOMES = ('processed', 'refused', 'traceback', 'timeout', 'unclear', 'leftover')
FAILURES = OUTCOMES[2:]
MEMORY_LIMIT_MB = 1024
_WROTE = re.compile(r'^Wrote (\d+) messages to (.*)$', re.M)


class Base(NamedTuple):
    """A valid bag to damage, and the offsets of its length fields."""

    name: str
    data: bytes
    length_fields: List[int]


def _length_fields(buf: bytes) -> List[int]:
    """Offsets of every uint32 length in the file's records and its uncompressed chunks."""
    offsets = []
    start = len(b'#ROSBAG V2.0\n')
    stack = [(start, len(buf))]
    while stack:
        start, end = stack.pop()
        try:
            found = surgery.records(buf, start, end)
        except Exception:  # noqa: B902 - the walker stops where a cut-off bag ends
            found = []
        for record in found:
            offsets.extend([record.pos, record.data_pos - 4]
                           + [field.pos for field in record.fields])
            fields = {field.name: field.value for field in record.fields}
            if fields.get(b'op') == b'\x05' and fields.get(b'compression') == b'none':
                stack.append((record.data_pos, record.end))
    return sorted(set(offsets))


def make_bases(directory: str) -> List[Base]:
    """Write the bags to damage into ``directory``."""
    bases = []
    for compression in ('none', 'bz2', 'lz4'):
        path = surgery.write_chase_bag(os.path.join(directory, compression + '.bag'),
                                       compression)
        with open(path, 'rb') as f:
            bases.append(Base(compression, f.read(), []))
    plain = os.path.join(directory, 'none.bag')
    layout = surgery.layout(plain)
    buf = bytearray(bases[0].data)
    bases.append(Base('unindexed', bytes(surgery.drop_index(buf, layout)), []))
    bases.append(Base('left open', bytes(surgery.leave_last_chunk_open(buf, layout)), []))
    if os.path.exists(REAL_BAG):
        with open(REAL_BAG, 'rb') as f:
            bases.append(Base('real', f.read(), []))
    return [base._replace(length_fields=_length_fields(base.data)) for base in bases]


def damage(base: Base, kind: str, rng: random.Random) -> bytes:
    """Return a damaged copy of the base bag."""
    buf = bytearray(base.data)
    size = len(buf)
    if kind == 'bits':
        for _ in range(rng.randint(1, 8)):
            buf[rng.randrange(size)] ^= 1 << rng.randrange(8)
    elif kind == 'overwrite':
        start = rng.randrange(size)
        length = min(rng.randint(1, 64), size - start)
        buf[start:start + length] = bytes(rng.randrange(256) for _ in range(length))
    elif kind == 'truncate':
        del buf[rng.randrange(1, size):]
    elif kind == 'zeros':
        start = rng.randrange(size)
        length = min(rng.randint(1, 2048), size - start)
        buf[start:start + length] = bytes(length)
    elif kind == 'length':
        offset = rng.choice(base.length_fields)
        old = int.from_bytes(buf[offset:offset + 4], 'little')
        new = rng.choice([old + rng.randint(1, 16), max(0, old - rng.randint(1, 16)), 0,
                          0xffffffff, rng.randrange(1 << 32), rng.randrange(size)])
        surgery.put_u32(buf, offset, new & 0xffffffff)
    elif kind == 'duplicate':
        start = rng.randrange(size)
        run = bytes(buf[start:start + rng.randint(1, 512)])
        at = rng.randrange(size)
        buf[at:at] = run
    else:
        raise ValueError(kind)
    return bytes(buf)


class Result(NamedTuple):
    seed: int
    base: str
    kind: str
    outcome: str
    seconds: float
    detail: str
    executable: bool
    reader: str


def classify(run: surgery.Run, bag_path: str) -> tuple:
    """Return (outcome, detail) of one run on ``bag_path`` (alone in its directory)."""
    directory = os.path.dirname(bag_path)
    others = sorted(name for name in os.listdir(directory)
                    if name != os.path.basename(bag_path))
    if run.traceback is not None:
        return 'traceback', run.traceback.strip().splitlines()[-1]
    if run.timed_out:
        return 'timeout', ''
    lines = surgery.command_lines(run.stderr)
    if run.status == 0:
        if any(': warning: ' not in line for line in lines):
            return 'unclear', run.stderr.strip()
        return _check_output(run.stdout, directory, others)
    if run.status == 1:
        if len(lines) != 1 or ': error: ' not in lines[0] or bag_path not in lines[0]:
            return 'unclear', run.stderr.strip()
        if others:
            return 'leftover', 'a refused run left %s' % ', '.join(others)
        return 'refused', lines[0].split(': error: ', 1)[1].replace(bag_path, 'BAG')
    return 'unclear', 'exit status %r: %s' % (run.status, run.stderr.strip())


def _check_output(stdout: str, directory: str, others: List[str]) -> tuple:
    import rosbag
    match = _WROTE.search(stdout)
    if match is None:
        return 'unclear', 'exit 0 without the Wrote line'
    output = match.group(2)
    if others != [os.path.basename(output)]:
        return 'leftover', 'files beside the bag: %s' % ', '.join(others)
    try:
        with rosbag.Bag(output) as bag:
            counts = collections.Counter(topic for topic, _, _ in bag.read_messages())
    except Exception as err:  # noqa: B902 - any failure of rosbag means unreadable
        return 'leftover', 'rosbag cannot read the output: %r' % err
    written = int(match.group(1))
    expected = {'/chaser/pose': written // 2, '/chaser/status': written // 2}
    if dict(counts) != expected:
        return 'leftover', 'the output holds %s, the script says %d' % (dict(counts), written)
    return 'processed', ''


def run_one(main, base: Base, kind: str, seed: int, work: str, timeout: float,
            executable: bool = False) -> Result:
    """Damage a bag with ``seed``, run the script on it, classify what happened."""
    directory = os.path.join(work, 'run%d' % seed)
    os.mkdir(directory)
    bag_path = os.path.join(directory, 'chase.bag')
    with open(bag_path, 'wb') as f:
        f.write(damage(base, kind, random.Random(seed)))
    started = time.monotonic()
    if executable:
        run = _run_executable(bag_path, timeout)
    else:
        run = surgery.run_main(main, [bag_path, surgery.TARGET_TOPIC], timeout)
    seconds = time.monotonic() - started
    outcome, detail = classify(run, bag_path)
    reader = read_whole(bag_path, timeout)
    if reader.startswith('traceback'):
        outcome, detail = 'traceback', reader
    if outcome in ('processed', 'refused'):
        shutil.rmtree(directory)
    return Result(seed, base.name, kind, outcome, seconds, detail, executable,
                  reader.split(':')[0])


def read_whole(bag_path: str, timeout: float) -> str:
    """Read every message of the bag deserialized: 'read', 'refused' or 'traceback: ...'."""
    from lab3_0036465831.errors import Lab3Error
    from lab3_0036465831.ros_io import bagio

    def read(argv):
        try:
            with bagio.open_bag(argv[0]) as bag:
                for _ in bag.read_messages():
                    pass
        except Lab3Error:
            return 1
        return 0
    run = surgery.run_main(read, [bag_path], timeout)
    if run.traceback is not None:
        return 'traceback: read_messages: ' + run.traceback.strip().splitlines()[-1]
    if run.timed_out:
        return 'traceback: read_messages took over %g s' % timeout
    return 'read' if run.status == 0 else 'refused'


def _run_executable(bag_path: str, timeout: float) -> surgery.Run:
    try:
        done = subprocess.run([surgery.SCRIPT, bag_path, surgery.TARGET_TOPIC],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              universal_newlines=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return surgery.Run(None, '', '', None, True)
    trace = done.stderr if 'Traceback (most recent call last)' in done.stderr else None
    return surgery.Run(done.returncode, done.stdout, done.stderr, trace, False)


def fuzz(count: int, first_seed: int = 0, executable: int = 0, timeout: float = 30.0,
         work: Optional[str] = None) -> List[Result]:
    """Run ``count`` damaged bags in this process and ``executable`` through the script."""
    own_work = work is None
    work = work or tempfile.mkdtemp(prefix='bagfuzz_')
    try:
        bases = make_bases(work)
        import process_turtle_chase  # scripts/ is on the path: test/conftest.py, make fuzz
        main = process_turtle_chase.main
        results = []
        for seed in range(first_seed, first_seed + count + executable):
            base = bases[seed % len(bases)]
            kind = KINDS[(seed // len(bases)) % len(KINDS)]
            results.append(run_one(main, base, kind, seed, work, timeout,
                                   executable=seed >= first_seed + count))
        return results
    finally:
        if own_work and not any(r.outcome in FAILURES for r in locals().get('results', [])):
            shutil.rmtree(work, ignore_errors=True)


def peak_memory_mb() -> tuple:
    """(the peak resident memory of this process, of its largest child) in MB."""
    return tuple(resource.getrusage(who).ru_maxrss // 1024
                 for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def over_memory_limit() -> bool:
    """Whether this process or one of the script's runs went over MEMORY_LIMIT_MB."""
    return max(peak_memory_mb()) > MEMORY_LIMIT_MB


def summary(results: List[Result], timeout: float) -> List[str]:
    """The lines ``make fuzz`` prints."""
    counts: Dict[str, int] = collections.Counter(r.outcome for r in results)
    bases = sorted({r.base for r in results})
    through = sum(result.executable for result in results)
    lines = ['bag fuzz: %d damaged bags (seeds %d-%d; %d in this process, %d through the '
             'script itself)' % (len(results), results[0].seed, results[-1].seed,
                                 len(results) - through, through),
             '  bases: %s; kinds of damage: %s' % (', '.join(bases), ', '.join(KINDS)),
             '  processed, output readable    %5d' % counts['processed'],
             '  refused with one clear line   %5d' % counts['refused'],
             '  tracebacks                    %5d' % counts['traceback'],
             '  timeouts (over %g s)          %5d' % (timeout, counts['timeout']),
             '  unclear stderr or exit status %5d' % counts['unclear'],
             '  leftover or unreadable output %5d' % counts['leftover']]
    for kind in KINDS:
        of_kind = [r for r in results if r.kind == kind]
        lines.append('    %-10s %4d runs: %4d processed, %4d refused' % (
            kind, len(of_kind), sum(r.outcome == 'processed' for r in of_kind),
            sum(r.outcome == 'refused' for r in of_kind)))
    readers = collections.Counter(result.reader for result in results)
    lines.append('  read whole with bagio.read_messages: %d read, %d refused, %d tracebacks'
                 % (readers['read'], readers['refused'], readers['traceback']))
    lines.append('  peak memory: %d MB in this process, %d MB in a run of the script '
                 '(limit %d MB)' % (peak_memory_mb() + (MEMORY_LIMIT_MB,)))
    slowest = max(results, key=lambda r: r.seconds)
    lines.append('  slowest run: %.2f s (seed %d, %s, %s)'
                 % (slowest.seconds, slowest.seed, slowest.base, slowest.kind))
    for result in results:
        if result.outcome in FAILURES:
            lines.append('  FAILED seed %d (%s, %s): %s: %s' % (
                result.seed, result.base, result.kind, result.outcome, result.detail))
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--count', type=int, default=1000, help='runs in this process')
    parser.add_argument('--first-seed', type=int, default=0)
    parser.add_argument('--executable', type=int, default=5,
                        help='further runs through the script itself')
    parser.add_argument('--timeout', type=float, default=30.0, help='seconds per run')
    parser.add_argument('--recover-count', type=int, default=1000,
                        help='runs of bag_recover.py on damaged bags')
    parser.add_argument('--keep', default=None,
                        help='work in this directory and keep it (failed runs stay anyway)')
    parser.add_argument('--json', default=None, metavar='FILE',
                        help='also write the results and the peak memory to FILE')
    args = parser.parse_args(argv)
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
    results = fuzz(args.count, args.first_seed, args.executable, args.timeout, args.keep)
    for line in summary(results, args.timeout):
        print(line)
    recovered = recovery_fuzz.fuzz(make_bases, damage, KINDS, args.recover_count,
                                   args.first_seed, args.timeout, args.keep)
    for line in recovery_fuzz.summary(recovered, args.timeout, KINDS):
        print(line)
    if args.json:
        with open(args.json, 'w') as f:
            json.dump({'results': [result._asdict() for result in results],
                       'recovered': [result._asdict() for result in recovered],
                       'peak_memory_mb': peak_memory_mb()}, f)
    if over_memory_limit():
        print('  FAILED: over the memory limit')
        return 1
    return 1 if any(r.outcome in FAILURES for r in results) or any(
        r.outcome in recovery_fuzz.FAILURES for r in recovered) else 0


if __name__ == '__main__':
    sys.exit(main())
