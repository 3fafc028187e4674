"""ros_io.session: a private master that is not 11311, with everything stopped after it."""
import os
import shutil
import socket

import pytest

from lab3_0036465831.ros_io.session import Session, SessionError, free_port, wait_for


@pytest.fixture(autouse=True)
def own_master_uri(monkeypatch):
    """The session points this process at its master: put the caller's back afterwards."""
    monkeypatch.setenv('ROS_MASTER_URI',
                       os.environ.get('ROS_MASTER_URI', 'http://localhost:11311'))


def _listening(port):
    with socket.socket() as sock:
        return sock.connect_ex(('localhost', port)) == 0


def test_a_session_has_its_own_master_with_sim_time_and_stops_what_it_started():
    with Session(display=False) as session:
        port = int(session.master_uri.rsplit(':', 1)[1])
        assert port != 11311 and _listening(port)
        assert os.environ['ROS_MASTER_URI'] == session.master_uri
        assert session.run(['rosparam', 'get', '/use_sim_time']).strip() == 'true'
        sleeper = session.start('sleeper', ['sleep', '600'])
    assert sleeper.poll() is not None
    assert session.procs == []
    assert not _listening(port)
    assert not os.path.exists(session.log_dir), 'a run without an error leaves no logs'


def test_a_failed_run_keeps_the_logs_and_a_failing_command_says_why():
    session = Session(display=False, sim_time=False)
    try:
        with pytest.raises(SessionError, match='rosparam get /no_such_param failed'):
            with session:
                session.run(['rosparam', 'get', '/no_such_param'])
        assert os.path.isfile(os.path.join(session.log_dir, 'roscore.log'))
        assert session.procs == []
    finally:
        shutil.rmtree(session.log_dir, ignore_errors=True)


def test_free_port_skips_a_port_in_use_and_wait_for_times_out():
    with socket.socket() as taken:
        taken.bind(('localhost', 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        assert free_port(port) > port
    with pytest.raises(SessionError, match='timed out waiting for nothing'):
        wait_for(lambda: False, 0.3, 'nothing')
