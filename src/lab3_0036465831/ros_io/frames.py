"""Frame id and topic name helpers shared by the nodes and tools (pure Python, no rospy)."""

TF_TOPIC = '/tf'
TF_STATIC_TOPIC = '/tf_static'


def normalize_frame_id(frame_id) -> str:
    """Return a frame id in the form tf2 accepts in lookups: without leading slashes.

    tf1-era bags and habits write ids such as ``/map``. tf2 strips the slash from the
    transforms it stores, but rejects such an id in ``lookup_transform`` with an
    ``InvalidArgumentException``; stripping it here makes both spellings name one frame.

    Args:
        frame_id: a frame id as found in a parameter or a message header; a parameter
            such as ``_robot_frame_id:=2`` arrives as a number, which names frame '2'.

    Returns:
        The id without its leading '/' characters (other characters untouched).
    """
    return str(frame_id).lstrip('/')


def canonical_topic(topic: str) -> str:
    """Return a topic name as a recorded bag spells it: one leading '/', no trailing one.

    ``scan_rear``, ``/scan_rear`` and ``/scan_rear/`` all name ``/scan_rear``.
    """
    return '/' + topic.strip('/')
