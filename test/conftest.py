"""Paths for the pytest suites (test/unit, test/integration), set here once, not in tests.

- ``test/`` holds the shared test plumbing, the ``lab3_testing`` package (the library
  itself comes from the sourced catkin workspace).
- ``tools/`` holds the package's maintenance scripts, ``scripts/`` the assignment's and
  ``bench/`` the benchmarks; tests that drive one's ``main`` in this process import it by
  name (the
  logic they check belongs in the library, and moves there).
"""
import os
import sys

_TEST = os.path.dirname(os.path.abspath(__file__))
_REPO = os.path.dirname(_TEST)
for _path in (os.path.join(_REPO, 'scripts'), os.path.join(_REPO, 'tools'),
              os.path.join(_REPO, 'bench'), _TEST):
    if _path not in sys.path:
        sys.path.insert(0, _path)
