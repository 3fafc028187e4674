"""laserscan_to_points.py under test on a bag written here: the set-up its rostests share.

``start_node`` starts the node on /scan_front and returns once it subscribes its inputs;
``ChainBagRun`` is a TestCase mixin that writes a chain bag (lab3_testing.scenarios) in a
fresh folder, reads back its scans and its tf2 reference, and starts the node on it;
``answered`` is the rule of when a scan is done with (a marker or a 'Tf exception:' line).
"""
import os
import shutil
import tempfile

from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references, scenarios
from lab3_testing.collectors import RawCollector, SimClock
from lab3_testing.processes import TRACEBACK, NodeUnderTest
from lab3_testing.waiting import wait_for

NODE = 'laserscan_to_points.py'


def start_node(name, params=None):
    """Start laserscan_to_points.py on /scan_front; return it once it subscribes its inputs."""
    node = NodeUnderTest(NODE, name, params=params or {}, remaps={'scan': '/scan_front'})
    graph.wait_for_subscriptions([node.name], ['/scan_front', '/tf', '/tf_static'])
    return node


def answered(collector, lines, stamp, scans):
    """True once the scan of ``stamp`` has its marker or its 'Tf exception:' line.

    ``lines`` is the node's stdout from the start of a run, ``scans`` the bag's scans in
    order (contract.failed_stamps: which scans the lines that name no stamp were).
    """
    return stamp in collector.stamps() or contract.stamp_in(
        stamp, contract.failed_stamps(lines, scans))


def assert_alive_without_traceback(test, node):
    """The node still runs and printed no traceback."""
    test.assertTrue(node.alive(), node.stderr_text())
    test.assertNotIn(TRACEBACK, node.stderr_text())


class ChainBagRun:
    """TestCase mixin: a chain bag in a fresh folder and the node under test on it.

    ``set_up`` (from setUpClass) sets ``directory``, ``bag_path``, ``scans``, ``reference``
    (tf2 fed from the bag), ``collector`` (/points), ``clock`` (sim time driven after the
    bag) and ``node``; tearDownClass stops the node and removes the folder.
    """

    @classmethod
    def set_up(cls, prefix, name, params=None, **bag_options):
        cls.directory = tempfile.mkdtemp(prefix=prefix)
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        scenarios.chain_bag(cls.bag_path, **bag_options)
        cls.scans = bags.read_scans(cls.bag_path)
        cls.reference = references.reference_buffer(cls.bag_path)
        # Kept serialised: a subscriber that deserialises each growing map as it comes
        # falls behind on a busy machine, and the node drops maps for it.
        cls.collector = RawCollector('/points', Marker)
        cls.clock = SimClock()
        cls.node = start_node(name, params)
        wait_for(cls.collector.connected, 'the node to publish /points')

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_node_alive_without_traceback(self):
        assert_alive_without_traceback(self, self.node)
