"""What the master knows about the nodes under test."""
import xmlrpc.client

import rosgraph
import rospy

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
        try:
            proxy = xmlrpc.client.ServerProxy(master.lookupNode(node),
                                              transport=_TimeoutTransport())
            _, _, bus = proxy.getBusInfo(rospy.get_name())
        except (rosgraph.MasterError, OSError, xmlrpc.client.Error):
            continue  # a node that is gone (or does not answer) reads nothing more
        if any(link[4] == '/clock' and link[2] == 'i' and _uri(link[1]) not in live
               for link in bus):
            connected.append(node)
    return connected
