"""What an RViz screenshot must show: measured on the image itself, pure numpy.

An RViz frame is light panels around one large 3D view painted in RViz's background
colour; the markers and the LaserScan display are the colourful pixels in it (the grid, the
background and the panels are grey). A frame with a map shows enough of them, in at least
two colours (the map points and the trajectory), without covering the whole view.
"""
from typing import List, Sequence, Tuple

import numpy as np

from lab3_0036465831.errors import Lab3Error

# RViz's default background (Global Options: Background Color) and the share of colourful
# pixels (markers, scan) a view with a map in it must have.
BACKGROUND = (48, 48, 48)
MIN_MARKER_SHARE = 0.01
MIN_HUE_SHARE = 0.001


class FrameError(Lab3Error):
    """The image is not an RViz frame at all."""


def _hue_degrees(r, g, b):
    """Return the hue in degrees [0, 360) of RGB values (arrays or floats)."""
    return np.degrees(np.arctan2(np.sqrt(3.0) * (g - b), 2 * r - g - b)) % 360.0


def find_view(rgb: np.ndarray, background: Sequence[int] = BACKGROUND,
              tolerance: int = 6) -> Tuple[int, int, int, int]:
    """Return (top, bottom, left, right) of the 3D view: the box of background pixels.

    The view is the one large area painted in RViz's background colour; the panels around
    it are light. Rows and columns count as view when a tenth of them is background.
    """
    diff = np.abs(rgb[:, :, :3].astype(np.int16) - np.array(background, np.int16))
    is_background = np.all(diff <= tolerance, axis=2)
    rows = np.flatnonzero(is_background.mean(axis=1) > 0.1)
    cols = np.flatnonzero(is_background.mean(axis=0) > 0.1)
    if rows.size == 0 or cols.size == 0:
        raise FrameError('no RViz 3D view (background %s) in the image' % (background,))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def frame_stats(rgb: np.ndarray) -> dict:
    """Measure an RViz frame: where the view is and how much of it the markers cover.

    Colourful pixels (max - min channel > 60) are the markers and the LaserScan display: the
    grid, the background and the panels are grey. Their hues are binned in 12 bins of 30
    degrees; `hues` lists the bins holding at least MIN_HUE_SHARE of the view.
    """
    top, bottom, left, right = find_view(rgb)
    view = rgb[top:bottom, left:right, :3].astype(np.int16)
    high = view.max(axis=2)
    low = view.min(axis=2)
    colourful = (high - low) > 60
    pixels = view.shape[0] * view.shape[1]
    r, g, b = (view[:, :, i][colourful].astype(float) for i in range(3))
    chroma = (high - low)[colourful].astype(float)
    hue = _hue_degrees(r, g, b)
    counts = np.bincount((hue // 30).astype(int) % 12, minlength=12)
    wide = view.astype(np.int32)
    packed = (wide[:, :, 0] << 16) | (wide[:, :, 1] << 8) | wide[:, :, 2]
    hues = [int(i * 30) for i in range(12) if counts[i] >= MIN_HUE_SHARE * pixels]
    return {
        'size': (rgb.shape[1], rgb.shape[0]),
        'view': (left, top, right - left, bottom - top),
        'view_share': pixels / float(rgb.shape[0] * rgb.shape[1]),
        'marker_share': float(colourful.sum()) / pixels,
        'hues': hues,
        'distinct_levels': int(np.unique(packed).size),
        'mean_chroma': float(chroma.mean()) if chroma.size else 0.0,
    }


def colour_share(rgb: np.ndarray, colour: Sequence[float], hue_tolerance: float = 20.0) -> float:
    """Return the share of the 3D view's pixels drawn in a marker's colour.

    colour is (r, g, b[, a]) in 0..1, as in a Marker message. A pixel counts when it is
    colourful (max - min channel > 40) and its hue is within hue_tolerance degrees of the
    colour's: shading and blending with the background change the value, not the hue.
    """
    top, bottom, left, right = find_view(rgb)
    view = rgb[top:bottom, left:right, :3].astype(float)
    r, g, b = view[:, :, 0], view[:, :, 1], view[:, :, 2]
    chroma = view.max(axis=2) - view.min(axis=2)
    hue = _hue_degrees(r, g, b)
    cr, cg, cb = (float(c) for c in colour[:3])
    target = float(_hue_degrees(cr, cg, cb))
    distance = np.abs(hue - target) % 360.0
    distance = np.minimum(distance, 360.0 - distance)
    return float(np.mean((chroma > 40) & (distance <= hue_tolerance)))


def map_frame_problems(rgb: np.ndarray) -> List[str]:
    """Return why rgb is not an RViz frame with a map and a trajectory in it ([] if it is)."""
    try:
        stats = frame_stats(rgb)
    except FrameError as err:
        return [str(err)]
    problems = []
    if stats['size'][0] < 800 or stats['size'][1] < 600:
        problems.append('image %dx%d is smaller than an RViz window' % stats['size'])
    if stats['view_share'] < 0.3:
        problems.append('the 3D view covers only %.0f%% of the image'
                        % (100 * stats['view_share']))
    if stats['marker_share'] < MIN_MARKER_SHARE:
        problems.append('markers cover %.2f%% of the view (blank, or just the grid)'
                        % (100 * stats['marker_share']))
    if stats['marker_share'] > 0.8:
        problems.append('markers cover %.0f%% of the view: not a map'
                        % (100 * stats['marker_share']))
    if len(stats['hues']) < 2:
        problems.append('only %d marker colour(s) in view: need the map points and the '
                        'trajectory' % len(stats['hues']))
    return problems


def load_png(path: str) -> np.ndarray:
    """Load an image as an (H, W, 3) RGB uint8 array (PIL)."""
    from PIL import Image
    with Image.open(path) as image:
        return np.asarray(image.convert('RGB'))
