"""Writing an output file whole or not at all: a temporary name beside it, then a rename.

Every command of the package writes its files through :func:`atomic_output` (bags, maps,
images, the answer sheet, the submission archive, the renamed sources); with
:func:`lab3_0036465831.cli.run_command` a SIGTERM or SIGHUP removes the temporary file
as Ctrl-C does.
"""
import contextlib
import os
from typing import Iterator, Optional

from lab3_0036465831.errors import Lab3Error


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
    try:
        # The name is known before the file exists, so that a stop (Ctrl-C, a kill) at any
        # point leaves the finally below knowing what to remove.
        while True:
            tmp_path = os.path.join(directory, '.%s.%s.tmp%s' % (
                name, os.urandom(6).hex(), extension))
            try:
                os.close(os.open(tmp_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
                break
            except FileExistsError:
                continue
        yield tmp_path
        if mode is None:
            # The file was made private; give it the mode a new file gets.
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
