"""The test plumbing of the package, written once and shared by every test.

- ``paths``: where the repository, its scripts, tools and data are.
- ``processes``: a node (or roslaunch) under test as a child process, its output kept.
- ``waiting``: waiting on the wall clock for a condition, with a deadline.
- ``graph``: what the master knows (who subscribes to what).
- ``collectors``: the messages of a topic, in arrival order; a /clock the test drives.
- ``bags``: scans and transforms written into bags by the tests, bags read and played.
- ``scenarios``: the bags' contents: a robot in a tf chain, scans of every awkward kind.
- ``references``: what the nodes must publish, computed independently (tf2's own lookups,
  a per-beam projection, laser_geometry).
- ``contract``: the assignment's printed lines and rules (the every-n schedule, the
  identical-pose rule, restarts), checked against what a node did.
- ``stage_world``: a Stage world written by the tests, with its walls as segments.
- ``script_constants``: constants of the scripts, read without importing them.

Test nodes in ``test/`` import it directly (a script's folder is on its path); the unit
tests find it through ``test/unit/conftest.py``.
"""
