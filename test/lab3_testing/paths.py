"""Where things are: the repository, its scripts and tools, generated and shared data."""
import os

PACKAGE = 'lab3_0036465831'
# realpath: rostest runs the test nodes through the workspace's link to the clone, and the
# shared data lies beside the clone, not beside the workspace.
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
SCRIPTS = os.path.join(REPO, 'scripts')
TOOLS = os.path.join(REPO, 'tools')
LAUNCH = os.path.join(REPO, 'launch')
DATA = os.path.join(REPO, 'data')
FER_BAG = os.path.join(DATA, 'fer-bc-ground-floor.bag')
# Recordings by others, present on the project machine only: tests using them skip cleanly.
REAL_DATA = os.path.normpath(os.path.join(REPO, os.pardir, 'shared', 'data', 'real'))


def script(name):
    """Return the path of ``scripts/<name>``, or of ``$LAB3_SCRIPTS/<name>`` when set.

    LAB3_SCRIPTS runs the suites against other copies of the scripts (e.g. a deliberately
    broken one, to see a test fail).
    """
    return os.path.join(os.environ.get('LAB3_SCRIPTS') or SCRIPTS, name)


def fer_bag():
    """Return the path of the FER stand-in bag; fail loudly when `make data` has not run."""
    if not os.path.isfile(FER_BAG):
        raise AssertionError('%s is missing: run `make data` first (make test does)' % FER_BAG)
    return FER_BAG


def real_data(name):
    """Return the path of a file in the shared real recordings, or None when absent."""
    path = os.path.join(REAL_DATA, name)
    return path if os.path.exists(path) else None
