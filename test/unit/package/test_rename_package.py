"""tools/rename_package.py: a renamed copy of the package is named anew everywhere and builds."""
import os
import shutil
import subprocess
import sys

import pytest

from lab3_testing.paths import REPO as ROOT

TOOL = os.path.join(ROOT, 'tools', 'rename_package.py')
OLD = 'lab3_0036465831'
SKIP = ('.git', '.ws', 'data')


def _copy_package(dest):
    """Copy the package's text and build files (no bags, no workspace) into dest."""
    for folder, dirs, files in os.walk(ROOT):
        rel = os.path.relpath(folder, ROOT)
        dirs[:] = [d for d in dirs if d not in SKIP and d != '__pycache__']
        os.makedirs(os.path.join(dest, rel), exist_ok=True)
        for name in files:
            if name.endswith(('.bag', '.png', '.zip', '.pgm')):
                continue
            src = os.path.join(folder, name)
            if os.path.islink(src):
                continue
            shutil.copy2(src, os.path.join(dest, rel, name))


def _run(*args, **kwargs):
    return subprocess.run([sys.executable, TOOL] + list(args), capture_output=True,
                          text=True, **kwargs)


@pytest.mark.parametrize('jmbag', ['123', '00123456789', '003646583x', ''])
def test_refuses_a_jmbag_that_is_not_ten_digits(tmp_path, jmbag):
    _copy_package(str(tmp_path))
    result = _run(jmbag, '--root', str(tmp_path))
    assert result.returncode == 1
    assert 'JMBAG must be exactly 10 digits' in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    with open(os.path.join(str(tmp_path), 'package.xml')) as f:
        assert '<name>%s</name>' % OLD in f.read()


def test_renamed_copy_has_the_new_name_everywhere_and_builds(tmp_path):
    ws = tmp_path / 'ws'
    pkg_dir = ws / 'src' / 'lab3_0012345678'
    _copy_package(str(pkg_dir))
    result = _run('0012345678', '--root', str(pkg_dir))
    assert result.returncode == 0, result.stderr
    assert 'Renamed %s to lab3_0012345678' % OLD in result.stdout

    leftovers = []
    for folder, _, files in os.walk(str(pkg_dir)):
        for name in files:
            with open(os.path.join(folder, name), 'rb') as f:
                if OLD.encode() in f.read():
                    leftovers.append(os.path.relpath(os.path.join(folder, name), str(pkg_dir)))
    assert leftovers == []
    assert (pkg_dir / 'src' / 'lab3_0012345678' / '__init__.py').is_file()
    assert not (pkg_dir / 'src' / OLD).exists()
    with open(str(pkg_dir / 'package.xml')) as f:
        assert '<name>lab3_0012345678</name>' in f.read()

    # A clean environment: not the sourced workspace of this clone.
    env = {'PATH': '/usr/bin:/bin', 'HOME': os.environ.get('HOME', '/tmp'), 'PWD': str(ws),
           'LANG': 'C.UTF-8'}
    build = subprocess.run(['catkin_make', '-DPYTHON_EXECUTABLE=/usr/bin/python3'],
                           cwd=str(ws), capture_output=True, text=True, env=env)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    check = subprocess.run(
        ['bash', '-c', 'source devel/setup.bash && /usr/bin/python3 -c "'
         'from lab3_0012345678.msg import ChaserStatus; import lab3_0012345678.errors; '
         'print(ChaserStatus._type)"'],
        cwd=str(ws), capture_output=True, text=True, env=env)
    assert check.returncode == 0, check.stderr
    assert check.stdout.strip() == 'lab3_0012345678/ChaserStatus'


def test_renaming_to_the_current_name_changes_nothing(tmp_path):
    _copy_package(str(tmp_path))
    result = _run('0036465831', '--root', str(tmp_path))
    assert result.returncode == 0
    assert 'already named %s' % OLD in result.stdout
