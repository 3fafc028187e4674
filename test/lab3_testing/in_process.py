"""A command's ``main(argv)`` called in the test's own process, for the tests that check what
a command prints and writes rather than the process itself (its start-up, exit by signal,
limits set on it): they save a Python start-up and the command's imports each time.

Test plumbing for test/unit: :func:`run_main` gives what ``subprocess.run`` gives for the
executable (a ``CompletedProcess``: the exit status, stdout and stderr as text), so a test
reads the same fields either way. What differs from a process of its own, and how:

- argparse's exit (``SystemExit``) is the exit status, as in a process;
- any other exception escapes to the test (a process would print its traceback and exit
  1): the test fails with it, as the tests' ``'Traceback' not in stderr`` checks would;
- Python warnings raised during the call are written to its stderr, once per place as
  Python's default filters show them in a command's process, after what the command wrote
  (pytest would otherwise keep them from a test that counts stderr lines);
- module state stays from call to call (rosbag builds a message type once per md5sum per
  process): the tests about such per-process behaviour run the executable instead.

bagsurgery.run_main (the damaged-bag tests, the fuzz) calls this one with a deadline, and
keeps an exception as its traceback instead.
"""
import contextlib
import io
import os
import subprocess
import warnings

# Hidden by Python's default filters in a command run as a script.
_HIDDEN = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def run_main(main, args, cwd=None):
    """Call ``main([str(arg) for arg in args])`` in ``cwd`` (default: here), stdout and
    stderr captured; return a ``subprocess.CompletedProcess``."""
    argv = [str(arg) for arg in args]
    stdout, stderr = io.StringIO(), io.StringIO()
    here = os.getcwd()
    with warnings.catch_warnings(record=True) as caught:
        warnings.resetwarnings()
        warnings.simplefilter('default')
        for category in _HIDDEN:
            warnings.simplefilter('ignore', category)
        try:
            if cwd is not None:
                os.chdir(str(cwd))
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                try:
                    status = main(argv)
                except SystemExit as exit_:
                    status = exit_.code
        finally:
            os.chdir(here)
    for warning in caught:
        stderr.write(warnings.formatwarning(warning.message, warning.category,
                                            warning.filename, warning.lineno, warning.line))
    if status is None:
        status = 0
    elif not isinstance(status, int):  # sys.exit('text'): the text on stderr, status 1
        stderr.write('%s\n' % status)
        status = 1
    return subprocess.CompletedProcess(argv, status, stdout.getvalue(), stderr.getvalue())


def generate_chase(out_dir, kind, seed=5, duration=20, *options):
    """Make a chase recording with tools/make_chase_bags.py's main; return its path."""
    import make_chase_bags  # tools/ is on the path (test/conftest.py)
    result = run_main(make_chase_bags.main, ['--kind', kind, '--seed', seed, '--duration',
                                             duration, '--out-dir', out_dir] + list(options))
    assert result.returncode == 0 and result.stderr == '', result.stderr
    return result.stdout.strip()
