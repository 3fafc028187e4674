"""Which topic of a bag holds its laser scans: the one asked for, or the only one.

Apart from the occupancy-grid code (which needs tf2), so that the answer sheet, which needs
only this, runs wherever rosbag does.
"""
from typing import List, Optional

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.ros_io.frames import canonical_topic

SCAN_TYPE = 'sensor_msgs/LaserScan'


def scan_topics(bag) -> List[str]:
    """Return the sorted topics of an open ``rosbag.Bag`` that carry sensor_msgs/LaserScan."""
    return sorted(name for name, topic in bag.get_type_and_topic_info().topics.items()
                  if topic.msg_type == SCAN_TYPE)


def choose_scan_topic(bag, bag_name: str, requested: Optional[str]) -> str:
    """Return the scan topic: the one requested, else the bag's only LaserScan topic.

    Either spelling names a topic ('scan_rear' is /scan_rear); the bag's own spelling is
    returned.

    Raises:
        Lab3Error: the topic is not in the bag or carries another type; no LaserScan
            topic; several and none requested.
    """
    topics = scan_topics(bag)
    if requested is not None:
        wanted = canonical_topic(requested)
        matches = [name for name in topics if canonical_topic(name) == wanted]
        if matches:
            return matches[0]
        others = {topic.msg_type for name, topic in bag.get_type_and_topic_info().topics.items()
                  if canonical_topic(name) == wanted}
        if others:
            raise Lab3Error('topic %s in %s carries %s, not %s'
                            % (wanted, bag_name, ', '.join(sorted(others)), SCAN_TYPE))
        raise Lab3Error('%s has no topic %s; its LaserScan topics: %s'
                        % (bag_name, wanted, ', '.join(topics) or 'none'))
    if not topics:
        raise Lab3Error('%s has no LaserScan topic; its topics: %s'
                        % (bag_name, bagio.topics_text(bag)))
    if len(topics) > 1:
        raise Lab3Error('%s has %d LaserScan topics (%s); choose one with --scan-topic'
                        % (bag_name, len(topics), ', '.join(topics)))
    return topics[0]
