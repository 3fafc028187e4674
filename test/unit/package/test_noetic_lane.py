"""The Noetic lane of make test: its versions stated once, and how it fails and is skipped.

README.md's "Tested with" line names the versions the package is tested with on ROS Noetic
and on Debian 12: the Noetic ones must be what the lane installs (test/noetic/
requirements.txt, read by tools/noetic_lane.sh), the Debian ones what the machine's own
Python has. The lane fails in one line when it cannot make its venv, and the summary line
says when it was skipped on purpose.
"""
import os
import re
import subprocess

from lab3_testing.noetic_versions import LIBRARIES, pins, python_version
from lab3_testing.paths import REPO, TOOLS

import test_summary

MACHINE_PYTHON = '/usr/bin/python3'
VERSIONS_OF_THE_MACHINE = ('import platform, numpy, matplotlib, PIL, yaml; print(platform.'
                           'python_version(), numpy.__version__, matplotlib.__version__, '
                           'PIL.__version__, yaml.__version__)')


def _tested_with():
    """Return {'noetic': {name: version}, 'debian': {...}} from README's line."""
    with open(os.path.join(REPO, 'README.md')) as stream:
        text = stream.read()
    lines = re.findall(r'^Tested with .*?(?=\n\n)', text, re.M | re.S)
    assert len(lines) == 1, 'README.md needs one "Tested with" paragraph'
    sentence = ' '.join(lines[0].split())
    match = re.fullmatch(r'Tested with ROS Noetic \(Ubuntu 20\.04\): (.+); and Debian 12: '
                         r'(.+)\.', sentence)
    assert match, sentence
    return {platform: dict(item.split(' ') for item in names.split(', '))
            for platform, names in zip(('noetic', 'debian'), match.groups())}


def test_readme_names_the_versions_the_noetic_lane_installs():
    wanted = pins()
    assert _tested_with()['noetic'] == dict(
        {name: wanted[name] for name in LIBRARIES}, Python=python_version())


def test_readme_names_the_versions_of_this_debian_12():
    shown = subprocess.run([MACHINE_PYTHON, '-c', VERSIONS_OF_THE_MACHINE], check=True,
                           stdout=subprocess.PIPE, universal_newlines=True).stdout.split()
    assert _tested_with()['debian'] == dict(zip(('Python',) + LIBRARIES, shown))


def test_without_its_python_the_lane_fails_in_one_line(tmp_path):
    result = subprocess.run(['bash', os.path.join(TOOLS, 'noetic_lane.sh'), str(tmp_path)],
                            env=dict(os.environ, LAB3_NOETIC_PYTHON=str(tmp_path / 'none')),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=120)
    assert result.returncode == 1
    assert result.stderr.splitlines() == [
        "noetic: no Python %s interpreter (%s) to make the lane's venv with; install one "
        "(pyenv install %s) or set LAB3_NOETIC_PYTHON, or skip the lane with "
        "LAB3_SKIP_NOETIC=1" % (python_version(), tmp_path / 'none', python_version())]
    assert os.listdir(str(tmp_path)) == []


def test_the_summary_line_says_the_lane_was_skipped(tmp_path, capsys):
    assert test_summary.main([str(tmp_path), '--passed-checks', 'flake8',
                              '--skipped-checks', 'noetic=LAB3_SKIP_NOETIC=1']) == 0
    assert capsys.readouterr().out.splitlines()[-1] == (
        'summary: 1 passed, 0 failed, 0 skipped; skipped on purpose: noetic '
        '(LAB3_SKIP_NOETIC=1)')


def test_a_lane_that_failed_before_its_tests_counts_as_a_failure(tmp_path, capsys):
    (tmp_path / 'pytest-unit.xml').write_text(
        '<testsuites><testsuite><testcase name="a"/><testcase name="b"/></testsuite>'
        '</testsuites>')
    assert test_summary.main([str(tmp_path), '--passed-checks', 'unit',
                              '--failed-checks', 'noetic']) == 1
    assert capsys.readouterr().out.splitlines()[-1] == 'summary: 2 passed, 1 failed, 0 skipped'
