#!/usr/bin/env python3
"""Rename the package to lab3_<JMBAG> everywhere it is named.

Usage: python3 tools/rename_package.py JMBAG [--root DIR]

Replaces the current package name in every text file of the package (package.xml,
CMakeLists.txt, setup.py, Python imports, launch files, RViz configs, README, tests) and
renames the library folder src/<name>/. Binary files (bags, images) are left alone; the
Makefile's `rename` target regenerates the bags that carry the message type's name.
"""
import argparse
import os
import stat
import subprocess
import sys

# The rename runs before any workspace is built (and renames the workspace's package), so
# it reads the package's rules from this clone's library folder directly.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'src'))

from lab3_0036465831.errors import Lab3Error  # noqa: E402
from lab3_0036465831.output_file import atomic_output  # noqa: E402
from lab3_0036465831.reporting import package_info  # noqa: E402

SKIP_DIRS = {'.git', '.ws', 'data', '__pycache__', '.pytest_cache'}


def current_name(root):
    """Return the package name declared in root/package.xml."""
    return package_info.package_name(os.path.join(root, 'package.xml'))


def package_files(root):
    """List the package's files (git's view when it is a checkout, else a walk)."""
    try:
        out = subprocess.run(['git', 'ls-files', '-co', '--exclude-standard', '-z'],
                             cwd=root, check=True, capture_output=True).stdout
        names = [n for n in out.decode().split('\0') if n]
    except (OSError, subprocess.CalledProcessError):
        names = []
        for folder, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS]
            names += [os.path.relpath(os.path.join(folder, f), root) for f in files]
    return [n for n in names
            if not set(n.split('/')[:-1]) & SKIP_DIRS and os.path.isfile(os.path.join(root, n))
            and not os.path.islink(os.path.join(root, n))]


def rename(root, jmbag):
    """Rename the package in root to lab3_<jmbag>; return (old name, new name, files changed)."""
    new = package_info.package_for(jmbag)
    old = current_name(root)
    if old == new:
        return old, new, 0
    changed = 0
    for name in package_files(root):
        path = os.path.join(root, name)
        with open(path, 'rb') as f:
            data = f.read()
        if b'\0' in data or old.encode() not in data:
            continue
        try:
            text = data.decode('utf-8')
        except UnicodeDecodeError:
            continue
        mode = stat.S_IMODE(os.stat(path).st_mode)
        with atomic_output(path, mode) as tmp, \
                open(tmp, 'w', encoding='utf-8', newline='') as f:
            f.write(text.replace(old, new))
        changed += 1
    old_lib = os.path.join(root, 'src', old)
    if os.path.isdir(old_lib):
        os.rename(old_lib, os.path.join(root, 'src', new))
    return old, new, changed


def main(argv=None):
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description='Rename the package to lab3_<JMBAG>.')
    parser.add_argument('jmbag', help='the 10-digit JMBAG, e.g. 0036465831')
    parser.add_argument('--root', default=os.path.join(os.path.dirname(__file__), '..'),
                        help='the package folder (default: this clone)')
    args = parser.parse_args(argv)
    try:
        old, new, changed = rename(os.path.abspath(args.root), args.jmbag)
    except Lab3Error as err:
        print('rename_package: %s' % err, file=sys.stderr)
        return 1
    if old == new:
        print('The package is already named %s.' % new)
    else:
        print('Renamed %s to %s in %d files.' % (old, new, changed))
    return 0


if __name__ == '__main__':
    sys.exit(main())
