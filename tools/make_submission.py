#!/usr/bin/env python3
"""Build the submission archive <package>.zip from the package.

Usage: python3 tools/make_submission.py [--root DIR] [--out DIR]

The archive holds one folder, the Catkin package (lab3_<JMBAG>/), with exactly what the
assignment's submission section lists plus what the package needs to build and run
(lab3_0036465831.reporting.submission holds the checklist): the sources present in the
listed folders, the processed chase bags, the Stage exploration bag, the two
screenshots, the two RViz configurations and the answer sheet. Build trees, generated data
in data/, tests, tools and caches stay out. Writes to a temporary name and renames.
"""
import argparse
import os
import sys
import zipfile

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting.submission import build


def main(argv=None):
    """Build the archive; print where it is and what it holds."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--root', default=os.path.join(os.path.dirname(__file__), '..'),
                        help='the package folder (default: this clone)')
    parser.add_argument('--out', help='the folder to write the zip to (default: the root)')
    parser.add_argument('--list', action='store_true', help='print each file put in')
    args = parser.parse_args(argv)
    root = os.path.abspath(args.root)
    try:
        target, count = build(root, os.path.abspath(args.out or root))
    except (Lab3Error, OSError) as err:
        print('make_submission: %s' % err, file=sys.stderr)
        return 1
    if args.list:
        with zipfile.ZipFile(target) as archive:
            for info in archive.infolist():
                print('  %9d  %s' % (info.file_size, info.filename))
    print('Wrote %s (%d files, %.1f MB)'
          % (os.path.relpath(target), count, os.path.getsize(target) / 1e6))
    return 0


if __name__ == '__main__':
    sys.exit(main())
