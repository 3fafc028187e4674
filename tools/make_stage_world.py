"""Draw worlds/simple_rps.png, the floor plan bitmap of the package's own Stage world.

The arena is 10 m x 8 m, drawn at 0.05 m per pixel: an outer wall, a partition from the
north wall, a short wall from the west wall, a box, a round pillar, a small square block and
a diagonal wall. worlds/simple_rps.world stretches it over ``size [10 8 0.5]`` centred on
the origin. Run: bash tools/rosenv python3 tools/make_stage_world.py [output.png]
"""
import os
import sys

import numpy as np
from PIL import Image

from lab3_0036465831.cli import run_command
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

PIXEL = 0.05            # metres per pixel
WIDTH, HEIGHT = 10.0, 8.0
WALL = 0.15             # wall thickness, metres


def draw() -> np.ndarray:
    """Return the bitmap as uint8 (0 = solid, 255 = free), row 0 at the north (+y) edge."""
    cols, rows = int(round(WIDTH / PIXEL)), int(round(HEIGHT / PIXEL))
    # Pixel centres in arena coordinates (origin at the centre, y up).
    x = (np.arange(cols) + 0.5) * PIXEL - WIDTH / 2.0
    y = HEIGHT / 2.0 - (np.arange(rows) + 0.5) * PIXEL
    x, y = np.meshgrid(x, y)
    solid = np.zeros((rows, cols), dtype=bool)

    def box(x0, y0, x1, y1):
        solid[(x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)] = True

    half_w, half_h = WIDTH / 2.0, HEIGHT / 2.0
    box(-half_w, -half_h, half_w, -half_h + WALL)       # south wall
    box(-half_w, half_h - WALL, half_w, half_h)         # north wall
    box(-half_w, -half_h, -half_w + WALL, half_h)       # west wall
    box(half_w - WALL, -half_h, half_w, half_h)         # east wall
    box(0.0, 1.5, WALL, half_h)                          # partition from the north wall
    box(-half_w, 0.0, -2.5, WALL)                        # short wall from the west wall
    box(-2.6, -2.6, -1.6, -2.0)                          # a box
    box(3.0, 2.2, 3.5, 2.7)                              # a small square block
    solid[np.hypot(x - 1.8, y + 1.2) <= 0.4] = True      # a round pillar
    # A diagonal wall from (2.5, -3.0) to (4.0, -1.5).
    ax, ay, bx, by = 2.5, -3.0, 4.0, -1.5
    t = np.clip(((x - ax) * (bx - ax) + (y - ay) * (by - ay))
                / ((bx - ax) ** 2 + (by - ay) ** 2), 0.0, 1.0)
    solid[np.hypot(x - (ax + t * (bx - ax)), y - (ay + t * (by - ay))) <= WALL / 2.0] = True
    return np.where(solid, 0, 255).astype(np.uint8)


def main(argv=None) -> int:
    """Write the bitmap (default: worlds/simple_rps.png beside this repository's tools/)."""
    argv = sys.argv[1:] if argv is None else argv
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    output = argv[0] if argv else os.path.join(root, 'worlds', 'simple_rps.png')
    try:
        with atomic_output(output) as tmp_path:
            Image.fromarray(draw(), mode='L').save(tmp_path, format='PNG', optimize=True)
    except Lab3Error as err:
        print('make_stage_world.py: %s' % err, file=sys.stderr)
        return 1
    print('wrote %s' % output)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'make_stage_world.py'))
