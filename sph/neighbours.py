"""Verlet neighbour lists in compressed-row form, built with a periodic k-d tree.

Particles move far less than one spacing over a whole run here, so a list built
with a skin is reused for many steps and rebuilt only when some particle has
moved more than half the skin (Verlet 1967).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class NeighbourList:
    offsets: np.ndarray  # (n_total + 1,) int64: row a is neighbours[offsets[a]:offsets[a+1]]
    neighbours: np.ndarray  # int32, sorted within each row
    radius: float  # search radius = support + skin, m
    reference: np.ndarray  # positions at build time, to decide when to rebuild

    @property
    def pairs(self) -> int:
        return int(self.offsets[-1])


def build(position: np.ndarray, n_fluid: int, radius: float, periods) -> NeighbourList:
    """All fluid-fluid and fluid-wall pairs closer than ``radius``.

    Axis k is periodic with period ``periods[k]`` when it is positive and bounded
    otherwise. Wall-wall pairs are never needed.
    """
    columns, box = [], []
    for k, period in enumerate(periods):
        coordinate = position[:, k]
        if period > 0:
            wrapped = np.mod(coordinate, period)
            wrapped[wrapped >= period] -= period
            columns.append(wrapped)
            box.append(period)
        else:
            # a box far larger than the extent makes the wrap-around unreachable
            low, extent = coordinate.min(), np.ptp(coordinate)
            columns.append(coordinate - low)
            box.append(4 * (extent + radius) + 1e-300)
    tree = cKDTree(np.column_stack(columns), boxsize=box)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    pairs = pairs[(pairs[:, 0] < n_fluid) | (pairs[:, 1] < n_fluid)]
    total = len(position)
    # one int64 key per directed pair, sorted: the lexsort (source, then target) order,
    # ~12x faster than np.lexsort (1.3 ms against 16 ms for 150k pairs)
    key = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64) * total
    key += np.concatenate([pairs[:, 1], pairs[:, 0]])
    key.sort()
    source, target = np.divmod(key, total)
    counts = np.bincount(source, minlength=total)
    offsets = np.zeros(total + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return NeighbourList(offsets, target.astype(np.int32), radius, position.copy())
