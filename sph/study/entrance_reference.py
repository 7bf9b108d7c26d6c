"""Development of laminar flow from a flat inlet: a steady incompressible Navier-Stokes
reference for the open ducts' measured development (sph.scenes.open_flow).

The problem of Durst et al. 2005 (J. Fluids Eng. 127, 1154): uniform u = U, v = 0 on the
inlet plane, no-slip walls from it on, fully developed far downstream. Their correlation
is a fit of such solutions; where it blends its two limits (Re ~ 10) the fit and the
solution differ by a few percent, so the open study sets the SPH line beside this
solution as well as beside the correlation.

Second-order finite volumes on a staggered (MAC) grid over the half-section, axis to wall
(plane: the channel's mid-plane; axisymmetric: the pipe, Patankar 1980 ch. 6), central
differences for the advection, Picard iteration on it, one sparse direct solve per
iteration. Outlet: zero axial gradient, pressure pinned there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

from ..scenes import open_channel, open_pipe
from ..scenes.open_flow import durst_length, entrance_length

#: cells across the half-section (axis to wall). Measured, L_e from 10 -> 20 -> 40 cells:
#: channel Re 10 0.8100 -> 0.8019 -> 0.8000 (second order: 40 is within 0.1 % of the
#: limit), Re 100 4.682 -> 4.669 -> 4.666; pipe Re 10 0.8903 -> 0.8773 -> 0.8742
CELLS_ACROSS = 40
#: Picard iterations stop when the largest velocity change / U falls below this
TOLERANCE = 1e-10
MAXIMUM_ITERATIONS = 60


@dataclass(frozen=True)
class Development:
    """Centre-line speed along the duct over its developed value (at the outlet)."""
    x_over_d: np.ndarray
    ratio: np.ndarray
    developed_centreline: float  # / U: 1.5 (channel) or 2 (pipe) in the continuum
    flux: np.ndarray  # flow rate through each grid face along the duct / the inflow's
    reynolds: float
    axisymmetric: bool
    iterations: int

    def length_over_d(self, fraction: float = 0.99) -> float:
        """Where the ratio first reaches ``fraction``, read as the SPH line is
        (sph.scenes.open_flow.entrance_length: linear between grid faces)."""
        return entrance_length(self.x_over_d, self.ratio, 1.0, fraction)


def development(reynolds: float, axisymmetric: bool, length_over_d: float | None = None,
                cells_across: int | None = None) -> Development:
    """Steady flow from a flat inlet at Re = U D / nu (U the mean speed, D the channel's
    width or the pipe's diameter), in units D = U = 1, over ``length_over_d`` (default:
    twice Durst et al.'s length plus 2 D, so the outlet is developed) with
    ``cells_across`` cells from the axis to the wall (default CELLS_ACROSS)."""
    if not reynolds > 0:
        raise ValueError(f"reynolds must be > 0, got {reynolds}")
    if length_over_d is None:
        duct = (open_pipe if axisymmetric else open_channel).DUCT
        length_over_d = 2 * durst_length(duct, reynolds, 1.0) + 2
    radius, nu = 0.5, 1.0 / reynolds
    n = int(CELLS_ACROSS if cells_across is None else cells_across)
    d = radius / n
    nx = int(math.ceil(length_over_d / d))
    centre = (np.arange(n) + 0.5) * d  # u and p rows
    face = np.arange(n + 1) * d  # v rows
    metric_centre = centre if axisymmetric else np.ones(n)
    metric_face = face if axisymmetric else np.ones(n + 1)
    count_u, count_v = (nx + 1) * n, nx * (n + 1)
    index_u = np.arange(count_u).reshape(nx + 1, n)
    index_v = count_u + np.arange(count_v).reshape(nx, n + 1)
    index_p = count_u + count_v + np.arange(nx * n).reshape(nx, n)
    total = count_u + count_v + nx * n
    u = np.ones((nx + 1, n))
    v = np.zeros((nx, n + 1))
    for iteration in range(1, MAXIMUM_ITERATIONS + 1):
        rows, cols, vals = [], [], []
        rhs = np.zeros(total)

        def put(r, c, value):
            r, c = np.broadcast_arrays(r, c)
            rows.append(r.ravel())
            cols.append(c.ravel())
            vals.append(np.broadcast_to(value, r.shape).ravel().astype(float))

        # ---- axial momentum at interior faces i = 1..nx-1
        i, j = np.meshgrid(np.arange(1, nx), np.arange(n), indexing="ij")
        r_u = index_u[i, j]
        uc = u[i, j]
        vc = 0.25 * (v[i - 1, j] + v[i, j] + v[i - 1, j + 1] + v[i, j + 1])
        axial = nu / d**2
        up = metric_face[j + 1] / metric_centre[j] * nu / d**2  # radial diffusion to j+1
        lower = j > 0  # at the axis: ghost = u (symmetry), so no diffusive flux
        down = np.where(lower, metric_face[j] / metric_centre[j] * nu / d**2, 0.0)
        put(r_u, index_u[i + 1, j], -axial + uc / (2 * d))
        put(r_u, index_u[i - 1, j], -axial - uc / (2 * d))
        diagonal = 2 * axial + up + down
        inner = j < n - 1
        put(r_u[inner], index_u[i, np.minimum(j + 1, n - 1)][inner], (-up + vc / (2 * d))[inner])
        # at the wall the ghost is -u (no slip), at the axis +u: both fold into the diagonal
        diagonal = diagonal + np.where(inner, 0.0, up - vc / (2 * d))
        diagonal = diagonal + np.where(lower, 0.0, -vc / (2 * d))
        put(r_u[lower], index_u[i, np.maximum(j - 1, 0)][lower], (-down - vc / (2 * d))[lower])
        put(r_u, r_u, diagonal)
        put(r_u, index_p[i, j], 1 / d)
        put(r_u, index_p[i - 1, j], -1 / d)
        # inlet: u = U; outlet: zero gradient
        put(index_u[0], index_u[0], 1.0)
        rhs[index_u[0]] = 1.0
        put(index_u[nx], index_u[nx], 1.0)
        put(index_u[nx], index_u[nx - 1], -1.0)
        # ---- radial momentum at interior faces j = 1..n-1
        i, j = np.meshgrid(np.arange(nx), np.arange(1, n), indexing="ij")
        r_v = index_v[i, j]
        vc = v[i, j]
        uc = 0.25 * (u[i, j - 1] + u[i + 1, j - 1] + u[i, j] + u[i + 1, j])
        # d/dr (1/m d(m v)/dr) at face j, m the metric (r or 1)
        up = metric_face[j + 1] / metric_centre[j] * nu / d**2
        mid = (metric_face[j] / metric_centre[j] + metric_face[j] / metric_centre[j - 1]) * nu / d**2
        down = metric_face[j - 1] / metric_centre[j - 1] * nu / d**2
        put(r_v, index_v[i, j + 1], -up + vc / (2 * d))
        put(r_v, index_v[i, j - 1], -down - vc / (2 * d))
        diagonal = 2 * axial + mid
        east = i < nx - 1
        put(r_v[east], index_v[np.minimum(i + 1, nx - 1), j][east], (-axial + uc / (2 * d))[east])
        west = i > 0
        put(r_v[west], index_v[np.maximum(i - 1, 0), j][west], (-axial - uc / (2 * d))[west])
        # inlet v = 0: ghost -v; outlet zero gradient: ghost +v
        diagonal = diagonal - np.where(west, 0.0, -axial - uc / (2 * d))
        diagonal = diagonal + np.where(east, 0.0, -axial + uc / (2 * d))
        put(r_v, r_v, diagonal)
        put(r_v, index_p[i, j], 1 / d)
        put(r_v, index_p[i, j - 1], -1 / d)
        for edge in (0, n):
            put(index_v[:, edge], index_v[:, edge], 1.0)
        # ---- continuity per cell (one row replaced by the outlet's pressure datum)
        i, j = np.meshgrid(np.arange(nx), np.arange(n), indexing="ij")
        r_p = index_p[i, j]
        datum = index_p[nx - 1, 0]
        keep = r_p != datum
        put(r_p[keep], index_u[i + 1, j][keep], 1 / d)
        put(r_p[keep], index_u[i, j][keep], -1 / d)
        put(r_p[keep], index_v[i, j + 1][keep], (metric_face[j + 1] / (metric_centre[j] * d))[keep])
        put(r_p[keep], index_v[i, j][keep], (-metric_face[j] / (metric_centre[j] * d))[keep])
        put(datum, datum, 1.0)
        matrix = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(total, total))
        solution = sparse_linalg.spsolve(matrix, rhs)
        new_u = solution[:count_u].reshape(nx + 1, n)
        new_v = solution[count_u:count_u + count_v].reshape(nx, n + 1)
        change = float(np.abs(new_u - u).max())
        u, v = new_u, new_v
        if change < TOLERANCE:
            break
    else:
        raise RuntimeError(f"flat-inlet reference at Re {reynolds}: Picard did not converge "
                           f"in {MAXIMUM_ITERATIONS} iterations (last change {change:.2e})")
    # the centre line from the two rows beside the axis (u = a + b r^2)
    centreline = (9 * u[:, 0] - u[:, 1]) / 8
    flux = (u * metric_centre).sum(axis=1) / metric_centre.sum()
    return Development(x_over_d=np.arange(nx + 1) * d, ratio=centreline / centreline[-1],
                       developed_centreline=float(centreline[-1]), flux=flux,
                       reynolds=float(reynolds), axisymmetric=bool(axisymmetric),
                       iterations=iteration)
