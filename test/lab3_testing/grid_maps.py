"""Maps as map_server's map_saver writes them (PGM and YAML), read back independently."""
import os
import re

import numpy as np
import yaml

from lab3_0036465831.core.occupancy_grid import GridInfo


def read_map(prefix):
    """Return (values, info) from PREFIX.pgm and PREFIX.yaml, parsed here."""
    with open(prefix + '.yaml') as stream:
        meta = yaml.safe_load(stream)
    with open(os.path.join(os.path.dirname(prefix), meta['image']), 'rb') as stream:
        data = stream.read()
    match = re.match(rb'P5\n# CREATOR: map_saver\.cpp [0-9.]+ m/pix\n(\d+) (\d+)\n255\n', data)
    assert match, data[:80]
    cols, rows = int(match.group(1)), int(match.group(2))
    pixels = np.frombuffer(data[match.end():], dtype=np.uint8).reshape(rows, cols)[::-1]
    assert set(np.unique(pixels)) <= {0, 205, 254}
    values = np.select([pixels == 0, pixels == 254], [100, 0], -1).astype(np.int8)
    x0, y0, yaw = meta['origin']
    assert yaw == 0.0
    return values, GridInfo(meta['resolution'], x0, y0, rows, cols)
