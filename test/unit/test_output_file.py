"""output_file.atomic_output: a file is written whole under a temporary name, or not at all."""
import errno
import os
import stat

import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output


def _mode(path):
    return stat.S_IMODE(os.stat(str(path)).st_mode)


def test_the_file_appears_only_when_the_block_completes(tmp_path):
    target = tmp_path / 'out.txt'
    with atomic_output(str(target)) as tmp:
        with open(tmp, 'w') as stream:
            stream.write('whole')
        assert not target.exists()
        # Beside the target, hidden, with '.tmp' and the target's extension in its name.
        name = os.path.basename(tmp)
        assert os.path.dirname(tmp) == str(tmp_path)
        assert name.startswith('.out.') and name.endswith('.tmp.txt')
    assert target.read_text() == 'whole'
    assert os.listdir(str(tmp_path)) == ['out.txt']
    umask = os.umask(0)
    os.umask(umask)
    assert _mode(target) == 0o666 & ~umask


@pytest.mark.parametrize('error', [RuntimeError('stop'), KeyboardInterrupt()])
def test_a_failing_block_leaves_the_old_file_and_no_temporary(tmp_path, error):
    target = tmp_path / 'out.txt'
    target.write_text('old')
    with pytest.raises(type(error)):
        with atomic_output(str(target)) as tmp:
            with open(tmp, 'w') as stream:
                stream.write('half')
            raise error
    assert target.read_text() == 'old'
    assert os.listdir(str(tmp_path)) == ['out.txt']


def test_a_mode_is_given_to_the_file(tmp_path):
    target = tmp_path / 'run.sh'
    with atomic_output(str(target), 0o755) as tmp:
        with open(tmp, 'w') as stream:
            stream.write('#!/bin/sh\n')
    assert _mode(target) == 0o755


def test_a_missing_folder_or_a_directory_in_the_way_is_one_clear_error(tmp_path):
    with pytest.raises(Lab3Error, match='the folder .* does not exist'):
        with atomic_output(str(tmp_path / 'missing' / 'out.txt')):
            pass
    (tmp_path / 'out.txt').mkdir()
    with pytest.raises(Lab3Error, match='a directory of that name is in the way'):
        with atomic_output(str(tmp_path / 'out.txt')):
            pass
    assert os.listdir(str(tmp_path)) == ['out.txt']


def test_an_oserror_that_no_file_system_raises_is_the_blocks_own(tmp_path):
    """bz2's "Invalid data stream" (no errno) while the block reads is not a write error."""
    with pytest.raises(OSError, match='Invalid data stream') as raised:
        with atomic_output(str(tmp_path / 'out.txt')):
            raise OSError('Invalid data stream')
    assert not isinstance(raised.value, Lab3Error)
    with pytest.raises(Lab3Error, match='cannot write .*out.txt: No space left on device'):
        with atomic_output(str(tmp_path / 'out.txt')):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert os.listdir(str(tmp_path)) == []


class _Stopped(Exception):
    """What a stop signal's handler raises (as cli.run_command's raises Terminated)."""


def test_a_stop_as_the_temporary_file_is_created_leaves_nothing(tmp_path, monkeypatch):
    """A stop whose handler runs once the temporary file exists, before the call that made
    it returns (Ctrl-C or a kill then: Python runs the handler at its next line, in the
    main thread): the file is removed all the same."""
    create = os.open

    def created_then_stopped(*args, **kwargs):
        create(*args, **kwargs)
        raise _Stopped()
    monkeypatch.setattr(os, 'open', created_then_stopped)
    with pytest.raises(_Stopped):
        with atomic_output(str(tmp_path / 'out.txt')) as tmp:
            with open(tmp, 'w') as stream:
                stream.write('never complete')
    assert os.listdir(str(tmp_path)) == []
