"""The discretised equations, as gather loops over the neighbour list.

Arrays hold fluid particles first (indices < n_fluid), then wall particles.
Every loop writes only its own particle's entry: no atomics, and the results
do not depend on the number of threads.

The loops know no geometry. The dimension is the length of ``periods`` (a tuple
of 2 or 3 floats, 0 = not periodic along that axis), so numba compiles one
specialisation per dimension and the 2D one never touches a third column.
Walls are described per wall particle: outward unit normal (from the fluid into
the wall), distance behind the wall surface and the surface velocity.

The loops take a few named bundles (namedtuples: Particles, Pairs, Walls, Smoothing,
EquationOfState, Model, Rates) and, as model switches, optional arrays that are None
where a term is off. Inside a ``prange`` loop, write only to arrays unpacked from a
bundle beforehand, one name per line (``acc = rates.acc``): in a parallel loop numba
0.68 drops writes made through the tuple itself (``rates.acc[a, 0] = ...``) and to
arrays unpacked four or more at once (``a, b, c, d = t.a, t.b, t.c, t.d``).

Design, in short (the reasons in the docstrings of ``accelerations``,
``extrapolate_walls`` and ``quadratic_difference``): the viscous term is Morris,
Fox & Zhu's laminar form with mu = rho nu and no analytic term is ever added to the
particles; the Laplacian correction removes the resolution-independent viscosity
error of a kernel sum at fixed h/dx (trace form, or the 2D tensor form in walled
flows, whose lattice rows slide past each other); the quadratic wall model is exact for the steady
channel, pipe and Couette profiles, where Morris's linear and Adami's mirror walls
are not; the wall pressure takes its head term from the body force's wall-normal
part only; a background pressure keeps the pair forces repulsive where rows slide
(walled flows).
Their effect on the error is measured by the studies ``tradeoff*`` and
``extremes_c``, ``extremes_re`` of ``config/extended.yaml``.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from .kernels import QUINTIC_BRANCH_FREE, shape, shape_derivative

# Pair loops may use reciprocals and fused multiply-adds; NaN and infinity keep their
# IEEE meaning so the health check still sees a blow-up. No "reassoc": with it, a loop
# numba compiled in-process and the same loop loaded from its cache gave results that
# differed at round-off (1e-22 in the accelerations of a thesis case), so the first run
# on a machine was not bit-identical to later ones (tests/test_reproducibility.py); the
# bench showed no cost within its noise. "contract" (fused multiply-adds) keeps the bits the
# same on every CPU that has FMA: the loops compiled for haswell (AVX2), skylake-avx512 and
# znver5 gave bit-identical trajectories on one machine; only a CPU without FMA (numba's
# "generic" target) differs, at round-off, as glibc's libm does there too.
PAIR_MATH = {"nsz", "arcp", "contract"}


@njit(cache=True, inline="always")
def minimum_image(d, period):
    if period > 0.0:
        if d > 0.5 * period:
            d -= period
        elif d < -0.5 * period:
            d += period
    return d


@njit(cache=True, inline="always")
def wrap(x, period):
    """x folded into [0, period) along a periodic axis (period > 0), unchanged otherwise."""
    if period > 0.0:
        x -= period * math.floor(x / period)
        if x >= period:  # floor rounding can leave x == period
            x -= period
    return x


@njit(cache=True, inline="always")
def separation(pos, a, b, periods):
    """(x, y, z, |r|) of r_a - r_b, nearest periodic image; z = 0 in 2D."""
    rx = minimum_image(pos[a, 0] - pos[b, 0], periods[0])
    ry = minimum_image(pos[a, 1] - pos[b, 1], periods[1])
    rz = 0.0
    if len(periods) == 3:
        rz = minimum_image(pos[a, 2] - pos[b, 2], periods[-1])
    return rx, ry, rz, math.sqrt(rx * rx + ry * ry + rz * rz)


@njit(cache=True, inline="always")
def inverse_or_zero(r):
    """1/r, 0 for coincident particles."""
    return 1.0 / r if r > 0.0 else 0.0


@njit(cache=True, inline="always")
def outside(kcode, q, support):
    """Whether a pair loop skips a candidate: beyond the support, except with the
    branch-free kernel of disordered particles (sph.kernels.QUINTIC_BRANCH_FREE), whose
    loops take every candidate (the kernels vanish beyond their support). On lattices the
    branch is predictable and skipping the candidates outside the support (25-60 % of the
    Verlet list, most in 3D) saves their work: the pipe ran 1.5x slower without it. In
    disorder it mispredicts: the vortex ran 4 % faster without it."""
    return kcode != QUINTIC_BRANCH_FREE and q >= support


TENSILE_R, TENSILE_N = 0.2, 4  # Sun et al. 2017's anti-clustering term (Monaghan 2000)


@njit(cache=True, inline="always")
def anti_clustering(kshape, norm_w, w_dx):
    """1 + R (W(q) / W(dx))^n, the weight of the shifting's concentration gradient
    (sph.regularisation), from the kernel's shape f(q) = W(q) / norm_w (sph.kernels.shape,
    which the caller may need as well); norm_w = sigma / h^dim."""
    ratio = norm_w * kshape / w_dx
    return 1.0 + TENSILE_R * ratio**TENSILE_N


@njit(cache=True, inline="always")
def third(array, i, periods):
    """array[i, 2] in 3D, 0 in 2D."""
    if len(periods) == 3:
        return array[i, 2]
    return 0.0


@njit(cache=True, inline="always")
def kernel_norm(sigma, h, periods):
    """sigma_dim / h^dim."""
    if len(periods) == 3:
        return sigma / (h * h * h)
    return sigma / (h * h)


@njit(cache=True, inline="always")
def pressure_from_density(rho, rho0, c0, gamma, tait):
    """Tait (Monaghan 1994; thesis eq. 1.44) or linear equation of state."""
    if tait:
        return rho0 * c0 * c0 / gamma * ((rho / rho0) ** gamma - 1.0)
    return c0 * c0 * (rho - rho0)


@njit(cache=True, inline="always")
def density_from_pressure(p, rho0, c0, gamma, tait):
    if tait:
        base = 1.0 + p * gamma / (rho0 * c0 * c0)
        return rho0 * max(base, 1e-12) ** (1.0 / gamma)
    return rho0 + p / (c0 * c0)


@njit(cache=True)
def densities_from_pressures(pressures, rho0, c0, gamma, tait):
    """density_from_pressure over an array, with the loops' own pow (numpy's array power
    takes a SIMD path chosen by the CPU, and its last bit differs between them)."""
    rho = np.empty_like(pressures)
    for a in range(len(pressures)):
        rho[a] = density_from_pressure(pressures[a], rho0, c0, gamma, tait)
    return rho


# ---- what the loops take: a few named bundles (numba compiles one loop per bundle type) ----

#: the kernel as the loops evaluate it: integer code (sph.kernels), h (m), the dimension's
#: normalisation sigma, the support radius / h, and the period per axis (0 = bounded; the
#: tuple's length is the dimension, so each dimension gets its own compiled loop)
Smoothing = namedtuple("Smoothing", "code h sigma support periods")
#: particle state, fluid first (indices < n_fluid), then walls; ``vel`` is the velocity the
#: forces see; ``inv_rho`` and ``p_over_rho2`` come from the equation of state (see state)
Particles = namedtuple("Particles", "pos vel mass rho p inv_rho p_over_rho2 n_fluid")
#: the Verlet list in compressed rows: particle a's neighbours are
#: neighbours[offsets[a]:offsets[a + 1]] (sph.neighbours)
Pairs = namedtuple("Pairs", "offsets neighbours")
#: per wall particle: unit normal from the fluid into the wall, distance behind the wall
#: surface, the surface's velocity, its curvature (1/m, 0 = flat) and the axis along which
#: a curved wall is flat; ``model`` is MIRROR, LINEAR or QUADRATIC (see wall_difference)
Walls = namedtuple("Walls", "normal distance velocity curvature axis model")
#: Tait or linear equation of state; the pressure gradient sees (p + p_background) x
#: gradient_scale (1, or the lattice's first-moment renormalisation in a pressure-driven flow,
#: sph.scheme)
EquationOfState = namedtuple("EquationOfState",
                             "rho0 c0 gamma tait p_background gradient_scale")
#: constants of the momentum and continuity terms: viscosity nu and its regularisation
#: eta^2 (m^2), the body force per axis, Monaghan's alpha (with c0), the density
#: diffusion's 2 delta h c0 and the smoothing correction's c (m^2; 0 = off)
Model = namedtuple("Model", "nu eta2 force alpha c0 diffusion_scale smoothing_c")
#: what a force pass writes per fluid particle: the acceleration, and for the next pass the
#: Laplacian correction of this configuration (trace, or the tensor form's C), nu L_h u
#: (the smoothing correction's) and the density gradient (Antuono's); unused ones have one row
Rates = namedtuple("Rates", "acc correction tensor viscous grad_rho")


@njit(cache=True, inline="always")
def state(a, rho, p, inv_rho, p_over_rho2, eos):
    """Pressure from the equation of state and the per-particle factors of the pair loop;
    the pressure gradient sees p + p_background (see accelerations)."""
    p[a] = pressure_from_density(rho[a], eos.rho0, eos.c0, eos.gamma, eos.tait)
    inv_rho[a] = 1.0 / rho[a]
    p_over_rho2[a] = (p[a] + eos.p_background) * inv_rho[a] * inv_rho[a] * eos.gradient_scale


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def summation_density(particles, pairs, smoothing, eos):
    """rho_a = sum_b m_b W_ab over the fluid, self term included (Monaghan 1992), then the
    equation of state (one parallel region: on small cases its start costs as much as the
    sum)."""
    pos = particles.pos
    mass = particles.mass
    rho = particles.rho
    p = particles.p
    inv_rho = particles.inv_rho
    p_over_rho2 = particles.p_over_rho2
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    support = smoothing.support
    periods = smoothing.periods
    norm = kernel_norm(smoothing.sigma, h, periods)
    inv_h = 1.0 / h
    self_shape = shape(code, 0.0)
    for a in prange(particles.n_fluid):
        total = mass[a] * self_shape
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            q = separation(pos, a, b, periods)[3] * inv_h
            if not outside(code, q, support):
                total += mass[b] * shape(code, q)
        rho[a] = norm * total
        state(a, rho, p, inv_rho, p_over_rho2, eos)


@njit(parallel=True, cache=True)
def equation_of_state(particles, eos):
    rho = particles.rho
    p = particles.p
    inv_rho = particles.inv_rho
    p_over_rho2 = particles.p_over_rho2
    for a in prange(particles.n_fluid):
        state(a, rho, p, inv_rho, p_over_rho2, eos)


@njit(parallel=True, cache=True)
def extrapolate_walls(particles, pairs, walls, smoothing, eos, force):
    """Wall pressure, density and mirrored velocity from the fluid (Adami et al. 2012, eqs 22, 27).

    p_w = (sum_f p_f W_wf + g_n sum_f rho_f (r_wf . n) W_wf) / sum_f W_wf with g_n = g . n
    the body force along the wall normal n (walls move at constant velocity);
    v_w = 2 u_wall - sum_f v_f W_wf / sum_f W_wf. Adami's head uses all of g, which
    assumes hydrostatic balance; a force along the wall is balanced by wall shear, not by
    a pressure gradient, and its head term made a sawtooth wall pressure that pushed the
    rows sliding past the wall.
    """
    pos = particles.pos
    vel = particles.vel
    rho = particles.rho
    p = particles.p
    inv_rho = particles.inv_rho
    p_over_rho2 = particles.p_over_rho2
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    support = smoothing.support
    periods = smoothing.periods
    normal = walls.normal
    surface = walls.velocity
    n_fluid = particles.n_fluid
    norm = kernel_norm(smoothing.sigma, h, periods)
    three = len(periods) == 3
    for w in prange(n_fluid, len(rho)):
        s = w - n_fluid
        nx, ny, nz = normal[s, 0], normal[s, 1], third(normal, s, periods)
        g_normal = force[0] * nx + force[1] * ny + force[-1] * nz  # nz = 0 in 2D
        weight = 0.0
        pressure = 0.0
        head = 0.0
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for k in range(offsets[w], offsets[w + 1]):
            f = neighbours[k]
            rx, ry, rz, r = separation(pos, w, f, periods)
            q = r / h
            if outside(code, q, support):
                continue
            wf = norm * shape(code, q)
            weight += wf
            pressure += p[f] * wf
            head += rho[f] * (rx * nx + ry * ny + rz * nz) * wf
            ux += vel[f, 0] * wf
            uy += vel[f, 1] * wf
            uz += third(vel, f, periods) * wf
        if weight > 0.0:
            p[w] = (pressure + g_normal * head) / weight
            vel[w, 0] = 2.0 * surface[s, 0] - ux / weight
            vel[w, 1] = 2.0 * surface[s, 1] - uy / weight
            if three:
                vel[w, 2] = 2.0 * surface[s, 2] - uz / weight
        else:
            p[w] = 0.0
            for c in range(len(periods)):
                vel[w, c] = surface[s, c]
        rho[w] = density_from_pressure(p[w], eos.rho0, eos.c0, eos.gamma, eos.tait)
        inv_rho[w] = 1.0 / rho[w]
        p_over_rho2[w] = ((p[w] + eos.p_background) * inv_rho[w] * inv_rho[w]
                          * eos.gradient_scale)


MIRROR, LINEAR, QUADRATIC = 0, 1, 2  # wall velocity models, see wall_difference
WALL_MODELS = {"adami": MIRROR, "morris": LINEAR, "quadratic": QUADRATIC}
WALL_BETA_MAX = 1e3  # the lattice keeps d_a >= dx/2, so the exact extrapolation is never clamped


@njit(cache=True, inline="always")
def quadratic_difference(du, g, depth_a, depth_b, curvature):
    """v_a - v_b for a wall particle b from the wall-normal quadratic u(s) = u_w + a s + b s^2
    (s = distance into the fluid) through u_a at s = d_a, with the curvature fixed by the
    momentum balance at a wall moving at constant velocity (Du/Dt = 0 there, so
    nu lap u = -F_t, and lap u = u_ss - k u_s for a field that varies along the normal of
    a wall of curvature k): b = (k a - F_t/nu) / 2. Exact for the steady and start-up
    Poiseuille, pipe and Couette profiles up to their cubic terms; the wall-parallel
    pressure gradient, zero in those flows, is neglected."""
    slope = (du + 0.5 * g * depth_a * depth_a) / (depth_a * (1.0 + 0.5 * curvature * depth_a))
    bend = 0.5 * (curvature * slope - g)
    return du + slope * depth_b - bend * depth_b * depth_b


@njit(cache=True, inline="always")
def depth_of_fluid(rx, ry, rz, w, walls, periods):
    """(d_a, d_b): the distance of fluid particle a (at r_ab from wall particle b =
    n_fluid + w) to b's wall surface, and b's own depth behind it. The surface is the
    tangent plane at b, d_a = -n_b . r_ab - d_b, or, where b's wall is curved (curvature
    k_b > 0, concave towards the fluid, flat along its axis), the circle or cylinder of
    radius 1/k_b through b's foot point. d_a >= d_b / (WALL_BETA_MAX - 1)."""
    nx, ny, nz = walls.normal[w, 0], walls.normal[w, 1], third(walls.normal, w, periods)
    depth_b = walls.distance[w]
    curvature = walls.curvature[w]
    if curvature > 0.0:
        radius = 1.0 / curvature
        # a relative to the centre line: r_ab + (d_b + R) n_b, minus its axial part
        cx = rx + (depth_b + radius) * nx
        cy = ry + (depth_b + radius) * ny
        cz = rz + (depth_b + radius) * nz
        tx, ty, tz = walls.axis[w, 0], walls.axis[w, 1], third(walls.axis, w, periods)
        along = cx * tx + cy * ty + cz * tz
        cx -= along * tx
        cy -= along * ty
        cz -= along * tz
        depth_a = radius - math.sqrt(cx * cx + cy * cy + cz * cz)
    else:
        depth_a = -(nx * rx + ny * ry + nz * rz) - depth_b
    return max(depth_a, depth_b / (WALL_BETA_MAX - 1.0)), depth_b


@njit(cache=True, inline="always")
def wall_difference(ua, va, wa, rx, ry, rz, w, walls, force, inv_nu, periods):
    """v_a - v_b that the viscous term sees for fluid particle a and wall particle b =
    n_fluid + w, for the LINEAR and QUADRATIC models (MIRROR takes the Adami mirror
    velocity stored in vel instead). LINEAR: (1 + d_b/d_a) (v_a - u_wall), the linear
    extrapolation through the wall velocity at the wall surface (Morris, Fox & Zhu 1997,
    sect. 3.2); QUADRATIC: the wall-normal quadratic of quadratic_difference."""
    depth_a, depth_b = depth_of_fluid(rx, ry, rz, w, walls, periods)
    dux = ua - walls.velocity[w, 0]
    duy = va - walls.velocity[w, 1]
    duz = wa - third(walls.velocity, w, periods)
    if walls.model == LINEAR:
        beta = 1.0 + depth_b / depth_a
        return beta * dux, beta * duy, beta * duz
    nx, ny, nz = walls.normal[w, 0], walls.normal[w, 1], third(walls.normal, w, periods)
    curvature = walls.curvature[w]
    normal_force = force[0] * nx + force[1] * ny + force[-1] * nz
    gx = (force[0] - normal_force * nx) * inv_nu
    gy = (force[1] - normal_force * ny) * inv_nu
    gz = (force[-1] - normal_force * nz) * inv_nu
    return (quadratic_difference(dux, gx, depth_a, depth_b, curvature),
            quadratic_difference(duy, gy, depth_a, depth_b, curvature),
            quadratic_difference(duz, gz, depth_a, depth_b, curvature))


@njit(cache=True, inline="always")
def surface_force(force, acceleration, w, periods):
    """F - a_w for wall particle w whose surface accelerates at a_w: the momentum balance
    nu lap u = a_w - F there (a 3-tuple; its third entry is unused in 2D, as force[-1] is)."""
    return (force[0] - acceleration[w, 0], force[1] - acceleration[w, 1],
            force[-1] - third(acceleration, w, periods))


@njit(cache=True, inline="always")
def directional_correction(tensor, a, xx, xy, yy):
    """r_hat . C_a r_hat of the tensor Laplacian correction (2D)."""
    return tensor[a, 0] * xx + 2.0 * tensor[a, 1] * xy + tensor[a, 2] * yy


@njit(cache=True, inline="always")
def monaghan_viscosity(vr, r2, h, alpha, c0, rho_a, rho_b):
    """Pi_ab of Monaghan's artificial viscosity (Monaghan 1992; thesis eq. 1.45), for an
    approaching pair (v_ab . r_ab < 0), 0 otherwise."""
    if vr >= 0.0:
        return 0.0
    mu_ab = h * vr / (r2 + 0.01 * h * h)
    return -alpha * c0 * mu_ab * 2.0 / (rho_a + rho_b)


@njit(cache=True, inline="always")
def wall_taper(fluid_share):
    """The smoothing correction's weight at a particle whose kernel moment is
    ``fluid_share`` fluid (1 in the bulk, about 1/2 at a wall): the fluid-pair L_h f is
    one-sided next to a wall, an O(h) error there, so the correction fades out over the
    support: (2 s - 1)^2, clipped to [0, 1]."""
    w = 2.0 * fluid_share - 1.0
    if w <= 0.0:
        return 0.0
    return w * w if w < 1.0 else 1.0


@njit(cache=True, inline="always")
def wall_convergence(ua, va, wa, rx, ry, rz, w, walls, periods):
    """(v_a - v_w) . r_aw of the continuity equation's wall term, v_w the wall surface's
    normal velocity only (see accelerations)."""
    nx = walls.normal[w, 0]
    ny = walls.normal[w, 1]
    nz = third(walls.normal, w, periods)
    normal_speed = (walls.velocity[w, 0] * nx + walls.velocity[w, 1] * ny
                    + third(walls.velocity, w, periods) * nz)
    return ((ua - normal_speed * nx) * rx + (va - normal_speed * ny) * ry
            + (wa - normal_speed * nz) * rz)


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def accelerations(particles, pairs, walls, smoothing, model, correction, rates, drho=None,
                  tensor=None, viscous_prev=None, grad_rho_prev=None, wall_acceleration=None):
    """Pressure gradient, laminar viscosity, artificial viscosity and body force, and
    (``drho`` not None) the continuity density's rate in the same pass. The optional
    arrays are the model switches: None = off, in a separate compilation (numba prunes
    the ``is None`` branches), so a loop without a term is the machine code without it.

    Pressure: -sum_b m_b (p_a/rho_a^2 + p_b/rho_b^2) grad_a W_ab (thesis eq. 1.36), with
    p = the equation of state's pressure + a constant background pressure (the pair factors
    p_over_rho2, see state): it vanishes in the exact gradient, but keeps the pair forces
    repulsive, so rows sliding past each other stay a lattice.
    Viscosity: sum_b m_b (mu_a + mu_b)/(rho_a rho_b) r_ab.grad_a W_ab/(r^2 + eta^2) v_ab
    (Morris, Fox & Zhu 1997, eq. 8), with mu = rho nu so the fluid has exactly nu; for a
    wall neighbour v_ab is the wall model's (wall_difference).
    Laplacian correction: the viscous pair term is scaled by (c_a + c_b)/2 (c_a for a wall
    neighbour), where c = ``correction``; this configuration's c_a = 1 / moment_a,
    moment_a = sum_b V_b (-r dW/dr) r^2/(r^2+eta^2) / dim (1 for an exact quadrature of the
    kernel: the trace of the Laplacian renormalisation of Fatehi & Manzari 2011), goes to
    rates.correction; all ones switch the correction off.
    Tensor form (2D, ``tensor``): c_a is r_hat . C_a r_hat, with C_a the symmetric 2 x 2
    matrix that makes sum_b V_b (-r dW/dr)/(r^2+eta^2) (r_hat . C_a r_hat) r_ab r_ab the
    identity (tensor_from_moments; this configuration's goes to rates.tensor), so the
    operator is exact for every quadratic field, not only in the trace.
    Smoothing correction (``viscous_prev``, fluid pairs only): the kernel Laplacian L_h has
    the symbol -k^2 (1 - c k^2 + O(h^4)), so L = L_h - c L_h^2 to fourth order; the viscous
    acceleration gets -c w_a L_h(f) with f = nu L_h u of an earlier pass (``viscous_prev``),
    and this pass's nu L_h u goes to rates.viscous; w_a = wall_taper of the fluid share of
    a's kernel moment, 1 away from walls. Measured (Womersley alpha 4, rkl2), untapered ->
    tapered: error_l2 pipe 20 across 0.080 -> 0.050 %, 12 across 0.29 -> 0.19 %, channel 10
    across 0.92 -> 0.63 %, 20 across 0.156 -> 0.096 %. Its price: near a wall the pair sum
    no longer cancels, a small net force, which the momentum balance's wall stress reads
    as 0.5 degrees more phase lag at 10 across (none left at 40). Tapering the field
    instead (L_h(w f)) or the pair (w_a + w_b)/2 conserves momentum but measured worse than
    no taper (channel 20 across 0.37 and 0.19 %).
    Accelerating walls (``wall_acceleration``, per wall particle, of a time-dependent
    driving): at a wall surface moving with acceleration a_w the momentum balance is
    nu lap u = a_w - F, so the quadratic wall model takes F - a_w where a wall at constant
    velocity takes F (wall_difference).
    Continuity (``drho``): drho_a/dt = sum_b m_b (v_a - v_b) . grad_a W_ab (Monaghan 1992),
    a wall neighbour moving with its wall surface's normal velocity (Adami et al. 2012;
    sliding carries no mass across a wall, and a jump in a wall's sliding speed, beside an
    open duct's inlet buffer, would be a source: measured, channel Re 10, 20 across, the
    mid-length flow rate +5.6 % of the inflow's with the full wall velocity), plus
    model.diffusion_scale (= 2 delta h c0) x sum_b V_b (rho_a - rho_b) r_ab . grad_a W_ab / r^2
    over fluid neighbours (Molteni & Colagrossi 2009, eq. 9); with ``grad_rho_prev`` the
    density difference is Antuono et al. 2010's (CPC 181, eq. 5), rho_a - rho_b -
    (g_a + g_b) . r_ab / 2, zero for a linear density field, g = sum_b V_b (rho_b - rho_a)
    grad_a W_ab (fluid neighbours) of an earlier pass; this pass's g goes to rates.grad_rho.
    """
    pos = particles.pos
    vel = particles.vel
    mass = particles.mass
    rho = particles.rho
    inv_rho = particles.inv_rho
    p_over_rho2 = particles.p_over_rho2
    n_fluid = particles.n_fluid
    offsets = pairs.offsets
    neighbours = pairs.neighbours
    code = smoothing.code
    h = smoothing.h
    support = smoothing.support
    periods = smoothing.periods
    nu = model.nu
    eta2 = model.eta2
    force = model.force
    alpha = model.alpha
    c0 = model.c0
    diffusion_scale = model.diffusion_scale
    smoothing_c = model.smoothing_c
    acc = rates.acc
    correction_out = rates.correction
    tensor_out = rates.tensor
    viscous_out = rates.viscous
    grad_rho_out = rates.grad_rho
    norm = kernel_norm(smoothing.sigma, h, periods) / h
    inv_h = 1.0 / h
    inv_nu = 1.0 / nu
    three = len(periods) == 3
    inv_dim = 1.0 / len(periods)
    for a in prange(n_fluid):
        ax = 0.0
        ay = 0.0
        az = 0.0
        second_moment = 0.0
        fluid_moment = 0.0
        ua = vel[a, 0]
        va = vel[a, 1]
        wa = third(vel, a, periods)
        pa = p_over_rho2[a]
        inv_rho_a = inv_rho[a]
        ca = correction[a]
        lx = 0.0
        ly = 0.0
        lz = 0.0
        sx = 0.0
        sy = 0.0
        sz = 0.0
        fa0 = fa1 = fa2 = 0.0
        rate = 0.0
        diffusion = 0.0
        t0 = t1 = t2 = t3 = t4 = 0.0
        g0 = g1 = g2 = 0.0
        if viscous_prev is not None:
            fa0 = viscous_prev[a, 0]
            fa1 = viscous_prev[a, 1]
            fa2 = third(viscous_prev, a, periods)
        for k in range(offsets[a], offsets[a + 1]):
            b = neighbours[k]
            rx, ry, rz, r = separation(pos, a, b, periods)
            r2 = r * r
            q = r * inv_h
            if outside(code, q, support) or (b >= n_fluid and q >= support):
                continue  # (the wall term's geometry is costly: always skipped where W' = 0)
            dwdr = norm * shape_derivative(code, q)
            smoothed = r * dwdr / (r2 + eta2)  # r_ab . grad W / (r^2 + eta^2)
            mb = mass[b]
            moment_term = mb * inv_rho[b] * smoothed * r2
            second_moment -= moment_term
            correction_a, correction_b = ca, correction[b]
            if tensor is not None and r2 > 0.0:  # r_hat . C r_hat instead (2D)
                inv_r2 = 1.0 / r2
                xx, xy, yy = rx * rx * inv_r2, rx * ry * inv_r2, ry * ry * inv_r2
                weight = -moment_term
                t0 += weight * xx * xx
                t1 += weight * xx * xy
                t2 += weight * xx * yy
                t3 += weight * xy * yy
                t4 += weight * yy * yy
                correction_a = directional_correction(tensor, a, xx, xy, yy)
                if b < n_fluid:
                    correction_b = directional_correction(tensor, b, xx, xy, yy)
            if b < n_fluid:
                scale = 0.5 * (correction_a + correction_b)
                vx = ua - vel[b, 0]
                vy = va - vel[b, 1]
                vz = wa - third(vel, b, periods)
            else:
                scale = correction_a
                if walls.model == MIRROR:
                    vx = ua - vel[b, 0]
                    vy = va - vel[b, 1]
                    vz = wa - third(vel, b, periods)
                else:
                    vx, vy, vz = wall_difference(ua, va, wa, rx, ry, rz, b - n_fluid, walls,
                                                 force, inv_nu, periods)
                    if wall_acceleration is not None:  # an accelerating wall: F - a_w
                        vx, vy, vz = wall_difference(
                            ua, va, wa, rx, ry, rz, b - n_fluid, walls,
                            surface_force(force, wall_acceleration, b - n_fluid, periods),
                            inv_nu, periods)
            inv_r = inverse_or_zero(r)
            if drho is not None:
                dw = dwdr * inv_r
                if b < n_fluid:
                    rate += mb * dw * ((ua - vel[b, 0]) * rx + (va - vel[b, 1]) * ry
                                       + (wa - third(vel, b, periods)) * rz)
                    if diffusion_scale > 0.0:
                        difference = rho[a] - rho[b]
                        if grad_rho_prev is not None:
                            gb = mb * inv_rho[b] * dw * difference
                            g0 -= gb * rx
                            g1 -= gb * ry
                            g2 -= gb * rz
                            difference -= 0.5 * ((grad_rho_prev[a, 0] + grad_rho_prev[b, 0]) * rx
                                                 + (grad_rho_prev[a, 1] + grad_rho_prev[b, 1]) * ry
                                                 + (third(grad_rho_prev, a, periods)
                                                    + third(grad_rho_prev, b, periods)) * rz)
                        diffusion += mb * inv_rho[b] * difference * dw
                else:
                    rate += mb * dw * wall_convergence(ua, va, wa, rx, ry, rz, b - n_fluid,
                                                       walls, periods)
            pressure = -mb * (pa + p_over_rho2[b]) * dwdr * inv_r
            viscous = mb * scale * nu * (inv_rho_a + inv_rho[b]) * smoothed
            ax += pressure * rx + viscous * vx
            ay += pressure * ry + viscous * vy
            az += pressure * rz + viscous * vz
            if viscous_prev is not None:
                lx += viscous * vx
                ly += viscous * vy
                lz += viscous * vz
            if viscous_prev is not None and b < n_fluid:
                fluid_moment -= moment_term
                operator = mb * scale * (inv_rho_a + inv_rho[b]) * smoothed
                sx += operator * (fa0 - viscous_prev[b, 0])
                sy += operator * (fa1 - viscous_prev[b, 1])
                sz += operator * (fa2 - third(viscous_prev, b, periods))
            if alpha > 0.0:
                pi_ab = monaghan_viscosity(vx * rx + vy * ry + vz * rz, r2, h, alpha, c0,
                                           1.0 / inv_rho_a, 1.0 / inv_rho[b])
                f = -mb * pi_ab * dwdr * inv_r
                ax += f * rx
                ay += f * ry
                az += f * rz
        acc[a, 0] = force[0] + ax
        acc[a, 1] = force[1] + ay
        if three:
            acc[a, 2] = force[-1] + az
        if viscous_prev is not None:
            c_a = smoothing_c * wall_taper(fluid_moment / second_moment)
            acc[a, 0] -= c_a * sx
            acc[a, 1] -= c_a * sy
            if three:
                acc[a, 2] -= c_a * sz
            viscous_out[a, 0] = lx
            viscous_out[a, 1] = ly
            if three:
                viscous_out[a, 2] = lz
        if tensor is not None:
            tensor_from_moments(t0, t1, t2, t3, t4, a, tensor_out)
        else:
            correction_out[a] = 1.0 / (inv_dim * second_moment)
        if drho is not None:
            drho[a] = rate + diffusion_scale * diffusion
            if grad_rho_prev is not None:
                grad_rho_out[a, 0] = g0
                grad_rho_out[a, 1] = g1
                if three:
                    grad_rho_out[a, 2] = g2


@njit(cache=True, inline="always")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return (a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


@njit(cache=True, inline="always")
def tensor_from_moments(t0, t1, t2, t3, t4, a, tensor):
    """C_a = (c_xx, c_xy, c_yy) with sum_b w_ab (r_hat . C_a r_hat) r_ab r_ab = I, from the
    fourth moments T_k = sum_b w_ab r^2 x^(4-k) y^k / r^4 (k = 0..4):
    [[T0, 2 T1, T2], [T1, 2 T2, T3], [T2, 2 T3, T4]] C = (1, 0, 1) by Cramer's rule; the
    isotropic 2 / (T0 + 2 T2 + T4) (the trace correction) where it is singular."""
    det = _det3(t0, 2.0 * t1, t2, t1, 2.0 * t2, t3, t2, 2.0 * t3, t4)
    trace = t0 + 2.0 * t2 + t4
    if trace > 0.0 and abs(det) > 1e-6 * trace * trace * trace:
        tensor[a, 0] = _det3(1.0, 2.0 * t1, t2, 0.0, 2.0 * t2, t3, 1.0, 2.0 * t3, t4) / det
        tensor[a, 1] = _det3(t0, 1.0, t2, t1, 0.0, t3, t2, 1.0, t4) / det
        tensor[a, 2] = _det3(t0, 2.0 * t1, 1.0, t1, 2.0 * t2, 0.0, t2, 2.0 * t3, 1.0) / det
    else:
        c = 2.0 / trace if trace > 0.0 else 1.0
        tensor[a, 0] = c
        tensor[a, 1] = 0.0
        tensor[a, 2] = c


@njit(cache=True)
def kick(vel, acc, n_fluid, half_dt):
    dim = vel.shape[1]
    for a in range(n_fluid):
        for c in range(dim):
            vel[a, c] += half_dt * acc[a, c]


@njit(cache=True)
def kick_drift(pos, vel, predicted, acc, n_fluid, dt, periods, reference, drift_fraction=1.0):
    """Half kick, drift by ``drift_fraction`` x dt (1: the whole drift; 1/2: its first half,
    a shift between the halves, sph.integrator.System.drift_and_shift), periodic wrap
    along every periodic axis, and the predicted end-of-step velocity v + dt/2 a for the
    velocity-dependent forces of the next force pass. Returns the largest displacement
    since ``reference`` (the positions at the last neighbour-list build)."""
    dim = pos.shape[1]
    for a in range(n_fluid):
        for c in range(dim):
            half = vel[a, c] + 0.5 * dt * acc[a, c]
            vel[a, c] = half
            predicted[a, c] = half + 0.5 * dt * acc[a, c]
    return drift(pos, vel, n_fluid, drift_fraction * dt, periods, reference)  # 1.0 * dt is dt


@njit(cache=True)
def drift(pos, vel, n_fluid, span, periods, reference):
    """pos += span x vel with the periodic wrap (kick_drift's drift, and the drift's second
    half after a shift); returns the largest displacement since ``reference``."""
    largest = 0.0
    dim = pos.shape[1]
    for a in range(n_fluid):
        moved = 0.0
        for c in range(dim):
            x = wrap(pos[a, c] + span * vel[a, c], periods[c])
            pos[a, c] = x
            d = minimum_image(x - reference[a, c], periods[c])
            moved += d * d
        largest = max(largest, moved)
    return math.sqrt(largest)


@njit(cache=True)
def health(vel, rho, pos, n_fluid, rho0):
    """(non-finite?, max |rho/rho0 - 1|, max speed)."""
    nonfinite = False
    worst_density = 0.0
    fastest = 0.0
    dim = vel.shape[1]
    for a in range(n_fluid):
        speed2 = 0.0
        finite = math.isfinite(rho[a])
        for c in range(dim):
            speed2 += vel[a, c] * vel[a, c]
            finite = finite and math.isfinite(pos[a, c])
        if not (finite and math.isfinite(speed2)):
            nonfinite = True
            continue
        worst_density = max(worst_density, abs(rho[a] / rho0 - 1.0))
        fastest = max(fastest, speed2)
    return nonfinite, worst_density, math.sqrt(fastest)
