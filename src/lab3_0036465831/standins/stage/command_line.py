"""stageros's command line, for the stand-in that takes the same words.

``stageros [-g] [-u] [WORLD_FILE]`` (after rospy.myargv has removed the ROS remappings):
``-g`` runs without the window (and so, in Stage 4.3, without pacing: as fast as it can),
``-u`` names topics after the world's models; ``-c`` (older stageros) is accepted too.
"""
from typing import List, NamedTuple, Optional

from lab3_0036465831.errors import Lab3Error

USAGE = 'usage: stage_sim.py [-g] [-u] [-c] [WORLD_FILE]'


class StagerosArgs(NamedTuple):
    """What a stageros command line asks for."""

    world: Optional[str]   # the world file, or None for the default
    gui: bool              # False with -g: headless and unpaced


def parse_stageros_args(argv: List[str]) -> StagerosArgs:
    """Read a stageros-style command line.

    Args:
        argv: the arguments after the program name.

    Raises:
        Lab3Error: an unknown option or more than one file.
    """
    files = []
    gui = True
    for word in argv:
        if word == '-g':
            gui = False
        elif word in ('-u', '-c'):
            continue
        elif word.startswith('-'):
            raise Lab3Error('unknown option %s (%s)' % (word, USAGE))
        else:
            files.append(word)
    if len(files) > 1:
        raise Lab3Error('one world file expected, got %d: %s' % (len(files), ' '.join(files)))
    return StagerosArgs(files[0] if files else None, gui)
