"""Modules that need a compiled ROS module, and the Noetic lane of make test that lacks them.

The Noetic lane (tools/noetic_lane.sh, which sets ``LAB3_NOETIC_LANE=1``) runs the unit
tests on Python 3.8 with ROS Noetic's numpy, matplotlib, Pillow and PyYAML and this
machine's pure-Python ROS packages. A few ROS modules are compiled, and built here for
the machine's own Python only: tf2_py (under tf2_ros, tf and the package's map from a
bag) and PyKDL (under tf2_geometry_msgs). A test takes what may need one from
:func:`module`: everywhere it is a plain import (a missing module fails loudly); in the
Noetic lane, when the import stops at one of those compiled modules, the test (or the
whole test module, when called at its top) is skipped, naming the compiled module, who
imports it and the Python it was built for. Any other import error fails there too.
(roslz4, rosbag's compiled lz4 codec, is not among them: the lane has a stand-in, see
``lz4_stream``.)
"""
import glob
import os
import re
import sys

import pytest

NOETIC_LANE = os.environ.get('LAB3_NOETIC_LANE') == '1'
# Debian's ROS Python packages, compiled parts included.
DIST_PACKAGES = '/usr/lib/python3/dist-packages'
# The compiled ROS modules the lane lacks, by module name: their file, without the suffix.
COMPILED = {'tf2_py': 'tf2_py/_tf2', 'PyKDL': 'PyKDL'}


def built_for(compiled: str) -> str:
    """Return the Python the machine's ``compiled`` module is built for: 'Python 3.11'."""
    found = glob.glob(os.path.join(DIST_PACKAGES, COMPILED[compiled] + '.cpython-*.so'))
    match = re.search(r'\.cpython-(\d)(\d+)', found[0]) if found else None
    return 'Python %s.%s' % match.groups() if match else 'another Python'


def _importer(err: ImportError) -> str:
    """The module whose import statement raised ``err``."""
    names = []
    trace = err.__traceback__
    while trace is not None:
        frame = trace.tb_frame
        if frame.f_code.co_name == '<module>':
            names.append(frame.f_globals.get('__name__', '?'))
        trace = trace.tb_next
    return names[-1] if names else '?'


def skip_reason(name: str, compiled: str, importer: str) -> str:
    """Return why the Noetic lane skips a test whose import of ``name`` stops at ``compiled``."""
    through = '' if importer in (name, '?') else ', through %s' % importer
    return '%s needs %s%s, built for the machine\'s %s only; this lane runs Python %d.%d' % (
        name, compiled, through, built_for(compiled), *sys.version_info[:2])


def module(name: str):
    """Import and return the module ``name`` (a ROS module, a script, a library module).

    In the Noetic lane, skip instead when its import stops at a compiled ROS module: the
    current test, or the whole test module when called at its top.
    """
    if not NOETIC_LANE:
        __import__(name)
        return sys.modules[name]
    try:
        __import__(name)
    except ModuleNotFoundError as err:
        if err.name not in COMPILED:
            raise
        pytest.skip(skip_reason(name, err.name, _importer(err)), allow_module_level=True)
    return sys.modules[name]
