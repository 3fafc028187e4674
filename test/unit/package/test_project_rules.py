"""Rules the whole package keeps: a library without rospy, files that cite nothing outside,
tests that load no file by path, Python files of at most 450 lines, bags read through
rosbag's public API alone."""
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


def _rosbag_private_names():
    """The private attributes of a rosbag.Bag open for reading, and of its class."""
    import tempfile

    import rosbag
    from std_msgs.msg import String
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, 'one.bag')
        with rosbag.Bag(path, 'w') as bag:
            bag.write('/one', String(data='one'))
        with rosbag.Bag(path) as bag:
            names = set(vars(bag)) | set(dir(rosbag.Bag))
    return {name for name in names if name.startswith('_') and not name.startswith('__')}


# The one exception: bag_recover.py's writer keeps a recording's several connections on a
# topic apart through rosbag's private ``_topic_connections`` (its docstring says why).
PRIVATE_ROSBAG_ALLOWED = ('src/lab3_0036465831/ros_io/bag_recovery.py',)


def test_the_package_reads_bags_through_rosbag_s_public_api():
    """No code of the package (the tests' bag surgery aside) touches rosbag's insides:
    ``bag._connections`` and the like change between rosbag releases."""
    private = _rosbag_private_names()
    assert {'_connections', '_chunks', '_connection_indexes'} <= private
    touching = []
    for name, text in _python_files('src', 'scripts', 'tools', 'bench'):
        if name in PRIVATE_ROSBAG_ALLOWED:
            continue
        for node in ast.walk(ast.parse(text, name)):
            if (isinstance(node, ast.Attribute) and node.attr in private
                    and not (isinstance(node.value, ast.Name)
                             and node.value.id in ('self', 'cls'))):
                touching.append('%s:%d: .%s' % (name, node.lineno, node.attr))
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                  and node.func.id in ('getattr', 'hasattr', 'setattr') and len(node.args) > 1
                  and isinstance(node.args[1], ast.Constant) and node.args[1].value in private):
                touching.append('%s:%d: %s(..., %r)'
                                % (name, node.lineno, node.func.id, node.args[1].value))
    assert touching == [], 'use rosbag.Bag\'s public methods:\n' + '\n'.join(touching)
