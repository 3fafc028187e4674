"""What the master knows about the nodes under test."""
import os
import xmlrpc.client

import rosgraph
import rospy
from std_srvs.srv import SetBool

from lab3_testing.waiting import DEFAULT_TIMEOUT, wait_for


def subscriptions():
    """Return {topic: set of subscribing node names} as the master has it."""
    _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
    return {topic: set(nodes) for topic, nodes in subscribers}


def subscribed(node_names, topics):
    """Return whether every node of ``node_names`` subscribes to every one of ``topics``."""
    table = subscriptions()
    return all(name in table.get(topic, ()) for name in node_names for topic in topics)


def wait_for_subscriptions(node_names, topics, timeout=DEFAULT_TIMEOUT):
    """Wait until every node subscribes to every topic (e.g. before playing a bag)."""
    wait_for(lambda: subscribed(node_names, topics),
             '%s to subscribe to %s' % (', '.join(node_names), ', '.join(topics)), timeout)


XMLRPC_TIMEOUT = 10.0  # s: a node that does not answer its API in this time is taken as gone


class _TimeoutTransport(xmlrpc.client.Transport):
    """An XML-RPC transport whose connections give up after XMLRPC_TIMEOUT."""

    def make_connection(self, host):
        connection = super().make_connection(host)
        connection.timeout = XMLRPC_TIMEOUT
        return connection


def _uri(uri):
    return uri.rstrip('/')


def clock_from_gone_publishers():
    """Return the nodes still connected to a /clock publisher that has left the graph.

    A finished ``rosbag play`` unregisters, but its last /clock messages may still be on
    their way to a node, on their own connection: a clock the test then publishes can
    reach the node first, and the player's later-read message moves the node's ROS time
    backwards. A node drops the connection once it has read it to its end.
    """
    master = rosgraph.Master(rospy.get_name())
    publishers, subscribers, _ = master.getSystemState()
    live = set()
    for node in dict(publishers).get('/clock', []):
        try:
            live.add(_uri(master.lookupNode(node)))
        except (rosgraph.MasterError, OSError):
            pass
    connected = []
    for node in dict(subscribers).get('/clock', []):
        bus = _ask(master, node, 'getBusInfo')  # None: a node that is gone reads no more
        if bus and any(link[4] == '/clock' and link[2] == 'i' and _uri(link[1]) not in live
                       for link in bus):
            connected.append(node)
    return connected


def _node_api(master, node):
    return xmlrpc.client.ServerProxy(master.lookupNode(node), transport=_TimeoutTransport())


def _ask(master, node, method):
    """Return what ``node``'s API ``method`` answers, or None if the node does not answer
    (it is gone, or stopped without unregistering)."""
    try:
        _, _, value = getattr(_node_api(master, node), method)(rospy.get_name())
        return value
    except (rosgraph.MasterError, OSError, xmlrpc.client.Error):
        return None


def _player_of(master, session_id):
    """Return the name of the rosbag play node running in session ``session_id``, or None."""
    publishers, _, _ = master.getSystemState()
    for node in dict(publishers).get('/clock', []):
        if not node.startswith('/play_'):
            continue
        pid = _ask(master, node, 'getPid')
        try:
            if pid is not None and os.getsid(pid) == session_id:
                return node
        except OSError:
            continue  # the process has ended
    return None


def _unconnected(master, player, topics):
    """Return the (topic, node) pairs that subscribe to a topic but are not connected to
    ``player`` yet."""
    _, subscribers, _ = master.getSystemState()
    _, _, bus = _node_api(master, player).getBusInfo(rospy.get_name())
    connected = {(link[4], link[1]) for link in bus if link[2] == 'o'}
    missing = [(topic, node) for topic in topics for node in dict(subscribers).get(topic, [])
               if node != player and (topic, node) not in connected]
    # A node that was stopped without unregistering stays on the master's lists: it
    # will never connect, and it hears nothing anyway.
    alive = {node: _ask(master, node, 'getPid') is not None
             for node in {node for _, node in missing}}
    return [(topic, node) for topic, node in missing if alive[node]]


def resume_when_connected(child, topics, timeout=DEFAULT_TIMEOUT):
    """Let a ``rosbag play --pause`` (``child``, a ChildProcess) go on once every node that
    subscribes to one of ``topics`` is connected to it.

    rosbag's own --wait-for-subscribers waits for one subscriber per topic: the nodes that
    connect after it has begun miss the start of the bag (seen on a busy machine: half a
    second of scans and tf lost by two of three nodes).
    """
    master = rosgraph.Master(rospy.get_name())

    def player():
        if child.wait(0) is not None:
            raise AssertionError('rosbag play ended before it began: %s'
                                 % child.stderr_text()[-500:])
        return _player_of(master, child.pid)
    name = wait_for(player, 'rosbag play to register', timeout)
    wait_for(lambda: not _unconnected(master, name, topics),
             'every subscriber to connect to %s' % name, timeout)
    service = name + '/pause_playback'
    rospy.wait_for_service(service, timeout)
    rospy.ServiceProxy(service, SetBool)(False)
