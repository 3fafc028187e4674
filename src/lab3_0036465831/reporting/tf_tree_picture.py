"""The picture of a bag's tf tree, drawn the way rqt_tf_tree draws it.

:func:`picture_of` turns a :class:`~lab3_0036465831.reporting.tf_tree.TfTree` into the graph
to draw (each frame a box, each edge labelled as rqt_tf_tree labels it, several trees side
by side, a cycle apart); :func:`dot_source` writes that graph in Graphviz's DOT language and
:func:`draw` lays it out with Graphviz's ``dot`` program (Debian package graphviz), root at
the top. The ``dot`` program is called directly rather than through python3-pydot or
python3-graphviz: both only write DOT text and run this same program, and writing the text
here keeps the graph that is drawn a plain value that tests can read.
"""
from __future__ import annotations

import os
import subprocess
from typing import Callable, List, NamedTuple, Optional, Sequence, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output
from lab3_0036465831.reporting.tf_tree import CACHE_SECONDS, Edge, TfTree, read_tf_tree

DOT_PROGRAM = 'dot'
# Output formats by file extension; 'dot' writes the DOT source itself.
FORMATS = ('png', 'svg', 'pdf', 'dot')
_DOT_SECONDS = 120


class PictureEdge(NamedTuple):
    """An arrow from a parent frame to its child, with its label's lines."""

    parent: str
    child: str
    label: Tuple[str, ...]
    static: bool


class Picture(NamedTuple):
    """What is drawn: a title (lines), the trees (root, frames), rootless frames, edges."""

    title: Tuple[str, ...]
    trees: Tuple[Tuple[str, Tuple[str, ...]], ...]
    rootless: Tuple[str, ...]
    edges: Tuple[PictureEdge, ...]

    @property
    def frames(self) -> List[str]:
        """Every frame drawn, tree by tree, then the rootless ones."""
        return [frame for _, frames in self.trees for frame in frames] + list(self.rootless)


def edge_label(edge: Edge) -> Tuple[str, ...]:
    """The lines rqt_tf_tree writes on an edge, and how much of the bag it covers.

    A static edge says so instead of tf2's stand-in numbers for it (rate 10000 Hz, buffer
    length 0, stamp 0).
    """
    lines = ['Broadcaster: %s' % edge.broadcaster]
    if edge.static:
        return tuple(lines + ['Static (/tf_static)',
                              'In the bag: %d transform%s' % (edge.count,
                                                              '' if edge.count == 1 else 's')])
    return tuple(lines + [
        'Average rate: %.3f Hz' % edge.rate,
        'Buffer length: %.3f sec' % edge.buffer_length,
        'Most recent transform: %.3f' % edge.most_recent,
        'Oldest transform: %.3f' % edge.oldest,
        'In the bag: %d transforms over %.3f sec' % (edge.count,
                                                     edge.last_stamp - edge.first_stamp),
    ])


def picture_of(tree: TfTree) -> Picture:
    """Return the picture of a bag's tree."""
    trees = tuple((root, tuple(frames)) for root, frames in tree.trees())
    rootless = tuple(tree.cyclic_frames())
    count = len(tree.all_frames())
    title = ('%s: %d frame%s in %d tree%s' % (
        tree.name, count, '' if count == 1 else 's', len(trees), '' if len(trees) == 1 else 's'),
             "as tf2 holds them after the whole bag: rates over each frame's last %g s"
             % CACHE_SECONDS)
    order = {frame: index for index, frame in enumerate(
        [f for _, frames in trees for f in frames] + list(rootless))}
    edges = tuple(PictureEdge(edge.parent, edge.child, edge_label(edge), edge.static)
                  for edge in sorted(tree.edges.values(), key=lambda e: order[e.child]))
    return Picture(title, trees, rootless, edges)


def _quoted(text: str) -> str:
    """A DOT double-quoted string showing ``text`` literally."""
    text = text.replace('\\', '\\\\').replace('"', '\\"')
    return '"%s"' % text.replace('\r', ' ').replace('\n', ' ')


def _label(lines: Sequence[str]) -> str:
    """A DOT label of several lines (each escaped, joined by DOT's centred line break)."""
    return '"%s"' % '\\n'.join(_quoted(line)[1:-1] for line in lines)


def dot_source(picture: Picture) -> str:
    """Return the DOT text of a picture: top to bottom, frames as boxes, trees side by side.

    Frames get node ids n0, n1, ... (the frame's own name is the label), so that no frame
    id, however spelled, can break the DOT syntax.
    """
    ids = {frame: 'n%d' % index for index, frame in enumerate(picture.frames)}
    lines = ['digraph tf_tree {',
             '  graph [rankdir=TB, labelloc=t, fontname="Helvetica", fontsize=16, '
             'nodesep=0.4, ranksep=0.5, label=%s];' % _label(picture.title),
             '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", '
             'fontname="Helvetica", fontsize=14];',
             '  edge [fontname="Helvetica", fontsize=10];']
    groups = [('tree of %s' % root, frames, 'black') for root, frames in picture.trees]
    if picture.rootless:
        groups.append(('no root: a cycle (tf2 cannot look up through it)',
                       picture.rootless, 'red'))
    clustered = len(groups) > 1
    for index, (label, frames, color) in enumerate(groups):
        indent = '  '
        if clustered:
            lines.append('  subgraph cluster_%d {' % index)
            lines.append('    graph [label=%s, color=%s, fontcolor=%s, fontsize=12, '
                         'style=dashed];' % (_quoted(label), color, color))
            indent = '    '
        for frame in frames:
            lines.append('%s%s [label=%s];' % (indent, ids[frame], _quoted(frame)))
        if clustered:
            lines.append('  }')
    for edge in picture.edges:
        style = ', style=dashed' if edge.static else ''
        lines.append('  %s -> %s [label=%s%s];'
                     % (ids[edge.parent], ids[edge.child], _label(edge.label), style))
    lines.append('}')
    return '\n'.join(lines) + '\n'


def picture_format(path: str) -> str:
    """The output format a file name asks for (its extension), one of FORMATS.

    Raises:
        Lab3Error: another extension.
    """
    extension = os.path.splitext(path)[1].lstrip('.').lower()
    if extension not in FORMATS:
        raise Lab3Error('cannot draw %s: the file name must end in %s'
                        % (path, ', '.join('.' + f for f in FORMATS)))
    return extension


def draw(source: str, path: str) -> None:
    """Write the DOT text laid out by ``dot`` to ``path`` (format from its extension).

    Written to a temporary name beside ``path`` and renamed when complete.

    Raises:
        Lab3Error: an unknown extension, no ``dot`` program, dot failing, or the file
            cannot be written.
    """
    fmt = picture_format(path)
    with atomic_output(path) as tmp_path:
        if fmt == 'dot':
            with open(tmp_path, 'w', encoding='utf-8') as stream:
                stream.write(source)
            return
        try:
            result = subprocess.run([DOT_PROGRAM, '-T' + fmt, '-o', tmp_path],
                                    input=source.encode('utf-8'), stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, timeout=_DOT_SECONDS)
        except FileNotFoundError as err:
            raise Lab3Error("cannot run Graphviz's %s program: it is not installed "
                            '(Debian package graphviz)' % DOT_PROGRAM) from err
        except subprocess.TimeoutExpired as err:
            raise Lab3Error('%s took longer than %d s to lay out the tree'
                            % (DOT_PROGRAM, _DOT_SECONDS)) from err
        if result.returncode != 0 or not os.path.getsize(tmp_path):
            message = result.stderr.decode('utf-8', 'replace').strip().splitlines()
            raise Lab3Error('%s could not draw %s: %s' % (
                DOT_PROGRAM, path, message[0] if message else 'exit %d' % result.returncode))


def draw_bag(bag_path: str, output: str, warn: Optional[Callable[[str], None]] = None
             ) -> Picture:
    """Read a bag's tf tree and draw it to ``output``; return the picture drawn.

    Args:
        bag_path: the bag.
        output: the picture file (.png, .svg, .pdf or .dot).
        warn: called with a one-line warning (frames in a cycle).

    Raises:
        Lab3Error: bad input; no output file is left behind then.
    """
    from lab3_0036465831.ros_io.bagio import open_bag

    picture_format(output)  # refuse a bad name before reading the bag
    with open_bag(bag_path) as bag:
        tree = read_tf_tree(bag, os.path.basename(bag_path))
    picture = picture_of(tree)
    if picture.rootless and warn is not None:
        warn('frames %s form a cycle or hang from one; tf2 cannot look up through them'
             % ', '.join(picture.rootless))
    draw(dot_source(picture), output)
    return picture
