"""A node, or roslaunch, under test as a child process whose output the test reads.

The child runs in a session of its own, so stopping it reaches everything it started
(roslaunch's nodes) the way Ctrl-C in a terminal does. Its stdout and stderr go to files,
not pipes: the child never blocks on a full pipe, and no reader thread competes with the
test for the CPU.
"""
import atexit
import ctypes
import os
import shutil
import signal
import subprocess
import tempfile
import time

from lab3_testing import paths

TRACEBACK = 'Traceback (most recent call last)'
_PR_SET_PDEATHSIG = 1
# Every child still to stop: a test that fails in its set-up (its tearDown never runs)
# leaves no node behind.
_RUNNING = []


def as_in_a_terminal():
    """In a child: SIGINT at its default, as in a terminal, where Ctrl-C stops a command.

    A test run that a shell without job control started in the background (a CI script's
    ``cmd &``) has SIGINT ignored, its children inherit that, and Python leaves an ignored
    SIGINT ignored: the child would not see the Ctrl-C the test sends it.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _stopped(pid):
    """Whether the process is stopped (SIGSTOP has taken effect: state T in /proc)."""
    with open('/proc/%d/stat' % pid) as stat:
        return stat.read().rpartition(')')[2].split()[0] in ('T', 't')


def signal_while_writing(command, folder, signum, timeout=120.0):
    """Run ``command`` as from a terminal and send it ``signum`` while it writes its output:
    while a temporary file ('.tmp' in its name) is in ``folder``.

    Each look at the folder is made with the command frozen (SIGSTOP, and its state read
    until it is stopped), so the file seen is one it is still writing when the signal is
    sent; then it goes on (SIGCONT) and handles the signal. Returns the finished
    ``subprocess.Popen`` with ``stdout`` and ``stderr`` read, as ``(process, stdout,
    stderr)``.
    """
    process = subprocess.Popen([str(part) for part in command], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, universal_newlines=True,
                               preexec_fn=as_in_a_terminal)
    deadline = time.monotonic() + timeout
    try:
        while True:
            process.send_signal(signal.SIGSTOP)
            while process.poll() is None and not _stopped(process.pid):
                time.sleep(0.001)
            if process.poll() is not None:
                raise AssertionError('%s ended (status %s) before it was seen writing in %s'
                                     % (command[0], process.returncode, folder))
            writing = any('.tmp' in name for name in os.listdir(str(folder)))
            if writing:
                process.send_signal(signum)
            process.send_signal(signal.SIGCONT)
            if writing:
                stdout, stderr = process.communicate(timeout=60)
                return process, stdout, stderr
            if time.monotonic() > deadline:
                raise AssertionError('timed out after %.0f s waiting for %s to write in %s'
                                     % (timeout, command[0], folder))
            time.sleep(0.005)
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGCONT)
            process.kill()
            process.communicate()


def _interrupt_when_the_test_dies():
    """In the child: get SIGINT when the test process dies, however it dies."""
    as_in_a_terminal()
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGINT)
    except OSError:
        pass  # not Linux: atexit still stops the children of a test that ends normally


@atexit.register
def stop_all():
    """Stop every child still running (at the test process's exit)."""
    for child in list(_RUNNING):
        child.stop(timeout=10.0)


class ChildProcess:
    """A command run in its own session; stdout and stderr kept."""

    def __init__(self, command, env=None):
        """Start ``command`` (a list) with stdin closed."""
        self.command = [str(part) for part in command]
        self._directory = tempfile.mkdtemp(prefix='lab3_child_')
        self._stdout_path = os.path.join(self._directory, 'stdout.txt')
        self._stderr_path = os.path.join(self._directory, 'stderr.txt')
        self._final = None  # (stdout, stderr) once stopped
        self._interrupted = False
        with open(self._stdout_path, 'wb') as stdout, open(self._stderr_path, 'wb') as stderr:
            self.process = subprocess.Popen(self.command, stdin=subprocess.DEVNULL,
                                            stdout=stdout, stderr=stderr, env=env,
                                            start_new_session=True,
                                            preexec_fn=_interrupt_when_the_test_dies)
        _RUNNING.append(self)

    @property
    def pid(self):
        """The child's process id."""
        return self.process.pid

    def _read(self, path):
        with open(path, 'rb') as stream:
            return stream.read().decode('utf-8', 'replace')

    def stdout_text(self):
        """Return what the child printed on stdout so far."""
        return self._final[0] if self._final else self._read(self._stdout_path)

    def stdout_lines(self):
        """Return the complete lines the child printed on stdout so far."""
        text = self.stdout_text()
        lines = text.split('\n')
        return lines[:-1]  # the last piece is a line still being written (or '')

    def stderr_text(self):
        """Return what the child wrote on stderr so far."""
        return self._final[1] if self._final else self._read(self._stderr_path)

    def alive(self):
        """Return whether the child still runs."""
        return self.process.poll() is None

    def interrupt(self):
        """Send SIGINT to the child's session, as Ctrl-C in its terminal would, once (a
        second Ctrl-C during the shutdown kills a node the hard way)."""
        if self.alive() and not self._interrupted:
            self._interrupted = True
            os.killpg(self.process.pid, signal.SIGINT)

    def wait(self, timeout):
        """Wait up to ``timeout`` s for the child to end; return its status or None."""
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout=30.0):
        """Interrupt the child (SIGINT); kill its session if it has not ended in time.

        Returns:
            The exit status (negative: the signal that ended it).
        """
        self.interrupt()
        if self.wait(timeout) is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.process.wait()
        if self._final is None:
            # Children of a roslaunch may outlive it for a moment: let them write too.
            deadline = time.monotonic() + 5.0
            while _session_alive(self.process.pid) and time.monotonic() < deadline:
                time.sleep(0.05)
            # Nothing of it may outlive the test (a `rosbag play --loop` left behind by its
            # wrapper goes on publishing /clock into the next test).
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self._final = (self._read(self._stdout_path), self._read(self._stderr_path))
            shutil.rmtree(self._directory, ignore_errors=True)
            if self in _RUNNING:
                _RUNNING.remove(self)
        return self.process.returncode

    def resident_kib(self):
        """Return the child's resident memory (VmRSS) in KiB."""
        with open('/proc/%d/status' % self.process.pid) as status:
            for line in status:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
        raise AssertionError('no VmRSS for process %d' % self.process.pid)

    def describe(self, lines=15):
        """Return the command and the tail of its output, for failure messages."""
        return '%s\n--- stdout (tail)\n%s\n--- stderr (tail)\n%s' % (
            ' '.join(self.command), '\n'.join(self.stdout_lines()[-lines:]),
            '\n'.join(self.stderr_text().splitlines()[-lines:]))


def _session_alive(session_id):
    """Return whether any process of the session still runs."""
    try:
        os.killpg(session_id, 0)
    except (ProcessLookupError, PermissionError):
        return False
    return True


class NodeUnderTest(ChildProcess):
    """A script of the package run as a node: ``scripts/<script> __name:=<name> ...``.

    The script is run by its path (its shebang and executable bit are part of the test);
    rosrun would do the same, but stops to ask when the workspace shows it twice.
    """

    def __init__(self, script, name, params=None, remaps=None, args=(), env=None):
        """Start the node with private parameters, remappings, more arguments and, when
        given, its own environment."""
        self.name = '/' + name
        command = [paths.script(script), '__name:=%s' % name]
        command += ['_%s:=%s' % item for item in sorted((params or {}).items())]
        command += ['%s:=%s' % item for item in sorted((remaps or {}).items())]
        super().__init__(command + list(args), env=env)


def without_read_override(command):
    """Return ``command`` to run so that file modes bind it even when the test runs as root.

    root reads any file whatever its mode (the DAC override capabilities); setpriv drops
    those from the command, so an unreadable file is unreadable to it as to any user.
    """
    if os.geteuid() != 0:
        return list(command)
    return ['setpriv', '--bounding-set=-dac_override,-dac_read_search',
            '--inh-caps=-dac_override,-dac_read_search'] + list(command)


def roslaunch(launch_file, *args):
    """Start ``roslaunch <package> <launch_file> args...`` as a child process."""
    return ChildProcess(['roslaunch', paths.PACKAGE, launch_file] + list(args))


def interrupt_then_kill(process, timeout=10.0):
    """Stop a plain subprocess.Popen child: SIGINT, and SIGKILL after ``timeout`` s."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
