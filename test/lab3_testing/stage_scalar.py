"""Stage 4.3's rasterising and ray tracing, one cell at a time, as the C++ code does it.

Written straight from Stage's loops (World::MapPoly, World::Raytrace, the ranger's beam
directions), scalar and slow, as the reference the package's vectorised versions
(standins/stage/grid.py, raytrace.py) are tested against.
"""
import math

import numpy as np

REGION = 32  # cells a side of Stage's regions


def line_cells(x0, y0, x1, y1):
    """Return the cells Stage's line walk draws from (x0, y0) towards (x1, y1)."""
    dx, dy = x1 - x0, y1 - y0
    sx, sy = (-1 if dx < 0 else 1), (-1 if dy < 0 else 1)
    ax, ay = abs(dx), abs(dy)
    error, n = ay - ax, ax + ay
    x, y, cells = x0, y0, []
    while n:
        cells.append((x, y))
        if error < 0:
            x += sx
            error += 2 * ay
        else:
            y += sy
            error -= 2 * ax
        n -= 1
    return cells


def beam_angles(first, increment, count):
    """Return the beam directions: each beam aims at float32 of the running angle."""
    angles, angle = [], first
    for _ in range(count):
        rounded = float(np.float32(angle))
        angles.append(rounded)
        angle = rounded + increment
    return np.array(angles)


def raytrace(blocked, populated, cells_per_metre, x, y, angle, reach):
    """Return (range, cell hit or None) of one beam, as World::Raytrace finds them.

    Args:
        blocked(cx, cy): whether Stage cell (cx, cy) stops the beam.
        populated(rx, ry): whether region (rx, ry) holds anything.
    """
    gx, gy = x * cells_per_metre, y * cells_per_metre
    start_x, start_y = gx, gy
    angle = 1e-12 if angle == 0.0 else angle
    sin_a, cos_a = math.sin(angle), math.cos(angle)
    tan_a = sin_a / cos_a
    dx, dy = cells_per_metre * reach * cos_a, cells_per_metre * reach * sin_a
    sx, sy = (-1 if dx < 0 else 1), (-1 if dy < 0 else 1)
    ax, ay = int(abs(dx)), int(abs(dy))
    error, n = ay - ax, ax + ay
    jump_x = (sx * REGION, sx * REGION * tan_a)
    jump_y = (sy * REGION / tan_a, sy * REGION)
    jump_dist_x, jump_dist_y = sum(map(abs, jump_x)), sum(map(abs, jump_y))
    recalculate = True
    while n > 0:
        ix, iy = int(gx), int(gy)   # C's conversion: towards zero
        rx, ry = ix >> 5, iy >> 5
        if populated(rx, ry):
            recalculate = True
            cx, cy = ix & (REGION - 1), iy & (REGION - 1)
            while 0 <= cx < REGION and 0 <= cy < REGION and n > 0:
                cell = (rx * REGION + cx, ry * REGION + cy)
                if blocked(*cell):
                    if ax > ay:
                        return abs((gx - start_x) / cos_a) / cells_per_metre, cell
                    return abs((gy - start_y) / sin_a) / cells_per_metre, cell
                if error < 0:
                    gx += sx
                    error += 2 * ay
                    cx += sx
                else:
                    gy += sy
                    error -= 2 * ax
                    cy += sy
                n -= 1
            continue
        if recalculate:
            recalculate = False
            corner_x = float(int(ix / REGION) * REGION)
            corner_y = float(int(iy / REGION) * REGION)
            if gx < 0 and math.fmod(ix, REGION):
                corner_x -= REGION
            if gy < 0 and math.fmod(iy, REGION):
                corner_y -= REGION
            xdx = corner_x - gx - 1.0 if sx < 0 else corner_x + REGION - gx
            xdy = xdx * tan_a
            ydy = corner_y - gy - 1.0 if sy < 0 else corner_y + REGION - gy
            ydx = ydy / tan_a
            cross_x = [gx + xdx, gy + xdy]
            cross_y = [gx + ydx, gy + ydy]
            dist_x, dist_y = abs(xdx) + abs(xdy), abs(ydx) + abs(ydy)
        if dist_x < dist_y:
            gx, gy = cross_x
            n = int(n - dist_x)
            cross_x = [cross_x[0] + jump_x[0], cross_x[1] + jump_x[1]]
            dist_y -= dist_x
            dist_x = jump_dist_x
        else:
            gx, gy = cross_y
            n = int(n - dist_y)
            cross_y = [cross_y[0] + jump_y[0], cross_y[1] + jump_y[1]]
            dist_x -= dist_y
            dist_y = jump_dist_y
    return reach, None
