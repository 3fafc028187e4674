"""Laser beams through a Stage occupancy grid, traced the way Stage 4.3 traces them.

Stage's ray walk (World::Raytrace), for a beam from ``(x, y)`` (in cells: metres times
cells per metre) along angle ``a`` over ``range`` metres:

- the integer line ``(|dx|, |dy|)`` = the whole cells of ``range * (cos a, sin a)`` sets a
  4-connected walk of ``|dx| + |dy|`` steps (grid.line_cells' rule), started at the beam's
  own fractional position; the cell at a position is its coordinates truncated towards zero
  (so left of 0 the walk looks one cell to the right of the cell a point lies in);
- in a region (32 x 32 cells) with nothing in it the walk jumps straight to where the exact
  beam leaves the region, and carries on from there with its step pattern unchanged;
- the first cell holding a model the laser sees stops the beam; its range is the walk's
  progress along its longer axis divided by |cos a| (or |sin a|), so it lies up to a cell
  beyond the cell's near face. A beam that reaches nothing reports exactly ``range``.

All beams of a scan advance together, a chunk of columns at a time, with numpy.
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from lab3_0036465831.geometry import dilate, pool_any
from lab3_0036465831.standins.stage.grid import (REGION_BITS, REGION_WIDTH, OccupancyGrid,
                                                 minor_after)

_CHUNK = 16            # columns along a beam's longer axis examined per pass near things
_BLOCK = 8             # cells: the blocks of the map of free space
_MAX_SKIP_BLOCKS = 40  # how far (in blocks) the map of free space looks
_JUMP_FIRST = 4        # region crossings per beam in a jump's first pass
_JUMP_MOST = 16        # and at most in a later pass


def beam_angles(first: float, increment: float, count: int) -> np.ndarray:
    """Return a Stage ranger's beam directions: each one rounded to float32 on the way.

    Stage keeps the direction of the next beam as ``float32(previous) + increment`` (in
    double), and aims each beam at ``float32`` of that. Inside one binade of float32 that
    is an arithmetic progression with a step of ``increment`` rounded to the binade's
    spacing; the few steps across binades (and across zero) are taken one by one.

    Args:
        first: the first beam's direction, radians.
        increment: the angle between beams (> 0).
        count: the number of beams.
    """
    angles = np.empty(count)
    value = float(np.float32(first))
    index = 0
    while index < count:
        angles[index] = value
        magnitude = abs(value)
        run = 0
        if magnitude >= 1e-30:
            spacing = float(np.spacing(np.float32(magnitude)))
            step = float(np.rint(increment / spacing)) * spacing
            _, exponent = math.frexp(magnitude)
            low, high = math.ldexp(1.0, exponent - 1), math.ldexp(1.0, exponent)
            # Steps whose sum before rounding stays inside this binade, with a cell to spare.
            limit = (high - spacing - value) if value > 0 else (-low - spacing - value)
            if step > 0 and increment / spacing % 1.0 != 0.5:
                run = max(0, min(count - 1 - index, int((limit - increment) // step) + 1))
        if run:
            angles[index + 1:index + run + 1] = value + step * np.arange(1, run + 1)
            value += step * run
            index += run
        else:
            value = float(np.float32(value + increment))
            index += 1
    return angles


class Tracer:
    """Stage's ray walk over one world's grid.

    Far from anything, Stage's walk visits one free cell after another; a map of how many
    columns around each block of cells are certainly free (no cell the laser sees, no
    empty region, not the x or y axis, where Stage's truncation of negative positions
    shows) lets whole stretches be skipped in one step with the same outcome.

    Args:
        grid: the world's cells.
    """

    def __init__(self, grid: OccupancyGrid):
        self.grid = grid
        events = pool_any(grid.laser, _BLOCK)
        per_region = REGION_WIDTH // _BLOCK
        events |= np.repeat(np.repeat(~grid.regions, per_region, axis=0), per_region, axis=1)
        for axis, origin in ((0, grid.y0_cell), (1, grid.x0_cell)):
            for cell in (-1, 0):
                block = (cell - origin) // _BLOCK
                if 0 <= block < events.shape[axis]:
                    if axis == 0:
                        events[block, :] = True
                    else:
                        events[:, block] = True
        distance = np.zeros(events.shape, dtype=np.int64)
        reached = events.copy()
        for level in range(1, _MAX_SKIP_BLOCKS + 1):
            if reached.all():
                break
            grown = dilate(reached, 1, disc=False)
            distance[grown & ~reached] = level
            reached = grown
        distance[~reached] = _MAX_SKIP_BLOCKS + 1
        # A cell in a block k blocks from any event block is (k - 1) blocks clear.
        self._skip = np.maximum(distance - 1, 0) * _BLOCK

    def trace(self, regions: np.ndarray, origin_x: float, origin_y: float, angles: np.ndarray,
              range_max: float) -> Tuple[np.ndarray, np.ndarray]:
        """Trace beams from one point; return their ranges and intensities.

        Args:
            regions: the regions holding anything (the grid's with the robot's added).
            origin_x, origin_y: the beams' origin in the world, metres.
            angles: (N,) beam directions in the world, radians.
            range_max: a beam meeting nothing reports exactly this.

        Returns:
            ``(ranges, intensities)``: (N,) float64 metres, and (N,) float32 the
            ``ranger_return`` of what each beam hit (0 where it hit nothing).
        """
        grid = self.grid
        ppm = grid.cells_per_metre
        beams = _Beams(origin_x * ppm, origin_y * ppm, np.asarray(angles, dtype=np.float64),
                       ppm * range_max)
        ranges = np.full(beams.count, float(range_max))
        intensities = np.zeros(beams.count, dtype=np.float32)
        active = np.flatnonzero(beams.n > 0)
        while active.size:
            # Where a beam (re)enters a region, Stage finds its cell from its position.
            fresh = active[beams.entering[active]]
            cx = np.trunc(beams.gx[fresh]).astype(np.int64)
            cy = np.trunc(beams.gy[fresh]).astype(np.int64)
            populated = _region_lookup(grid, regions, cx, cy)
            entered = fresh[populated]
            beams.cell[:, entered] = np.stack([cx[populated], cy[populated]])
            beams.region[:, entered] = beams.cell[:, entered] >> REGION_BITS
            beams.entering[entered] = False
            beams.recalculate[entered] = True
            walking = active[~beams.entering[active]]
            skip = self._skip_lookup(beams, walking)
            finished = [_skip(beams, walking[skip > 0], skip[skip > 0]),
                        _walk(grid, beams, walking[skip == 0], ranges, intensities),
                        _jump(grid, regions, beams, fresh[~populated])]
            done = np.zeros(beams.count, dtype=bool)
            done[np.concatenate(finished)] = True
            active = active[~done[active]]
        return ranges, intensities

    def _skip_lookup(self, beams: '_Beams', index: np.ndarray) -> np.ndarray:
        """Columns each beam may skip from its cell (0 where the walk must look)."""
        cx, cy = beams.cell[0, index], beams.cell[1, index]
        bx = (cx - self.grid.x0_cell) // _BLOCK
        by = (cy - self.grid.y0_cell) // _BLOCK
        inside = (bx >= 0) & (bx < self._skip.shape[1]) & (by >= 0) & (by < self._skip.shape[0])
        skip = np.zeros(index.size, dtype=np.int64)
        skip[inside] = self._skip[by[inside], bx[inside]]
        # After the position crossed an axis inside a region, cell and position disagree
        # until the region is left; walk cell by cell then.
        aligned = (cx == np.trunc(beams.gx[index])) & (cy == np.trunc(beams.gy[index]))
        return np.where(aligned, skip, 0)


class _Beams:
    """The per-beam state of Stage's walk (its local variables, one array entry a beam)."""

    def __init__(self, start_x: float, start_y: float, angles: np.ndarray, reach: float):
        self.count = angles.size
        self.start_x, self.start_y = start_x, start_y
        self.gx = np.full(self.count, start_x)
        self.gy = np.full(self.count, start_y)
        angle = np.where(angles == 0.0, 1e-12, angles)
        # The C library's sine and cosine, as Stage's: numpy's vectorised ones differ in the
        # last bit for most angles, and Stage's ranges carry that bit.
        self.sin = np.fromiter(map(math.sin, angle.tolist()), np.float64, self.count)
        self.cos = np.fromiter(map(math.cos, angle.tolist()), np.float64, self.count)
        tan = self.sin / self.cos
        dx, dy = reach * self.cos, reach * self.sin
        self.sx = np.where(dx < 0, -1, 1)
        self.sy = np.where(dy < 0, -1, 1)
        self.ax = np.trunc(np.abs(dx)).astype(np.int64)
        self.ay = np.trunc(np.abs(dy)).astype(np.int64)
        self.x_major = self.ax >= self.ay
        self.error = self.ay - self.ax
        self.n = self.ax + self.ay
        self.tan = tan
        self.x_jump = np.stack([self.sx * REGION_WIDTH * 1.0, self.sx * REGION_WIDTH * tan])
        self.y_jump = np.stack([self.sy * REGION_WIDTH / tan, self.sy * REGION_WIDTH * 1.0])
        self.x_jump_dist = np.abs(self.x_jump).sum(axis=0)
        self.y_jump_dist = np.abs(self.y_jump).sum(axis=0)
        self.recalculate = np.ones(self.count, dtype=bool)
        # In a populated region Stage walks a cell pointer, not the position: the two part
        # by a cell where the position crosses 0 (truncation), until the region is left.
        self.entering = np.ones(self.count, dtype=bool)
        self.cell = np.zeros((2, self.count), dtype=np.int64)
        self.region = np.zeros((2, self.count), dtype=np.int64)
        self.x_cross = np.zeros((2, self.count))
        self.y_cross = np.zeros((2, self.count))
        self.dist_x = np.zeros(self.count)
        self.dist_y = np.zeros(self.count)


def _region_lookup(grid: OccupancyGrid, regions: np.ndarray, cx: np.ndarray,
                   cy: np.ndarray) -> np.ndarray:
    rx = (cx >> REGION_BITS) - (grid.x0_cell >> REGION_BITS)
    ry = (cy >> REGION_BITS) - (grid.y0_cell >> REGION_BITS)
    inside = (rx >= 0) & (rx < regions.shape[1]) & (ry >= 0) & (ry < regions.shape[0])
    result = np.zeros(cx.shape, dtype=bool)
    result[inside] = regions[ry[inside], rx[inside]]
    return result


def _skip(beams: '_Beams', index: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """Move beams ``columns`` columns on through certainly free cells; return those ended."""
    if not index.size:
        return index
    minor = minor_after(columns - 1, beams.ax[index], beams.ay[index], beams.error[index],
                        beams.x_major[index])
    x_major = beams.x_major[index]
    moved_x = np.where(x_major, columns, minor)
    moved_y = np.where(x_major, minor, columns)
    _advance(beams, index, moved_x, moved_y)
    beams.region[:, index] = beams.cell[:, index] >> REGION_BITS
    return index[beams.n[index] <= 0]


def _advance(beams: '_Beams', index: np.ndarray, moved_x: np.ndarray,
             moved_y: np.ndarray) -> None:
    """Move beams' walk state by the given numbers of x and y steps."""
    beams.gx[index] += beams.sx[index] * moved_x
    beams.gy[index] += beams.sy[index] * moved_y
    beams.cell[0, index] += beams.sx[index] * moved_x
    beams.cell[1, index] += beams.sy[index] * moved_y
    beams.error[index] += 2 * beams.ay[index] * moved_x - 2 * beams.ax[index] * moved_y
    beams.n[index] -= moved_x + moved_y


def _walk(grid, beams: _Beams, index: np.ndarray, ranges: np.ndarray,
          intensities: np.ndarray) -> np.ndarray:
    """Walk beams cell by cell inside their region; return the beams that ended."""
    if not index.size:
        return index
    ax, ay = beams.ax[index, None], beams.ay[index, None]
    x_major = beams.x_major[index, None]
    column = np.arange(_CHUNK)[None, :]
    after = minor_after(column, ax, ay, beams.error[index, None], x_major)
    before = np.zeros_like(after)           # grid.minor_steps: entering column c is
    before[:, 1:] = after[:, :-1]           # leaving column c - 1
    # Each column along the longer axis holds its first cell, and a second one where the
    # walk steps sideways; candidates are in walk order: (first, second) per column.
    along = np.repeat(np.broadcast_to(column, before.shape), 2, axis=1)
    side = np.stack([before, before + 1], axis=2).reshape(before.shape[0], -1)
    steps = along + side
    exists = np.stack([np.ones_like(before, dtype=bool), after > before],
                      axis=2).reshape(before.shape[0], -1)
    remaining = beams.n[index, None]
    valid = exists & (steps < remaining)
    x_steps = np.where(x_major, along, side)
    y_steps = np.where(x_major, side, along)
    cx = beams.cell[0, index, None] + beams.sx[index, None] * x_steps
    cy = beams.cell[1, index, None] + beams.sy[index, None] * y_steps
    blocked = grid.lookup(grid.laser, cx, cy)
    leaves = ((cx >> REGION_BITS) != beams.region[0, index, None]) \
        | ((cy >> REGION_BITS) != beams.region[1, index, None])
    event = valid & (blocked | leaves)
    has_event = event.any(axis=1)
    first = np.argmax(event, axis=1)
    rows = np.arange(index.size)
    # Chunk done without an event: move to the first cell of the next chunk.
    next_y = np.where(x_major[:, 0], after[:, -1], _CHUNK)
    next_x = np.where(x_major[:, 0], _CHUNK, after[:, -1])
    chosen_x = np.where(has_event, x_steps[rows, first], next_x)
    chosen_y = np.where(has_event, y_steps[rows, first], next_y)
    taken = chosen_x + chosen_y
    ended_walk = ~has_event & (taken >= remaining[:, 0])
    is_hit = has_event & blocked[rows, first]
    _advance(beams, index, chosen_x, chosen_y)
    beams.entering[index[has_event & ~is_hit]] = True
    struck = index[is_hit]
    by_x = beams.ax[struck] > beams.ay[struck]
    ranges[struck] = np.where(
        by_x, np.abs((beams.gx[struck] - beams.start_x) / beams.cos[struck]),
        np.abs((beams.gy[struck] - beams.start_y) / beams.sin[struck])) / grid.cells_per_metre
    intensities[struck] = grid.returns[beams.cell[1, struck] - grid.y0_cell,
                                       beams.cell[0, struck] - grid.x0_cell]
    return index[is_hit | ended_walk]


def _jump(grid: OccupancyGrid, regions: np.ndarray, beams: _Beams,
          index: np.ndarray) -> np.ndarray:
    """Move beams in empty regions from crossing to crossing until they reach a populated
    region (the next pass walks them) or their end; return the beams that ended."""
    if not index.size:
        return index
    fresh = index[beams.recalculate[index]]
    if fresh.size:
        gx, gy = beams.gx[fresh], beams.gy[fresh]
        corner_x = _region_corner(gx)
        corner_y = _region_corner(gy)
        xdx = np.where(beams.sx[fresh] < 0, corner_x - gx - 1.0, corner_x + REGION_WIDTH - gx)
        xdy = xdx * beams.tan[fresh]
        ydy = np.where(beams.sy[fresh] < 0, corner_y - gy - 1.0, corner_y + REGION_WIDTH - gy)
        ydx = ydy / beams.tan[fresh]
        beams.x_cross[:, fresh] = np.stack([gx + xdx, gy + xdy])
        beams.y_cross[:, fresh] = np.stack([gx + ydx, gy + ydy])
        beams.dist_x[fresh] = np.abs(xdx) + np.abs(xdy)
        beams.dist_y[fresh] = np.abs(ydx) + np.abs(ydy)
        beams.recalculate[fresh] = False
    # The jumping beams' state, gathered: rows 0-5 (x crossing, y crossing, the distances
    # to them) change, rows 6-11 (the jumps and their lengths) do not.
    state = np.stack([beams.x_cross[0, index], beams.x_cross[1, index],
                      beams.y_cross[0, index], beams.y_cross[1, index],
                      beams.dist_x[index], beams.dist_y[index], beams.x_jump[0, index],
                      beams.x_jump[1, index], beams.y_jump[0, index], beams.y_jump[1, index],
                      beams.x_jump_dist[index], beams.y_jump_dist[index]])
    n = beams.n[index].astype(np.float64)   # whole numbers: Stage's int, exactly
    position = np.zeros((2, index.size))
    where = np.arange(index.size)       # state column -> entry of index
    ended = np.zeros(index.size, dtype=bool)
    x_offset, y_offset = grid.x0_cell >> REGION_BITS, grid.y0_cell >> REGION_BITS
    batch = _JUMP_FIRST
    while where.size:
        # Each pass moves every beam across ``batch`` boundaries, one at a time with
        # Stage's arithmetic; then the regions they reached are looked up, and each beam
        # is taken as it was at its first crossing that ends its jump (a beam's crossings
        # after that one are never used).
        width = where.size
        crossed = np.empty((batch, 2, width))
        after = np.empty((batch, 6, width))
        left = np.empty((batch, width))
        before, n_now = state[:6], n[where]
        jump_x, jump_y, jump_x_dist, jump_y_dist = state[6:8], state[8:10], state[10], state[11]
        for k in range(batch):
            now = after[k]
            across_x = before[4] < before[5]
            across_y = ~across_x
            crossed[k] = np.where(across_x, before[0:2], before[2:4])
            n_now = np.trunc(n_now - np.where(across_x, before[4], before[5]), out=left[k])
            # Stage's updates, each crossing moving on by its jump; adding 0 changes nothing.
            np.add(before[0:2], jump_x * across_x, out=now[0:2])
            np.add(before[2:4], jump_y * across_y, out=now[2:4])
            np.subtract(before[4], before[5], out=now[4])
            np.subtract(before[5], before[4], out=now[5])
            np.copyto(now[4], jump_x_dist, where=across_x)
            np.copyto(now[5], jump_y_dist, where=across_y)
            before = now
        finished = left <= 0
        rx = (np.trunc(crossed[:, 0]).astype(np.int64) >> REGION_BITS) - x_offset
        ry = (np.trunc(crossed[:, 1]).astype(np.int64) >> REGION_BITS) - y_offset
        inside = (rx >= 0) & (rx < regions.shape[1]) & (ry >= 0) & (ry < regions.shape[0])
        leaving = finished.copy()
        leaving[inside] |= regions[ry[inside], rx[inside]]
        stops = leaving.any(axis=0)
        last = np.where(stops, np.argmax(leaving, axis=0), batch - 1)
        columns = np.arange(width)
        position[0, where] = crossed[last, 0, columns]
        position[1, where] = crossed[last, 1, columns]
        n[where] = left[last, columns]
        ended[where] = finished[last, columns]
        if stops.any():
            # Scatter the crossings of the beams leaving the loop back into their state.
            _store_crossings(beams, index[where[stops]],
                             after[last[stops], :, columns[stops]].T)
        goes_on = ~stops
        state = np.concatenate([after[batch - 1][:, goes_on], state[6:, goes_on]])
        where = where[goes_on]
        batch = min(2 * batch, _JUMP_MOST)
    beams.gx[index], beams.gy[index] = position[0], position[1]
    beams.n[index] = n.astype(np.int64)
    beams.entering[index] = True
    return index[ended]


def _store_crossings(beams: _Beams, index: np.ndarray, state: np.ndarray) -> None:
    beams.x_cross[0, index], beams.x_cross[1, index] = state[0], state[1]
    beams.y_cross[0, index], beams.y_cross[1, index] = state[2], state[3]
    beams.dist_x[index], beams.dist_y[index] = state[4], state[5]


def _region_corner(position: np.ndarray) -> np.ndarray:
    """Return the lower corner (in cells) of the region Stage finds a position in."""
    cell = np.trunc(position).astype(np.int64)
    quotient = np.sign(cell) * (np.abs(cell) // REGION_WIDTH)   # C's division
    corner = (quotient * REGION_WIDTH).astype(np.float64)
    return corner - np.where((position < 0) & (cell - quotient * REGION_WIDTH != 0),
                             REGION_WIDTH, 0)
