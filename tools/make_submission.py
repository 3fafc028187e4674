#!/usr/bin/env python3
"""Build the submission archive <package>.zip from the package.

Usage: python3 tools/make_submission.py [--root DIR] [--out DIR]

The archive holds one folder, the Catkin package (lab3_<JMBAG>/), with exactly what the
assignment's submission section lists plus what the package needs to build and run
(tools/check_submission.py holds the checklist): the sources tracked by git or present
in the listed folders, the processed chase bags, the Stage exploration bag, the two
screenshots, the two RViz configurations and the answer sheet. Build trees, generated data
in data/, tests, tools and caches stay out. Writes to a temporary name and renames.
"""
import argparse
import os
import stat
import sys
import tempfile
import zipfile

import check_submission

# Folders never walked into.
SKIP_DIRS = check_submission.FORBIDDEN_DIRS | {'test', 'tools', 'bench', 'mk', '.ci'}


class SubmissionBuildError(Exception):
    """A reason the archive cannot be built."""


def package_name(root):
    """Return the package name from root/package.xml."""
    try:
        with open(os.path.join(root, 'package.xml'), encoding='utf-8') as f:
            name = check_submission.package_name_from_xml(f.read())
    except OSError as err:
        raise SubmissionBuildError('cannot read package.xml in %s: %s'
                                   % (root, err.strerror)) from err
    if not name:
        raise SubmissionBuildError('package.xml in %s has no <name>' % root)
    return name


def select_files(root, pkg):
    """Return the package's relative paths that belong in the submission, sorted."""
    patterns = ([p % {'pkg': pkg} for p, _ in check_submission.REQUIRED]
                + [p % {'pkg': pkg} for p in check_submission.ALLOWED])
    chosen = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith('.'))
        for name in files:
            full = os.path.join(folder, name)
            rel = os.path.relpath(full, root).replace(os.sep, '/')
            if os.path.islink(full) or name.endswith(check_submission.FORBIDDEN_SUFFIXES):
                continue
            if any(check_submission.match_path(rel, p) for p in patterns):
                chosen.append(rel)
    return sorted(chosen)


def build(root, out_dir):
    """Write out_dir/<package>.zip from the package at root; return (path, file count)."""
    pkg = package_name(root)
    files = select_files(root, pkg)
    if not files:
        raise SubmissionBuildError('nothing to put into the archive from %s' % root)
    os.makedirs(out_dir, exist_ok=True)
    target = os.path.join(out_dir, pkg + '.zip')
    fd, tmp = tempfile.mkstemp(prefix='.%s.' % pkg, suffix='.zip.tmp', dir=out_dir)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, 'w', zipfile.ZIP_DEFLATED) as archive:
            for rel in files:
                full = os.path.join(root, rel)
                info = zipfile.ZipInfo.from_file(full, '%s/%s' % (pkg, rel))
                # Keep the executable bit, drop group/other write bits.
                mode = stat.S_IMODE(os.stat(full).st_mode) & 0o755 | 0o644
                info.external_attr = (stat.S_IFREG | mode) << 16
                compress = zipfile.ZIP_STORED if rel.endswith(('.bag', '.png')) \
                    else zipfile.ZIP_DEFLATED
                info.compress_type = compress
                with open(full, 'rb') as f:
                    archive.writestr(info, f.read())
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise
    return target, len(files)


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
    except (SubmissionBuildError, OSError) as err:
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
