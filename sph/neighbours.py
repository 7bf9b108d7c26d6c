"""Verlet neighbour lists in compressed-row form, built from a cell list.

Particles move far less than one spacing between builds, so a list built with a
skin is reused for many steps and rebuilt only when some particle has moved more
than half the skin (Verlet 1967).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .equations import separation


@dataclass
class NeighbourList:
    offsets: np.ndarray  # (n_total + 1,) int64: row a is neighbours[offsets[a]:offsets[a+1]]
    neighbours: np.ndarray  # int32; rows sorted, or listing their cells in turn (see build)
    radius: float  # search radius = support + skin, m
    reference: np.ndarray  # positions at build time, to decide when to rebuild

    @property
    def pairs(self) -> int:
        return int(self.offsets[-1])


def build(position: np.ndarray, n_fluid: int, radius: float, periods,
          sort: bool = True) -> NeighbourList:
    """All fluid-fluid and fluid-wall pairs not farther apart than ``radius``.

    Axis k is periodic with period ``periods[k]`` when it is positive and bounded
    otherwise. Wall-wall pairs are never needed. Rows are sorted by index (``sort``) or
    in cell order; either order depends on the positions only, so the pair loops sum in
    the same order whatever the number of threads. Sorted rows make the pair loops
    faster on lattices (the pipe's ran 1.4x faster: ascending memory access, and a
    sequence of distances the branch predictor learns); for disordered particles,
    rebuilt every few steps, cell order is faster (the vortex's loops by 10 %, and the
    sort is 40 % of a build).
    """
    periods = tuple(float(x) for x in periods)
    cells, shape = _cell_grid(position, radius, periods)
    order = np.argsort(cells, kind="stable").astype(np.int64)
    starts = np.searchsorted(cells[order], np.arange(np.prod(shape) + 1)).astype(np.int64)
    total = len(position)
    shape = np.asarray(shape, dtype=np.int64)
    # one pass into rows as long as the particles of the cells searched, then compacted
    bound = np.zeros(total + 1, dtype=np.int64)
    _neighbour_rows(position, n_fluid, radius, periods, shape, cells, order, starts,
                    bound, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int64), True,
                    False)
    np.cumsum(bound[1:], out=bound[1:])
    candidates = np.empty(bound[-1], dtype=np.int32)
    counts = np.zeros(total, dtype=np.int64)
    _neighbour_rows(position, n_fluid, radius, periods, shape, cells, order, starts,
                    bound, candidates, counts, False, sort)
    offsets = np.zeros(total + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    neighbours = _compact(candidates, bound, counts, offsets)
    return NeighbourList(offsets, neighbours, radius, position.copy())


def _cell_grid(position, radius, periods):
    """Linear cell index of each particle and the grid shape: cells at least ``radius``
    wide, a whole number of them along a periodic axis."""
    shape, index = [], np.zeros(len(position), dtype=np.int64)
    for k, period in enumerate(periods):
        x = position[:, k]
        if period > 0:
            count = max(1, int(period // radius))
            cell = np.floor(np.mod(x, period) * (count / period)).astype(np.int64)
        else:
            low = x.min()
            count = max(1, int((x.max() - low) // radius) + 1)
            cell = np.floor((x - low) / radius).astype(np.int64)
        index = index * count + np.clip(cell, 0, count - 1)
        shape.append(count)
    return index, tuple(shape)


@njit(parallel=True, cache=True)
def _neighbour_rows(position, n_fluid, radius, periods, shape, cells, order, starts, bound,
                    rows, counts, bounding, sort):
    """Each particle's neighbours from the 3^dim cells around its own (every cell of an
    axis with fewer than three, so none is visited twice), written from rows[bound[a]];
    or (``bounding``) only the number of particles in those cells, into bound[a + 1]."""
    dim = len(periods)
    radius2 = radius * radius
    for a in prange(len(position)):
        found = 0
        base = bound[a]
        own = cells[a]
        cell_a0 = own // (shape[1] * shape[2]) if dim == 3 else own // shape[1]
        cell_a1 = (own // shape[2]) % shape[1] if dim == 3 else own % shape[1]
        cell_a2 = own % shape[2] if dim == 3 else 0
        span0 = min(shape[0], 3)
        span1 = min(shape[1], 3)
        span2 = min(shape[2], 3) if dim == 3 else 1
        for i0 in range(span0):
            c0 = _neighbour_cell(i0, cell_a0, shape[0], periods[0])
            if c0 < 0:
                continue
            for i1 in range(span1):
                c1 = _neighbour_cell(i1, cell_a1, shape[1], periods[1])
                if c1 < 0:
                    continue
                for i2 in range(span2):
                    cell = c0 * shape[1] + c1
                    if dim == 3:
                        c2 = _neighbour_cell(i2, cell_a2, shape[2], periods[-1])
                        if c2 < 0:
                            continue
                        cell = cell * shape[2] + c2
                    if bounding:
                        found += starts[cell + 1] - starts[cell]
                        continue
                    for slot in range(starts[cell], starts[cell + 1]):
                        b = order[slot]
                        if b == a or (a >= n_fluid and b >= n_fluid):
                            continue
                        r = separation(position, a, b, periods)[3]
                        if r * r <= radius2:
                            rows[base + found] = b
                            found += 1
        if bounding:
            bound[a + 1] = found
        else:
            counts[a] = found
            if sort:
                rows[base:base + found].sort()


@njit(cache=True, inline="always")
def _neighbour_cell(step, own, count, period):
    """Cell index along one axis for step 0, 1, 2 around ``own`` (all cells when fewer
    than three); -1 beyond a bounded axis."""
    if count < 3:
        return step
    c = own + step - 1
    if period > 0.0:
        return c % count
    return c if 0 <= c < count else -1


@njit(parallel=True, cache=True)
def _compact(rows, bound, counts, offsets):
    out = np.empty(offsets[-1], dtype=np.int32)
    for a in prange(len(counts)):
        for k in range(counts[a]):
            out[offsets[a] + k] = rows[bound[a] + k]
    return out
