"""Writing an output file whole or not at all: a temporary name beside it, then a rename.

Every command of the package writes its files through :func:`atomic_output` (bags, maps,
images, the answer sheet, the submission archive, the renamed sources); with
:func:`lab3_0036465831.cli.run_command` a SIGTERM or SIGHUP removes the temporary file
as Ctrl-C does.
"""
import contextlib
import os
import signal
import tempfile
from typing import Iterator, Optional

from lab3_0036465831.errors import Lab3Error

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


@contextlib.contextmanager
def atomic_output(path: str, mode: Optional[int] = None) -> Iterator[str]:
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block succeeds.

    The block writes the temporary file (any way it likes: open it, or let a program write
    it). If the block raises, the temporary file is removed and ``path`` is left as it was.
    The file gets ``mode`` (default: what a new file gets, 0o666 less the umask).

    Raises:
        Lab3Error: the folder does not exist, ``path`` is a directory, or the file cannot be
            written or renamed (the OSError's reason in one line; an OSError without an
            errno, which no file system raises, passes unchanged).
    """
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise Lab3Error('cannot write %s: the folder %s does not exist' % (path, directory))
    if os.path.isdir(path):
        raise Lab3Error('cannot write %s: a directory of that name is in the way' % path)
    name, extension = os.path.splitext(os.path.basename(path))
    tmp_path = None
    # Stop signals (Ctrl-C, kill) wait while the temporary file is made and named, so that
    # the finally below always knows the file it must remove.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        try:
            fd, tmp_path = tempfile.mkstemp(prefix='.%s.' % name, suffix='.tmp' + extension,
                                            dir=directory)
            os.close(fd)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
        yield tmp_path
        if mode is None:
            # mkstemp makes the file private; give it the mode a new file gets.
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp_path, mode)
        os.replace(tmp_path, path)
    except OSError as err:
        if err.errno is None:  # not the file system's: a decompressor's, the block's own
            raise
        raise Lab3Error('cannot write %s: %s' % (path, err.strerror or err)) from err
    finally:
        if tmp_path is not None and os.path.exists(tmp_path):
            os.remove(tmp_path)
