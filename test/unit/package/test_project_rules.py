"""Rules the whole package keeps: a library without rospy, files that cite nothing outside,
tests that load no file by path, Python files of at most 450 lines."""
import ast
import os
import re
import subprocess

import pytest
from lab3_testing.paths import REPO as TOP

# Spelled in pieces, so that this file does not cite them itself.
OUTSIDE_DOCUMENTS = re.compile(r'\b(SPEC|ROS)_NOTES\b|\bSTYLE\.md\b|\bissues? #?[0-9]+',
                               re.IGNORECASE)


def _library_modules():
    library = os.path.join(TOP, 'src')
    for folder, _, files in os.walk(library):
        for name in files:
            if name.endswith('.py'):
                yield os.path.join(folder, name)


def _text_files():
    try:
        listing = subprocess.run(['git', 'ls-files', '-z'], cwd=TOP, check=True,
                                 capture_output=True).stdout.decode().split('\0')
    except (OSError, subprocess.CalledProcessError):
        pytest.skip('not a git checkout')
    for name in listing:
        path = os.path.join(TOP, name)
        if name and os.path.isfile(path) and not os.path.islink(path):
            with open(path, 'rb') as stream:
                data = stream.read()
            if b'\0' not in data:
                yield name, data.decode('utf-8', errors='replace')


def test_the_library_imports_no_rospy():
    offenders = []
    for path in _library_modules():
        with open(path) as stream:
            tree = ast.parse(stream.read(), path)
        for node in ast.walk(tree):
            names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                     else [node.module or ''] if isinstance(node, ast.ImportFrom) else [])
            if any(name.split('.')[0] == 'rospy' for name in names):
                offenders.append('%s:%d' % (os.path.relpath(path, TOP), node.lineno))
    assert offenders == [], 'rospy imported by the library (genpy has Time and Duration)'


def test_no_file_cites_documents_or_issues_outside_the_package():
    citing = ['%s:%d: %s' % (name, number, line.strip())
              for name, text in _text_files() if name != 'test/unit/package/test_project_rules.py'
              for number, line in enumerate(text.splitlines(), start=1)
              if OUTSIDE_DOCUMENTS.search(line)]
    assert citing == [], 'state the rule itself instead:\n' + '\n'.join(citing)


# Spelled in pieces, so that this file does not match itself.
LOADING_BY_PATH = re.compile(r'\bsys\.' + r'path\b|\bimport' + r'lib\b|SourceFile' + r'Loader|'
                             r'spec_from_' + r'file_location')
MOST_LINES = 450


def _python_files(*folders):
    return [(name, text) for name, text in _text_files()
            if name.endswith('.py') and name.split('/')[0] in folders]


def test_tests_and_benches_load_no_file_by_path():
    """Paths are set once, in test/conftest.py; a test imports a tool or a script by name
    (the logic it checks belongs in the library)."""
    loading = ['%s:%d: %s' % (name, number, line.strip())
               for name, text in _python_files('test', 'bench') if name != 'test/conftest.py'
               for number, line in enumerate(text.splitlines(), start=1)
               if LOADING_BY_PATH.search(line)]
    assert loading == [], 'import by name (test/conftest.py sets the paths):\n' + \
        '\n'.join(loading)


def test_no_python_file_is_over_450_lines():
    long_files = ['%s: %d lines' % (name, text.count('\n'))
                  for name, text in _python_files('src', 'scripts', 'tools', 'test', 'bench')
                  if text.count('\n') > MOST_LINES]
    assert long_files == [], 'split them along their seams:\n' + '\n'.join(long_files)


def _imported_names(text: str, name: str):
    """The dotted names each import statement of a Python file's text brings in."""
    for node in ast.walk(ast.parse(text, name)):
        if isinstance(node, ast.Import):
            yield node.lineno, [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ''
            yield node.lineno, [module] + ['%s.%s' % (module, alias.name)
                                           for alias in node.names]


RECOVERY = 'lab3_0036465831.ros_io.bag_recovery'


def test_only_bag_recover_reads_the_record_format():
    """The package reads bags with rosbag; its own walk of the record format, for a
    recording left without an index, is one module behind one command."""
    importers = ['%s:%d' % (name, line)
                 for name, text in _python_files('src', 'scripts', 'tools', 'bench')
                 if name not in ('scripts/bag_recover.py',
                                 'src/lab3_0036465831/ros_io/bag_recovery.py')
                 for line, names in _imported_names(text, name) if RECOVERY in names]
    assert importers == [], 'only scripts/bag_recover.py uses bag_recovery'
    with open(os.path.join(TOP, 'src', *RECOVERY.split('.')) + '.py') as stream:
        own = {imported for _, names in _imported_names(stream.read(), 'bag_recovery')
               for imported in names if imported.startswith('lab3_0036465831.')}
    assert own <= {'lab3_0036465831.errors', 'lab3_0036465831.errors.Lab3Error',
                   'lab3_0036465831.ros_io.bagwrite',
                   'lab3_0036465831.ros_io.bagwrite.atomic_bag_writer'}, \
        'bag_recovery reads the format on its own: %s' % sorted(own)
