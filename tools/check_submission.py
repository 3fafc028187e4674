#!/usr/bin/env python3
"""Check a submission archive against the assignment's submission checklist.

Usage: python3 tools/check_submission.py [ARCHIVE]   (default: ./<package>.zip)

The checklist and the checks are lab3_0036465831.reporting.submission's: exactly one
folder, the Catkin package lab3_<JMBAG>, with every file the assignment's submission
section lists, what the package needs to build and run, and nothing else. Each problem is
printed on its own line naming the item; the exit status is 1 if any.
"""
import argparse
import sys

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import package_info
from lab3_0036465831.reporting.submission import check_archive


def main(argv=None):
    """Check the archive named on the command line; print one line per problem."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('archive', nargs='?', help='the zip (default: ./<package>.zip)')
    parser.add_argument('--no-bag-topics', action='store_true',
                        help='do not open the bags to check their topics')
    args = parser.parse_args(argv)
    try:
        path = args.archive or '%s.zip' % package_info.package_name('package.xml')
        problems, count, top = check_archive(path, not args.no_bag_topics)
    except Lab3Error as err:
        print('check_submission: %s' % err, file=sys.stderr)
        return 1
    for line in problems:
        print(line)
    if problems:
        print('check_submission: %s: %d problem(s) in %d files' % (path, len(problems), count),
              file=sys.stderr)
        return 1
    print('%s: OK, package %s, %d files, every checklist item present, nothing extra'
          % (path, top, count))
    return 0


if __name__ == '__main__':
    sys.exit(main())
