#!/usr/bin/env python3
"""Count the test cases in JUnit XML results and print the closing summary line.

Checks that pass or fail as a whole (flake8, catkin_lint, ...) count as one case each.
Exits non-zero when anything failed.
"""
import argparse
import glob
import os
import sys
import xml.etree.ElementTree as ElementTree


def count_cases(path):
    """Return (passed, failed, skipped) for one JUnit XML file."""
    passed = failed = skipped = 0
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError) as err:
        print('test_summary: unreadable result %s: %s' % (path, err), file=sys.stderr)
        return 0, 1, 0
    for case in root.iter('testcase'):
        if case.find('failure') is not None or case.find('error') is not None:
            failed += 1
        elif case.find('skipped') is not None:
            skipped += 1
        else:
            passed += 1
    if root.tag in ('testsuite', 'testsuites') and not list(root.iter('testcase')):
        # A rostest whose test node never ran reports errors on the suite only.
        failed += int(root.get('errors', 0) or 0) + int(root.get('failures', 0) or 0)
    return passed, failed, skipped


# The checks with JUnit files of their own (and their files' names in the results).
JUNIT = {'unit': 'pytest-unit.xml', 'noetic': 'pytest-noetic.xml',
         'integration': 'pytest-integration.xml', 'rostest': os.path.join('*', 'rostest-*.xml')}


def main(argv=None):
    """Print per-file counts and the summary line; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('results_dir')
    parser.add_argument('--passed-checks', default='')
    parser.add_argument('--failed-checks', default='')
    parser.add_argument('--skipped-checks', default='',
                        help='checks skipped on purpose, each NAME or NAME=WHY')
    args = parser.parse_args(argv)
    files = sorted(glob.glob(os.path.join(args.results_dir, 'pytest*.xml'))
                   + glob.glob(os.path.join(args.results_dir, '*', 'rostest-*.xml')))
    passed = failed = skipped = 0
    for path in files:
        p, f, s = count_cases(path)
        passed, failed, skipped = passed + p, failed + f, skipped + s
    checks_ok = args.passed_checks.split()
    checks_bad = args.failed_checks.split()
    checks_skipped = [name.replace('=', ' (', 1) + ')' if '=' in name else name
                      for name in args.skipped_checks.split()]
    # A check without a JUnit file of its own counts as one case; so does one whose file
    # is missing (it failed before its tests ran).
    for name in checks_ok:
        if name not in JUNIT:
            passed += 1
    for name in checks_bad:
        if name not in JUNIT or not glob.glob(os.path.join(args.results_dir, JUNIT[name])):
            failed += 1
    if checks_bad and failed == 0:
        failed = len(checks_bad)
    print('checks passed: %s' % (' '.join(checks_ok) or '-'))
    print('checks failed: %s' % (' '.join(checks_bad) or '-'))
    if checks_skipped:
        print('checks skipped: %s' % ', '.join(checks_skipped))
    print('summary: %d passed, %d failed, %d skipped%s' % (
        passed, failed, skipped,
        '; skipped on purpose: %s' % ', '.join(checks_skipped) if checks_skipped else ''))
    return 1 if (failed or checks_bad) else 0


if __name__ == '__main__':
    sys.exit(main())
