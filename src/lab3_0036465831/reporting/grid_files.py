"""An occupancy grid on disk: map_server's PGM + YAML, and a PNG with the trajectory.

The PGM and YAML are what ``rosrun map_server map_saver -f PREFIX`` writes for the same
nav_msgs/OccupancyGrid values (its default trinary mode): a binary P5 image, north up, one
byte per cell: 254 free (value 0..25), 0 occupied (65..100), 205 anything else (unknown);
and the YAML with ``image``, ``resolution``, ``origin``, ``negate``, ``occupied_thresh``,
``free_thresh`` in map_saver's own formatting. Unlike map_saver, ``image`` names the PGM by
its file name, so the pair can be moved together (map_server reads it relative to the YAML).

All three files are written under temporary names beside their targets and renamed into
place only when all are complete.
"""
from __future__ import annotations

import contextlib
import os
from typing import Dict, Sequence

import numpy as np

from lab3_0036465831.core.occupancy_grid import GridInfo, classify
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

PGM_FREE = 254
PGM_OCCUPIED = 0
PGM_UNKNOWN = 205
EXTENSIONS = ('.pgm', '.yaml', '.png')
# The picture: at least this many pixels on the longer side (cells drawn as squares).
_PICTURE_MIN_SIDE = 800
_PICTURE_MAX_SCALE = 8
_TRAJECTORY_COLOUR = (220, 30, 30)
_START_COLOUR = (30, 120, 220)


def pgm_pixels(values: np.ndarray) -> np.ndarray:
    """Return the PGM grey levels of occupancy values, north (the last row) first."""
    occupied, free = classify(values)
    pixels = np.full(values.shape, PGM_UNKNOWN, dtype=np.uint8)
    pixels[free] = PGM_FREE
    pixels[occupied] = PGM_OCCUPIED
    return pixels[::-1]


def pgm_bytes(values: np.ndarray, resolution: float) -> bytes:
    """Return the PGM file map_saver writes for these values."""
    rows, cols = values.shape
    header = 'P5\n# CREATOR: map_saver.cpp %.3f m/pix\n%d %d\n255\n' % (resolution, cols, rows)
    return header.encode('ascii') + pgm_pixels(values).tobytes()


def yaml_text(image: str, info: GridInfo) -> str:
    """Return the YAML file map_saver writes for a map whose origin has no rotation."""
    return ('image: %s\nresolution: %f\norigin: [%f, %f, %f]\nnegate: 0\n'
            'occupied_thresh: 0.65\nfree_thresh: 0.196\n\n'
            % (image, info.resolution, info.x0, info.y0, 0.0))


def picture(values: np.ndarray, info: GridInfo, trajectory: np.ndarray):
    """Return a PIL RGB image of the map (map_saver's greys) with the trajectory in red.

    Args:
        values: (rows, cols) occupancy values.
        info: the grid's placement.
        trajectory: (N, 2) positions in the map's frame (its start is marked in blue).
    """
    from PIL import Image, ImageDraw

    rows, cols = values.shape
    scale = int(min(_PICTURE_MAX_SCALE, max(1, -(-_PICTURE_MIN_SIDE // max(rows, cols)))))
    grey = np.repeat(np.repeat(pgm_pixels(values), scale, axis=0), scale, axis=1)
    image = Image.fromarray(np.stack([grey] * 3, axis=2), 'RGB')
    trajectory = np.asarray(trajectory, dtype=np.float64).reshape(-1, 2)
    if trajectory.shape[0]:
        column = (trajectory[:, 0] - info.x0) / info.resolution * scale
        row = (rows - (trajectory[:, 1] - info.y0) / info.resolution) * scale
        points = list(zip(column.tolist(), row.tolist()))
        draw = ImageDraw.Draw(image)
        width = max(2, scale)
        if len(points) > 1:
            draw.line(points, fill=_TRAJECTORY_COLOUR, width=width, joint='curve')
        x, y = points[0]
        radius = 2 * width
        draw.ellipse([x - radius, y - radius, x + radius, y + radius], fill=_START_COLOUR)
    return image


def _png_bytes(image) -> bytes:
    import io

    stream = io.BytesIO()
    image.save(stream, format='PNG', optimize=True)
    return stream.getvalue()


def output_paths(prefix: str) -> Dict[str, str]:
    """Return the three files of a prefix (a prefix ending in one of them is taken off)."""
    for extension in EXTENSIONS:
        if prefix.endswith(extension):
            prefix = prefix[:-len(extension)]
            break
    if not os.path.basename(prefix):
        raise Lab3Error('the output prefix %r names no file' % prefix)
    return {extension: prefix + extension for extension in EXTENSIONS}


def write_map_files(prefix: str, values: np.ndarray, info: GridInfo,
                    trajectory: np.ndarray) -> Dict[str, str]:
    """Write PREFIX.pgm, PREFIX.yaml and PREFIX.png, all or none.

    Returns:
        extension -> path written.

    Raises:
        Lab3Error: the folder is missing or not writable, a directory is in the way, the
            disk is full; nothing of the three is left behind then (an older set stays).
    """
    paths = output_paths(prefix)
    contents = {
        '.pgm': pgm_bytes(values, info.resolution),
        '.yaml': yaml_text(os.path.basename(paths['.pgm']), info).encode('ascii'),
        '.png': _png_bytes(picture(values, info, trajectory)),
    }
    # Every file is written under its temporary name first; the renames come only once
    # all three are complete.
    with contextlib.ExitStack() as stack:
        temporary = {extension: stack.enter_context(atomic_output(path))
                     for extension, path in paths.items()}
        for extension, tmp_path in temporary.items():
            try:
                with open(tmp_path, 'wb') as stream:
                    stream.write(contents[extension])
            except OSError as err:
                raise Lab3Error('cannot write %s: %s'
                                % (paths[extension], err.strerror or err)) from err
    return paths


def summary_lines(result, paths: Sequence[str]) -> list:
    """Return the script's closing report of a :class:`~lab3_0036465831.ros_io.bag_map.BagMap`."""
    info = result.info
    skipped = sum(result.skipped.values())
    lines = ['Scans on %s (frame %s): %d read, %d used, %d skipped%s'
             % (result.scan_topic, result.laser_frame, result.scans_read, result.scans_used,
                skipped, '' if not result.not_selected
                else ', %d passed over (--every-n)' % result.not_selected)]
    for reason, count in sorted(result.skipped.items(), key=lambda item: (-item[1], item[0])):
        lines.append('  skipped: %d %s' % (count, reason))
    lines.append('Map in frame %s: %d x %d cells of %.3f m (%.2f m x %.2f m), origin (%.3f, %.3f)'
                 % (result.fixed_frame, info.cols, info.rows, info.resolution,
                    info.cols * info.resolution, info.rows * info.resolution, info.x0, info.y0))
    lines.append('Cells: %d occupied, %d free, %d unknown'
                 % (result.occupied, result.free, result.unknown))
    lines.append('Wrote %s' % ', '.join(paths))
    return lines
