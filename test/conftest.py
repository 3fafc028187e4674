"""Paths for the pytest suites (test/unit, test/integration), set here once, not in tests.

- ``test/`` holds the shared test plumbing, the ``lab3_testing`` package (the library
  itself comes from the sourced catkin workspace).
- ``tools/`` holds the package's maintenance scripts. Tests that drive a tool's ``main``
  import it by name; the logic they check belongs in the library, and moves there.
"""
import os
import sys

_TEST = os.path.dirname(os.path.abspath(__file__))
for _path in (os.path.join(os.path.dirname(_TEST), 'tools'), _TEST):
    if _path not in sys.path:
        sys.path.insert(0, _path)
