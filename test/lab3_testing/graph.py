"""What the master knows about the nodes under test."""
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
