"""Particle regularisation: shifting, density diffusion and the initial relaxation.

Gather loops like sph.equations (every loop writes only its own particle's entry).

* Shifting (Sun, Colagrossi, Marrone & Zhang 2017, "The delta-plus-SPH model", JCP 325,
  eq. 29, with the Fickian law of Lind, Xu, Stansby & Rogers 2012, JCP 231): the fluid
  particles move by dr_a = -D sum_b V_b (1 + R (W_ab / W(dx))^n) grad_a W_ab with
  D = A h U dt (Sun's CFL Ma (2h)^2 with U the reference speed), R = 0.2, n = 4, and the
  velocity (and a continuity density) corrected by the Taylor step dr . grad (Lind 2012
  sect. 3.3). Wall particles count in the concentration gradient; a particle never moves
  more than half of its distance to the surface of any wall neighbour towards it. Where
  walls or open ends bound the fluid, a continuity density's mean over the free fluid is
  then kept at the mean of the kernel sums sum_b m_b W_ab of the same positions (walls
  included), plus its offset at t = 0 (System.keep_continuity_mean, one amount for
  every particle): the continuity rate of the fluid velocity sums to the kernel sum's
  rate only for particles that move with it, so without this the mean drifts (channel
  Re 100 from a random layout, 12 across: +8.3 % in 0.22 s; 40 across: stopped at a
  density deviation of 0.1 at t = 0.40 s), and in an open duct the particles gather
  towards the outlet (channel Re 100, 10 across: +9 % there, the outflow 7 % slow). In a
  fully periodic fluid the Taylor step is kept from changing the mean instead (the mean
  kernel sum moves with the disorder alone there). The kernel sum particle by particle
  would carry the disorder's noise that the continuity density exists to avoid (with the
  shift's rate sum_b m_b (dv_a - dv_b) . grad W_ab per particle: error_l2 1.6-2.6 % at 40
  across). That rate summed and spread uniformly mended the channel but drove the Wendland
  vortex's mean down until it diverged: its shift, at the stability cap, is too large a
  step for a rate.
* Density diffusion (Molteni & Colagrossi 2009, CPC 180, eq. 9): drho_a/dt +=
  2 delta h c0 sum_b V_b (rho_a - rho_b) (r_ab . grad_a W_ab) / r_ab^2 over fluid
  neighbours (zero flux through the walls); the pair term times V_a is antisymmetric, so
  sum_a V_a drho_a/dt is unchanged. It is computed with the continuity rate in the force
  pass (sph.equations.accelerations).
* Relaxation before t = 0 (the packing stage of SPHinXsys, Zhu, Zhang & Hu 2021, CPC 258):
  the same shifting, driven by the concentration gradient alone with the walls fixed,
  until the kernel-summed density of the layout is nearly uniform.

When ``auto`` turns them on (sph.solver.remedies): relaxation and shifting for a
disordered start (random layout or jitter > 0); shifting, continuity density and
density diffusion for the Taylor-Green vortex, whose particles leave any lattice;
nothing on a lattice channel, which runs bit for bit as with ``none``. Shifting stays
off where lattice rows slide past the walls (the channel at Re 100): there the shift's
diffusivity A h U dt at the default A exceeds the explicit diffusion's stability limit,
and a smaller A trades the rows' instability for a vibration of its own. Measured by
the studies ``extremes_layout``, ``extremes_jitter``, ``extremes_shifting``,
``extremes_relaxation`` and ``tradeoff_taylor_green*`` of ``config/extended.yaml``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .equations import (PAIR_MATH, anti_clustering, inverse_or_zero, kernel_norm,
                        minimum_image, separation, third, wrap)
from .kernels import shape, shape_derivative


@njit(cache=True, inline="always")
def _wall_depth(rx, ry, rz, w, walls, periods):
    """Distance of a (at r_ab from wall particle b = n_fluid + w) to b's (tangent) wall surface."""
    nx = walls.normal[w, 0]
    ny = walls.normal[w, 1]
    nz = third(walls.normal, w, periods)
    return -(nx * rx + ny * ry + nz * rz) - walls.distance[w], nx, ny, nz


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def shift_displacement(particles, pairs, walls, smoothing, coefficient, w_dx, cap,
                       fluid_volume, dr):
    """dr_a = -coefficient * sum_b V_b (1 + R (W/W_dx)^n) grad_a W_ab, capped at ``cap`` and
    kept on the fluid side of every wall neighbour (see the module docstring), with
    V_b = m_b / rho_b, or ``fluid_volume`` > 0 for every particle (the relaxation; the run
    takes the same sum from shift_sums, with the gradients of its Taylor terms). The wall
    guarantee needs ``cap`` <= half the Verlet skin: a particle without wall neighbours is
    then farther from every wall than it can move."""
    pos = particles.pos
    mass = particles.mass
    rho = particles.rho
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    periods = smoothing.periods
    norm_w = kernel_norm(smoothing.sigma, h, periods)
    norm = norm_w / h
    inv_h = 1.0 / h
    for a in prange(particles.n_fluid):
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            rx, ry, rz, r = separation(pos, a, b, periods)
            q = r * inv_h
            volume = fluid_volume if fluid_volume > 0.0 else mass[b] / rho[b]
            f = (volume * norm * shape_derivative(code, q) * inverse_or_zero(r)
                 * anti_clustering(shape(code, q), norm_w, w_dx))
            gx += f * rx
            gy += f * ry
            gz += f * rz
        _limited_shift(a, -coefficient * gx, -coefficient * gy, -coefficient * gz, cap, 1.0,
                       particles, pairs, walls, periods, dr)


def shift_sum_columns(dim: int) -> int:
    """Columns of shift_sums' rows: concentration gradient, grad u, grad rho, kernel sum."""
    return 2 * dim + dim * dim + 1


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def shift_sums(particles, pairs, smoothing, w_dx, sums):
    """Row a of ``sums``: the concentration gradient sum_b V_b (1 + R (W/W_dx)^n)
    grad_a W_ab, then grad u = sum_b V_b (u_b - u_a) grad_a W_ab row by row, then
    grad rho likewise (V_b = m_b / rho_b; walls count, with their extrapolated velocity
    and density), then the kernel sum sum_b m_b W_ab (self and walls included):
    what shift_velocity turns into the run's shift, and the density's mean."""
    pos = particles.pos
    vel = particles.vel
    mass = particles.mass
    rho = particles.rho
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    periods = smoothing.periods
    norm_w = kernel_norm(smoothing.sigma, h, periods)
    norm = norm_w / h
    inv_h = 1.0 / h
    three = len(periods) == 3
    self_shape = shape(code, 0.0)
    for a in prange(particles.n_fluid):
        c0 = c1 = c2 = 0.0
        u00 = u01 = u02 = u10 = u11 = u12 = u20 = u21 = u22 = 0.0
        d0 = d1 = d2 = 0.0
        kernel_sum = mass[a] * self_shape
        ua, va, wa, rho_a = vel[a, 0], vel[a, 1], third(vel, a, periods), rho[a]
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            rx, ry, rz, r = separation(pos, a, b, periods)
            q = r * inv_h
            vw = mass[b] / rho[b] * norm * shape_derivative(code, q) * inverse_or_zero(r)
            kshape = shape(code, q)  # zero beyond the support
            cw = vw * anti_clustering(kshape, norm_w, w_dx)
            kernel_sum += mass[b] * kshape
            e0 = (vel[b, 0] - ua) * vw
            e1 = (vel[b, 1] - va) * vw
            e = (rho[b] - rho_a) * vw
            c0 += cw * rx
            c1 += cw * ry
            u00 += e0 * rx
            u01 += e0 * ry
            u10 += e1 * rx
            u11 += e1 * ry
            d0 += e * rx
            d1 += e * ry
            if three:  # numba compiles the 2D loop without these
                e2 = (vel[b, 2] - wa) * vw
                c2 += cw * rz
                u02 += e0 * rz
                u12 += e1 * rz
                u20 += e2 * rx
                u21 += e2 * ry
                u22 += e2 * rz
                d2 += e * rz
        kernel_sum *= norm_w
        if three:
            _store(sums, a, (c0, c1, c2, u00, u01, u02, u10, u11, u12, u20, u21, u22, d0, d1,
                             d2, kernel_sum))
        else:
            _store(sums, a, (c0, c1, u00, u01, u10, u11, d0, d1, kernel_sum))


@njit(cache=True, inline="always")
def _store(sums, a, row):
    for k in range(len(row)):
        sums[a, k] = row[k]


@njit(parallel=True, cache=True)
def shift_velocity(particles, pairs, walls, periods, sums, coefficient, cap, dt, dv, du, drho):
    """The shift as a transport velocity, from ``sums`` (shift_sums): dv_a = -coefficient *
    (concentration gradient), at most ``cap`` (m/s) and such that a step dt dv_a moves no
    particle more than half its distance to a wall neighbour's surface towards it; and the
    rates it adds to the particle's velocity and density, which are sampled at a point
    moving with dv_a relative to the fluid: du_a = (grad u)_a . dv_a and
    drho_a = (grad rho)_a . dv_a (Lind et al. 2012's Taylor correction, per unit time)."""
    dim = len(periods)
    for a in prange(particles.n_fluid):
        gz = sums[a, 2] if dim == 3 else 0.0
        _limited_shift(a, -coefficient * sums[a, 0], -coefficient * sums[a, 1],
                       -coefficient * gz, cap, dt, particles, pairs, walls, periods, dv)
        for c in range(dim):
            total = 0.0
            for e in range(dim):
                total += sums[a, dim + c * dim + e] * dv[a, e]
            du[a, c] = total
        total = 0.0
        for e in range(dim):
            total += sums[a, dim + dim * dim + e] * dv[a, e]
        drho[a] = total


@njit(cache=True, inline="always")
def _limited_shift(a, sx, sy, sz, cap, dt, particles, pairs, walls, periods, out):
    """out_a = (sx, sy, sz) capped at ``cap``, then such that dt out_a moves a no more than
    half the distance to each wall neighbour's surface towards it."""
    length = math.sqrt(sx * sx + sy * sy + sz * sz)
    if length > cap:
        s = cap / length
        sx, sy, sz = sx * s, sy * s, sz * s
    n_fluid = particles.n_fluid
    for k in range(pairs.offsets[a], pairs.offsets[a + 1]):
        b = pairs.neighbours[k]
        if b < n_fluid:
            continue
        rx, ry, rz, r = separation(particles.pos, a, b, periods)
        depth, nx, ny, nz = _wall_depth(rx, ry, rz, b - n_fluid, walls, periods)
        towards = sx * nx + sy * ny + sz * nz
        limit = 0.5 * max(depth, 0.0) / dt
        if towards > limit:
            excess = towards - limit
            sx -= excess * nx
            sy -= excess * ny
            sz -= excess * nz
    out[a, 0] = sx
    out[a, 1] = sy
    if len(periods) == 3:
        out[a, 2] = sz


@njit(cache=True)
def apply_shift(pos, dr, n_fluid, periods, reference):
    """pos += dr with the periodic wrap; returns the largest displacement since
    ``reference`` (the positions of the last neighbour-list build)."""
    largest = 0.0
    dim = pos.shape[1]
    for a in range(n_fluid):
        moved = 0.0
        for c in range(dim):
            x = wrap(pos[a, c] + dr[a, c], periods[c])
            pos[a, c] = x
            d = minimum_image(x - reference[a, c], periods[c])
            moved += d * d
        largest = max(largest, moved)
    return math.sqrt(largest)


def kernel_at_spacing(system, dx: float) -> float:
    dim = system.dim
    return system.sigma / system.h**dim * float(shape(system.kcode, dx / system.h))


def relax(system, dx: float, iterations: int, tolerance: float) -> tuple[int, float, float]:
    """Settle the fluid particles (walls fixed) before t = 0: shifting along minus the
    concentration gradient, V = dx^dim for every particle, D = 0.25 h^2 per iteration and at
    most 0.1 dx per iteration, until the kernel sum of the nominal volumes,
    C_a = sum_b V W_ab, is within ``tolerance`` of its lattice value everywhere (checked every
    10 iterations) or ``iterations`` are spent. Returns (iterations used, initial and final
    max |C / C_lattice - 1|)."""
    n = system.n_fluid
    volume = dx**system.dim
    dr = np.zeros((n, system.dim))
    w_dx = kernel_at_spacing(system, dx)
    lattice = _lattice_sum(system, dx)
    first = residual = _concentration_residual(system, volume, lattice)
    used = 0
    for used in range(1, iterations + 1):
        nl = system.nlist
        shift_displacement(system.particles(), system.pairs(), system.walls(),
                           system.smoothing(), 0.25 * system.h**2, w_dx, 0.1 * dx, volume, dr)
        moved = apply_shift(system.pos, dr, n, system.periods, nl.reference)
        if moved >= 0.5 * system.skin:
            system.update_neighbours()
        if used % 10 == 0 or used == iterations:
            residual = _concentration_residual(system, volume, lattice)
            if residual < tolerance:
                break
    system.update_neighbours()
    return used, first, residual


def _lattice_sum(system, dx):
    """sum over the ideal lattice of dx^dim W: the concentration of a perfect packing."""
    reach = math.ceil(system.support * system.h / dx)
    offsets = np.arange(-reach, reach + 1) * dx
    grids = np.meshgrid(*([offsets] * system.dim))
    q = np.sqrt(sum(g * g for g in grids)).ravel() / system.h
    total = sum(float(shape(system.kcode, x)) for x in q if x < system.support)
    return dx**system.dim * system.sigma / system.h**system.dim * total


@njit(parallel=True, cache=True)
def _concentration(particles, pairs, smoothing, volume, out):
    pos = particles.pos
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    periods = smoothing.periods
    norm = kernel_norm(smoothing.sigma, h, periods)
    for a in prange(particles.n_fluid):
        total = shape(code, 0.0)
        for k in range(offsets[a], offsets[a + 1]):
            q = separation(pos, a, neighbours[k], periods)[3] / h
            total += shape(code, q)
        out[a] = volume * norm * total


def _concentration_residual(system, volume, lattice):
    out = np.empty(system.n_fluid)
    _concentration(system.particles(), system.pairs(), system.smoothing(), volume, out)
    return float(np.abs(out / lattice - 1).max())
