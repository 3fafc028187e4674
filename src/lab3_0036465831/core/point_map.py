"""The accumulated point map of Task 4 g), optionally deduplicated on a grid and bounded.

The map only decides which new points to keep and how many of the oldest to drop; the
caller keeps its own list (the marker's points) in step: append the kept points, then
delete that many from the front. With neither option set every point is kept, as the
assignment's accumulation does.
"""
from typing import Tuple

import numpy as np

# Grid cells are packed in one int64: the y index in the low 32 bits, x in the high ones.
_CELL_OFFSET = 1 << 31
_CELL_SHIFT = np.int64(32)


class PointMap:
    """Bookkeeping of accumulated map points.

    Attributes:
        voxel_size: grid cell size (m); > 0 keeps at most one point per cell (the first).
        max_points: bound on the number of points; > 0 drops the oldest beyond it.
        dropped: how many points have been dropped for ``max_points`` since the last clear.
    """

    def __init__(self, voxel_size: float = 0.0, max_points: int = 0) -> None:
        """Create an empty map.

        Args:
            voxel_size: cell size in metres for deduplication; 0 (or less) disables it.
            max_points: the largest number of points kept; 0 (or less) means unbounded.
        """
        self.voxel_size = float(voxel_size) if voxel_size > 0 else 0.0
        self.max_points = int(max_points) if max_points > 0 else 0
        self.clear()

    def clear(self) -> None:
        """Forget every point."""
        self._size = 0
        self.dropped = 0
        # Cells of the kept points in insertion order, and the same set sorted.
        self._cells_in_order = np.empty(0, dtype=np.int64)
        self._cells_sorted = np.empty(0, dtype=np.int64)

    def __len__(self) -> int:
        """Return the number of points in the map."""
        return self._size

    def _cells(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Return the packed grid cell of each point."""
        cell_x = np.floor(x / self.voxel_size).astype(np.int64) + _CELL_OFFSET
        cell_y = np.floor(y / self.voxel_size).astype(np.int64) + _CELL_OFFSET
        return (cell_x << _CELL_SHIFT) | (cell_y & np.int64(0xFFFFFFFF))

    def add(self, x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, int]:
        """Add points; return which of them to append and how many old points to drop.

        Args:
            x, y: equal-length float arrays of new points (fixed frame, m).

        Returns:
            (keep, drop_oldest): a boolean mask over the new points (append those, in
            order), and the number of points to delete from the front of the caller's
            list afterwards.
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        keep = np.ones(x.shape, dtype=bool)
        if self.voxel_size:
            cells = self._cells(x, y)
            # First point of each cell within this batch, then cells not in the map yet.
            _, first = np.unique(cells, return_index=True)
            keep[:] = False
            keep[first] = True
            if self._cells_sorted.size:
                keep &= ~_contains(self._cells_sorted, cells)
            new_cells = cells[keep]
            self._cells_in_order = np.concatenate((self._cells_in_order, new_cells))
            self._cells_sorted = np.union1d(self._cells_sorted, new_cells)
        self._size += int(np.count_nonzero(keep))
        drop_oldest = 0
        if self.max_points and self._size > self.max_points:
            drop_oldest = self._size - self.max_points
            self._size = self.max_points
            self.dropped += drop_oldest
            if self.voxel_size:
                gone = self._cells_in_order[:drop_oldest]
                self._cells_in_order = self._cells_in_order[drop_oldest:]
                self._cells_sorted = np.setdiff1d(self._cells_sorted, gone,
                                                  assume_unique=True)
        return keep, drop_oldest


def _contains(sorted_cells: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Return, for each of ``cells``, whether it is in the sorted array ``sorted_cells``."""
    positions = np.searchsorted(sorted_cells, cells)
    positions[positions == sorted_cells.size] = 0
    return sorted_cells[positions] == cells
