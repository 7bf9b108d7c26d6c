"""The viscous term beyond its explicit limit: RKL2 super-steps in a split step.

Where the explicit viscous limit dt <= f 0.125 h^2/nu binds (every low-Reynolds case), it
is far below what the flow needs: in the thesis's regime the acoustic limit allows 1000x
more. ``viscous_integrator: rkl2`` takes each step as

    K(dt/2)  D(dt)  K(dt/2)

(velocity Verlet, Strang 1968). D drifts the particles at the half-step velocity (a
continuity density by the trapezoid of its rate at both ends, at that velocity), with
shifting after it as in sph.integrator. K integrates dv/dt = V(v) at fixed positions over
dt/2, V(v) = L v + b + F + P: the laminar viscosity (Morris, Fox & Zhu 1997) with the
Laplacian correction and the wall model, the body force F, and the pressure force and
artificial viscosity P of the configuration, held. With the positions fixed the viscous
term is affine in v: the LINEAR and QUADRATIC wall models give v_a - v_wall =
alpha (v_a - u_wall) + gamma g_t with alpha, gamma from the geometry and g_t the
wall-parallel body force / nu (sph.equations.quadratic_difference); density, correction
and kernel weights are the configuration's. So L and b are assembled once per
configuration, in the force pass, as a sparse matrix over the fluid pairs inside the
support (wall pairs fold into a diagonal and a source), and a stage is a sparse product,
not a force pass (assembled to round-off the explicit loop's viscous term:
tests/test_viscous.py). K is the second-order Runge-Kutta-Legendre super-step RKL2
(Meyer, Balsara & Aslam 2014, JCP 257, eqs. 16-20): s stages cover
tau <= (s^2 + s - 2) / (2 rho), rho the spectral radius of L, here its Gershgorin bound
(L is similar to a symmetric matrix: m_a K_ab = m_b K_ba, so its spectrum is real); stiff
modes are damped, |R| <= 1 on the whole interval. The smoothing correction L - c L_h^2
(every flow, sph.scheme) takes two products per stage. One force pass per step, as the
explicit step (two with a continuity density).

Second order: each part is, and the split is symmetric. Holding P in the kicks (rather
than splitting it off) makes every steady state, V(v) = 0, a fixed point of the step
whatever dt: split off, the pressure's particle-scale components were kicked by dt P each
step and damped only by RKL2's |R| ~ 1/2, an O(dt) error. Two half super-steps per step
rather than one merged one: RKL2's local error is (1/18)(lambda tau)^3 (its stability
polynomial's z^3 coefficient is 1/9 against 1/6), so two half steps are 4x more accurate
than one of dt for sqrt(2)x the stages, and the trajectory does not depend on when
outputs are taken.

The step is set by accuracy (``accuracy_time_step``, ``Schedule``): dt = beta
sqrt(tau_1 tau_dx), the geometric mean of the flow's slowest viscous decay time
tau_1 = 1/lambda_1 (the scene's VISCOUS_DECAY = lambda_1 D^2/nu; the channel's pi^2
where a scene does not say) and the diffusion time across one spacing tau_dx = dx^2/nu;
beta = ``dt_accuracy``. Time error ~ dt^2 and, on a lattice, space error ~ dx^2 (the
channel: 7.6e-5, 1.9e-5, 4.6e-6 at 20, 40, 80 across, t nu/D^2 = 0.5), so dt ~ dx keeps
their ratio at every resolution; the default 0.5 keeps the error within a few % of the
explicit scheme's (README, "Time to error"). From rest, the step ramps as dt <= gamma t,
gamma = RAMP beta (0.1), from the explicit step: an impulsively started flow's time scale
at age t is t. Within the acoustic and body-force limits of the explicit step, and the
step whose half steps the plan expects to need MAX_STAGES stages. Like the explicit step
a function of physics and resolution only, never of t_end or the outputs.

``auto`` (``choose``): rkl2 where its step is AUTO_GAIN or more explicit steps, that is
where the explicit viscous limit is below the acoustic and body-force limits and the
accuracy step by that much; explicit elsewhere (Re 100: the acoustic limit binds), bit
for bit the explicit run. rkl2 needs a wall model affine in the fluid particle's own
velocity (quadratic or morris); with the mirror model (adami) auto stays explicit. The
artificial viscosity sees the drift's velocity (first order in its velocity dependence;
it is off by default).
"""
from __future__ import annotations

import functools
import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from . import equations
from .equations import (LINEAR, MIRROR, PAIR_MATH, depth_of_fluid, directional_correction,
                        inverse_or_zero, kernel_norm, monaghan_viscosity, outside,
                        separation, third, wall_difference)
from .integrator import System
from .kernels import shape_derivative

#: rkl2 where its step is at least this many explicit steps (below, the stages and the
#: split's extra pass cost about what they save)
AUTO_GAIN = 4.0
#: stages are chosen so that rho tau <= STAGE_MARGIN (s^2 + s - 2) / 2 (rho: the
#: Gershgorin bound of the assembled operator)
STAGE_MARGIN = 0.9
#: slowest viscous decay rate x D^2 / nu of the planar channel (and Couette gap), the
#: default of a scene that declares no VISCOUS_DECAY
CHANNEL_DECAY = math.pi**2
#: the assembled operator's Gershgorin bound x the explicit viscous step at the kernel's
#: default dt_factor (f 0.125 h^2/nu / stiffening), for the plan's stage estimate: at the
#: default h/dx measured 0.80-1.10 in the channel (quintic, gaussian 0.80, quadratic 0.84,
#: cubic 1.04, Wendland 1.10; the same at 17-46 across), 0.89-1.29 in the pipe (quintic
#: 1.29, gaussian 0.93, cubic 0.89, quadratic 1.15, Wendland 1.24), 2.13 for the vortex
#: (its smoothing correction adds c/nu rho^2); the largest of the walled flows. These were
#: measured before the correction was on in walled flows; it raises the bound by about as
#: much as sph.integrator.viscous_stiffening shortens the step (stages: +15-30 %, e.g. the
#: Womersley pipe at alpha 4, 20 across, 846 -> 1104), so the product stays near these
PLAN_SPECTRAL_RADIUS = 1.3
#: most stages the plan lets a half step take: the step shrinks to what they cover
#: (RKL2 stays stable with more, Meyer et al. 2014, but a step that needs them is no
#: longer limited by accuracy but by the stiffness, e.g. a support far below the spacing)
MAX_STAGES = 100
#: cost of one stage (a sparse product over the pairs inside the support) in force
#: passes, for the cost model (sph.budget); measured (README "Cost model")
STAGE_PASS_COST = 0.1

#: the assembled viscous operator of one configuration, per fluid particle a: its fluid
#: pairs inside the support at index/coef[offsets[a] : offsets[a] + fluid_count[a]] and its
#: wall pairs at [offsets[a + 1] - wall_count[a] : offsets[a + 1]] (slots of the Verlet
#: list's row), with the wall model's alpha, gamma there; wall_diag, wall_const and
#: wall_source (dim x dim, times the body force) the wall pairs folded in; bound the
#: Gershgorin row bound; taper the smoothing correction's weight (equations.wall_taper)
Operator = namedtuple("Operator", "fluid_count wall_count index coef alpha gamma wall_diag "
                      "wall_const wall_source bound taper")


@functools.lru_cache(maxsize=None)
def rkl2_coefficients(s: int):
    """(mu, nu, mu~, gamma~), arrays indexed by stage 0..s, of RKL2 (Meyer, Balsara &
    Aslam 2014, eq. 17): b_0 = b_1 = b_2 = 1/3, b_j = (j^2 + j - 2) / (2 j (j + 1)),
    a_j = 1 - b_j, w_1 = 4 / (s^2 + s - 2), mu~_1 = b_1 w_1, and for j >= 2
    mu_j = (2j - 1)/j b_j/b_{j-1}, nu_j = -(j - 1)/j b_j/b_{j-2}, mu~_j = mu_j w_1,
    gamma~_j = -a_{j-1} mu~_j."""
    if s < 2:
        raise ValueError(f"RKL2 needs s >= 2 stages, got {s}")
    j = np.arange(s + 1, dtype=np.float64)
    b = np.full(s + 1, 1.0 / 3.0)
    b[2:] = (j[2:] ** 2 + j[2:] - 2) / (2 * j[2:] * (j[2:] + 1))
    a = 1.0 - b
    w1 = 4.0 / (s * s + s - 2)
    mu, nu, mut, gt = (np.zeros(s + 1) for _ in range(4))
    mut[1] = b[1] * w1
    for k in range(2, s + 1):
        mu[k] = (2 * k - 1) / k * b[k] / b[k - 1]
        nu[k] = -(k - 1) / k * b[k] / b[k - 2]
        mut[k] = mu[k] * w1
        gt[k] = -a[k - 1] * mut[k]
    return mu, nu, mut, gt


def stages_for(rho_tau: float) -> int:
    """The fewest RKL2 stages (at least 2) with rho tau <= STAGE_MARGIN (s^2 + s - 2) / 2."""
    x = max(rho_tau, 0.0) / STAGE_MARGIN
    s = max(2, math.ceil((-1.0 + math.sqrt(9.0 + 8.0 * x)) / 2.0 - 1e-12))
    while (s * s + s - 2) / 2.0 < x:  # guard the rounding of the closed form
        s += 1
    return s


def accuracy_time_step(dx: float, nu: float, diameter: float, decay: float,
                       beta: float) -> float:
    """beta sqrt(tau_1 tau_dx): tau_1 = D^2 / (decay nu), the slowest viscous decay time
    (decay = lambda_1 D^2 / nu), tau_dx = dx^2 / nu (see the module docstring)."""
    return beta * dx * diameter / (nu * math.sqrt(decay))


#: the start-up ramp's dt <= gamma t, gamma = RAMP x dt_accuracy (0.1 at the default)
RAMP = 0.2


@dataclass(frozen=True)
class Schedule:
    """rkl2's step at time t: min(largest, max(smallest, ramp t)). ``smallest`` is the
    explicit step, ``largest`` the accuracy step within the acoustic and body-force
    limits, ``ramp`` gamma: an impulsively started flow's time scale at age t is t itself
    (its boundary layers are sqrt(nu t) thick), so the step grows with it, geometrically,
    and reaches the accuracy step at t = largest / gamma; from a smooth start the ramp
    only costs ln(largest / smallest) / gamma steps. Like the step itself a function of
    physics and resolution, never of t_end or the outputs."""
    smallest: float
    largest: float
    ramp: float

    def step(self, t: float) -> float:
        return min(self.largest, max(self.smallest, self.ramp * t))

    def steps_to(self, t_end: float, exact_below: int = 100_000) -> float:
        """Steps to reach t_end (as the run takes them, in floating point); beyond
        ``exact_below`` steps from the closed form of the three phases (constant
        smallest, geometric growth, constant largest), to within a step or two."""
        t, steps, stop = 0.0, 0, t_end * (1 - 1e-12)
        while t < stop:
            if steps >= exact_below:
                return float(steps) + self._closed_form(t, stop)
            t += self.step(t)
            steps += 1
        return float(steps)

    def _closed_form(self, t: float, stop: float) -> float:
        count = 0.0
        first = min(stop, self.smallest / self.ramp)  # where ramp t overtakes smallest
        if t < first:
            count += math.ceil((first - t) / self.smallest)
            t = max(t, first)
        second = min(stop, self.largest / self.ramp)  # where it reaches largest
        if t < second:
            count += math.ceil(math.log(second / t) / math.log1p(self.ramp))
            t = second
        if t < stop:
            count += math.ceil((stop - t) / self.largest)
        return count


def choose(requested: str, explicit_dt: float, split_dt: float, affine_walls: bool) -> str:
    """The integrator that ``viscous_integrator`` resolves to (see the module docstring)."""
    if requested != "auto":
        return requested
    return "rkl2" if affine_walls and split_dt >= AUTO_GAIN * explicit_dt else "explicit"


def stage_limited_step(viscous_limit: float) -> float:
    """The largest step whose half steps take at most MAX_STAGES stages by the plan's
    estimate of the spectral radius (PLAN_SPECTRAL_RADIUS / viscous_limit, the explicit
    viscous step at the kernel's default dt_factor)."""
    s = MAX_STAGES
    return 2.0 * STAGE_MARGIN * (s * s + s - 2) / 2.0 * viscous_limit / PLAN_SPECTRAL_RADIUS


def planned_stages(dt: float, viscous_limit: float) -> int:
    """The plan's estimate of RKL2 stages per half step, from the explicit viscous step
    at the kernel's default dt_factor (the run takes them from the operator's bound)."""
    return stages_for(PLAN_SPECTRAL_RADIUS * 0.5 * dt / viscous_limit)


# --------------------------------------------------------------------------- loops
@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def pressure_and_operator(particles, pairs, walls, smoothing, model, rates, operator,
                          assemble, tensor_on, drho=None, grad_rho_prev=None):
    """The A part's force pass: pressure gradient and artificial viscosity into rates.acc
    (no viscosity, no body force: both are V's), the Laplacian correction of this
    configuration (rates.correction, or the tensor form's C into rates.tensor), the
    continuity rate (``drho``) as in sph.equations.accelerations, and (``assemble``) the
    raw viscous pair coefficients m_b nu (1/rho_a + 1/rho_b) r.grad W / (r^2 + eta^2) of
    the pairs inside the support, with the wall model's alpha, gamma for wall pairs
    (finalise_operator applies the correction, which needs every particle's first)."""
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
    acc = rates.acc
    correction_out = rates.correction
    tensor_out = rates.tensor
    grad_rho_out = rates.grad_rho
    fluid_count = operator.fluid_count
    wall_count = operator.wall_count
    index = operator.index
    coef = operator.coef
    wall_alpha = operator.alpha
    wall_gamma = operator.gamma
    taper = operator.taper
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
        rate = 0.0
        diffusion = 0.0
        t0 = t1 = t2 = t3 = t4 = 0.0
        g0 = g1 = g2 = 0.0
        start = offsets[a]
        end = offsets[a + 1]
        nf = 0
        nw = 0
        for k in range(start, end):
            b = neighbours[k]
            rx, ry, rz, r = separation(pos, a, b, periods)
            r2 = r * r
            q = r * inv_h
            if outside(code, q, support) or (b >= n_fluid and q >= support):
                continue
            dwdr = norm * shape_derivative(code, q)
            smoothed = r * dwdr / (r2 + eta2)
            mb = mass[b]
            moment_term = mb * inv_rho[b] * smoothed * r2
            second_moment -= moment_term
            if b < n_fluid:
                fluid_moment -= moment_term
            if tensor_on and r2 > 0.0:
                inv_r2 = 1.0 / r2
                xx, xy, yy = rx * rx * inv_r2, rx * ry * inv_r2, ry * ry * inv_r2
                weight = -moment_term
                t0 += weight * xx * xx
                t1 += weight * xx * xy
                t2 += weight * xx * yy
                t3 += weight * xy * yy
                t4 += weight * yy * yy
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
                    rate += mb * dw * equations.wall_convergence(ua, va, wa, rx, ry, rz, b - n_fluid,
                                                                 walls, periods)
            pressure = -mb * (pa + p_over_rho2[b]) * dwdr * inv_r
            ax += pressure * rx
            ay += pressure * ry
            az += pressure * rz
            if alpha > 0.0:
                if b < n_fluid or walls.model == MIRROR:
                    vx = ua - vel[b, 0]
                    vy = va - vel[b, 1]
                    vz = wa - third(vel, b, periods)
                else:
                    vx, vy, vz = wall_difference(ua, va, wa, rx, ry, rz, b - n_fluid, walls,
                                                 force, inv_nu, periods)
                pi_ab = monaghan_viscosity(vx * rx + vy * ry + vz * rz, r2, h, alpha, c0,
                                           1.0 / inv_rho_a, 1.0 / inv_rho[b])
                f = -mb * pi_ab * dwdr * inv_r
                ax += f * rx
                ay += f * ry
                az += f * rz
            if assemble and q < support:
                raw = mb * nu * (inv_rho_a + inv_rho[b]) * smoothed
                if b < n_fluid:
                    slot = start + nf
                    nf += 1
                    index[slot] = b
                    coef[slot] = raw
                else:
                    nw += 1
                    slot = end - nw
                    index[slot] = b
                    coef[slot] = raw
                    depth_a, depth_b = depth_of_fluid(rx, ry, rz, b - n_fluid, walls, periods)
                    if walls.model == LINEAR:
                        wall_alpha[slot] = 1.0 + depth_b / depth_a
                        wall_gamma[slot] = 0.0
                    else:  # QUADRATIC: quadratic_difference = alpha du + gamma g
                        curvature = walls.curvature[b - n_fluid]
                        e = 1.0 / (depth_a * (1.0 + 0.5 * curvature * depth_a))
                        t = depth_b - 0.5 * curvature * depth_b * depth_b
                        wall_alpha[slot] = 1.0 + e * t
                        wall_gamma[slot] = 0.5 * depth_a * depth_a * e * t + 0.5 * depth_b * depth_b
        acc[a, 0] = ax
        acc[a, 1] = ay
        if three:
            acc[a, 2] = az
        if assemble:
            fluid_count[a] = nf
            wall_count[a] = nw
            taper[a] = equations.wall_taper(fluid_moment / second_moment)
        if tensor_on:
            equations.tensor_from_moments(t0, t1, t2, t3, t4, a, tensor_out)
        else:
            correction_out[a] = 1.0 / (inv_dim * second_moment)
        if drho is not None:
            drho[a] = rate + diffusion_scale * diffusion
            if grad_rho_prev is not None:
                grad_rho_out[a, 0] = g0
                grad_rho_out[a, 1] = g1
                if three:
                    grad_rho_out[a, 2] = g2


@njit(parallel=True, cache=True, fastmath=PAIR_MATH)
def finalise_operator(pos, n_fluid, offsets, periods, walls, inv_nu, correction, tensor,
                      tensor_on, operator):
    """The Laplacian correction applied to the raw coefficients (the trace form's
    (c_a + c_b)/2, the tensor form's (r.C_a r + r.C_b r)/2, c_a for a wall pair, as in
    sph.equations.accelerations), the wall pairs folded into wall_diag, wall_const
    (-sum K alpha u_wall) and wall_source (sum K gamma (I - n n) / nu, times the body
    force), and each row's Gershgorin bound |sum K + wall_diag| + sum |K|."""
    fluid_count = operator.fluid_count
    wall_count = operator.wall_count
    index = operator.index
    coef = operator.coef
    wall_alpha = operator.alpha
    wall_gamma = operator.gamma
    wall_diag = operator.wall_diag
    wall_const = operator.wall_const
    wall_source = operator.wall_source
    bound = operator.bound
    dim = len(periods)
    for a in prange(n_fluid):
        ca = correction[a]
        start = offsets[a]
        end = offsets[a + 1]
        total = 0.0
        absolute = 0.0
        for k in range(start, start + fluid_count[a]):
            b = index[k]
            scale = 0.5 * (ca + correction[b])
            if tensor_on:
                rx, ry, rz, r = separation(pos, a, b, periods)
                if r > 0.0:
                    inv_r2 = 1.0 / (r * r)
                    xx, xy, yy = rx * rx * inv_r2, rx * ry * inv_r2, ry * ry * inv_r2
                    scale = 0.5 * (directional_correction(tensor, a, xx, xy, yy)
                                   + directional_correction(tensor, b, xx, xy, yy))
            value = coef[k] * scale
            coef[k] = value
            total += value
            absolute += abs(value)
        diagonal = 0.0
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
        for k in range(end - wall_count[a], end):
            b = index[k]
            w = b - n_fluid
            scale = ca
            if tensor_on:
                rx, ry, rz, r = separation(pos, a, b, periods)
                if r > 0.0:
                    inv_r2 = 1.0 / (r * r)
                    scale = directional_correction(tensor, a, rx * rx * inv_r2,
                                                   rx * ry * inv_r2, ry * ry * inv_r2)
            value = coef[k] * scale
            coef[k] = value
            ka = value * wall_alpha[k]
            diagonal += ka  # a wall pair adds to the diagonal only
            c0 -= ka * walls.velocity[w, 0]
            c1 -= ka * walls.velocity[w, 1]
            c2 -= ka * third(walls.velocity, w, periods)
            kg = value * wall_gamma[k] * inv_nu
            nx = walls.normal[w, 0]
            ny = walls.normal[w, 1]
            nz = third(walls.normal, w, periods)
            s00 += kg * (1.0 - nx * nx)
            s01 -= kg * nx * ny
            s02 -= kg * nx * nz
            s10 -= kg * ny * nx
            s11 += kg * (1.0 - ny * ny)
            s12 -= kg * ny * nz
            s20 -= kg * nz * nx
            s21 -= kg * nz * ny
            s22 += kg * (1.0 - nz * nz)
        wall_diag[a] = diagonal
        wall_const[a, 0] = c0
        wall_const[a, 1] = c1
        if dim == 3:
            wall_const[a, 2] = c2
            wall_source[a, 0] = s00
            wall_source[a, 1] = s01
            wall_source[a, 2] = s02
            wall_source[a, 3] = s10
            wall_source[a, 4] = s11
            wall_source[a, 5] = s12
            wall_source[a, 6] = s20
            wall_source[a, 7] = s21
            wall_source[a, 8] = s22
        else:
            wall_source[a, 0] = s00
            wall_source[a, 1] = s01
            wall_source[a, 2] = s10
            wall_source[a, 3] = s11
        bound[a] = abs(total + diagonal) + absolute


@njit(cache=True, inline="always")
def _viscous(y, a, offsets, fluid_count, index, coef, wall_diag, three):
    """wall_diag_a y_a + sum_b K_ab (y_a - y_b) (the linear part of V at particle a)."""
    ya0 = y[a, 0]
    ya1 = y[a, 1]
    ya2 = y[a, 2] if three else 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    start = offsets[a]
    for k in range(start, start + fluid_count[a]):
        b = index[k]
        value = coef[k]
        s0 += value * (ya0 - y[b, 0])
        s1 += value * (ya1 - y[b, 1])
        if three:
            s2 += value * (ya2 - y[b, 2])
    d = wall_diag[a]
    return d * ya0 + s0, d * ya1 + s1, d * ya2 + s2


@njit(cache=True, inline="always")
def _smoothing(f, a, offsets, fluid_count, index, coef, three):
    """sum_b K_ab (f_a - f_b) over fluid pairs (the smoothing correction's L_h f, x nu)."""
    fa0 = f[a, 0]
    fa1 = f[a, 1]
    fa2 = f[a, 2] if three else 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    start = offsets[a]
    for k in range(start, start + fluid_count[a]):
        b = index[k]
        value = coef[k]
        s0 += value * (fa0 - f[b, 0])
        s1 += value * (fa1 - f[b, 1])
        if three:
            s2 += value * (fa2 - f[b, 2])
    return s0, s1, s2


@njit(parallel=True, cache=True)
def rkl2_superstep(vel, n_fluid, offsets, operator, force, pressure, tau, mu, nu, mut, gt,
                   smooth, y0, rate0, ring, f, base):
    """v' = V(v) over tau by RKL2 with s = len(mu) - 1 stages, on the fluid rows of
    ``vel``: Y_0 = v, Y_1 = Y_0 + mu~_1 tau V(Y_0), Y_j = mu_j Y_{j-1} + nu_j Y_{j-2}
    + (1 - mu_j - nu_j) Y_0 + mu~_j tau V(Y_{j-1}) + gamma~_j tau V(Y_0), v = Y_s, with
    V(y) = F + P + base + f(y), f(y) = wall_diag y + sum_b K (y_a - y_b) [and
    - smooth sum_b K (g_a - g_b), g = base + f(y), smooth = c / nu of the smoothing
    correction, where > 0], base = wall_const + wall_source F, P = ``pressure`` (A's
    acceleration, held). One parallel loop per stage (two with the smoothing correction);
    Y_j lives in ring[(j - 1) % 3]. (No fastmath: with it LLVM vectorises the short sums
    with gathers, 2.5x slower.)"""
    fluid_count = operator.fluid_count
    index = operator.index
    coef = operator.coef
    wall_diag = operator.wall_diag
    wall_const = operator.wall_const
    wall_source = operator.wall_source
    dim = vel.shape[1]
    three = dim == 3
    s = len(mu) - 1
    for a in prange(n_fluid):
        for c in range(dim):
            value = wall_const[a, c]
            for d in range(dim):
                value += wall_source[a, c * dim + d] * force[d]
            base[a, c] = value
            y0[a, c] = vel[a, c]
    for j in range(1, s + 1):
        prev1 = y0 if j == 1 else ring[(j - 2) % 3]
        prev2 = y0 if j <= 2 else ring[(j - 3) % 3]
        cur = ring[(j - 1) % 3]
        if smooth > 0.0:
            for a in prange(n_fluid):
                v0, v1, v2 = _viscous(prev1, a, offsets, fluid_count, index, coef, wall_diag,
                                      three)
                f[a, 0] = base[a, 0] + v0
                f[a, 1] = base[a, 1] + v1
                if three:
                    f[a, 2] = base[a, 2] + v2
        mu_j = mu[j]
        nu_j = nu[j]
        mut_j = mut[j]
        gt_j = gt[j]
        for a in prange(n_fluid):
            if smooth > 0.0:
                s0, s1, s2 = _smoothing(f, a, offsets, fluid_count, index, coef, three)
                weight = smooth * operator.taper[a]
                r0 = f[a, 0] - weight * s0
                r1 = f[a, 1] - weight * s1
                r2 = f[a, 2] - weight * s2 if three else 0.0
            else:
                v0, v1, v2 = _viscous(prev1, a, offsets, fluid_count, index, coef, wall_diag,
                                      three)
                r0 = base[a, 0] + v0
                r1 = base[a, 1] + v1
                r2 = base[a, 2] + v2 if three else 0.0
            r0 += force[0] + pressure[a, 0]
            r1 += force[1] + pressure[a, 1]
            if three:
                r2 += force[2] + pressure[a, 2]
            if j == 1:
                rate0[a, 0] = r0
                rate0[a, 1] = r1
                cur[a, 0] = y0[a, 0] + mut_j * tau * r0
                cur[a, 1] = y0[a, 1] + mut_j * tau * r1
                if three:
                    rate0[a, 2] = r2
                    cur[a, 2] = y0[a, 2] + mut_j * tau * r2
            else:
                rest = 1.0 - mu_j - nu_j
                cur[a, 0] = (mu_j * prev1[a, 0] + nu_j * prev2[a, 0] + rest * y0[a, 0]
                             + mut_j * tau * r0 + gt_j * tau * rate0[a, 0])
                cur[a, 1] = (mu_j * prev1[a, 1] + nu_j * prev2[a, 1] + rest * y0[a, 1]
                             + mut_j * tau * r1 + gt_j * tau * rate0[a, 1])
                if three:
                    cur[a, 2] = (mu_j * prev1[a, 2] + nu_j * prev2[a, 2] + rest * y0[a, 2]
                                 + mut_j * tau * r2 + gt_j * tau * rate0[a, 2])
    last = ring[(s - 1) % 3]
    for a in prange(n_fluid):
        for c in range(dim):
            vel[a, c] = last[a, c]


@njit(parallel=True, cache=True)
def operator_rate(vel, n_fluid, offsets, operator, force, pressure, smooth, f, out):
    """out = V(v) on the fluid rows: the whole acceleration of the current state, as a
    super-step's first stage evaluates it (for the measurements that need it)."""
    fluid_count = operator.fluid_count
    index = operator.index
    coef = operator.coef
    wall_diag = operator.wall_diag
    wall_const = operator.wall_const
    wall_source = operator.wall_source
    dim = vel.shape[1]
    three = dim == 3
    for a in prange(n_fluid):
        v0, v1, v2 = _viscous(vel, a, offsets, fluid_count, index, coef, wall_diag, three)
        values = (v0, v1, v2)
        for c in range(dim):
            value = wall_const[a, c] + values[c]
            for d in range(dim):
                value += wall_source[a, c * dim + d] * force[d]
            f[a, c] = value
    for a in prange(n_fluid):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        if smooth > 0.0:
            s0, s1, s2 = _smoothing(f, a, offsets, fluid_count, index, coef, three)
        smoothed = (s0, s1, s2)
        weight = smooth * operator.taper[a]
        for c in range(dim):
            out[a, c] = f[a, c] - weight * smoothed[c] + force[c] + pressure[a, c]


class SplitSystem(System):
    """A System whose step is V(dt/2) A(dt) V(dt/2) (see the module docstring); the
    explicit System's arrays and loops otherwise. ``acc`` holds A's acceleration."""

    def __post_init__(self):
        super().__post_init__()
        # the correction (trace or tensor) and the smoothing correction's L_h u are those
        # of the configuration here, not handed on; Antuono's gradient still is
        for name in ("correction", "tensor", "viscous"):
            self.lagged.pop(name, None)
        self.operator = None
        self.spectral_bound = 0.0
        self.stages_taken = 0
        self.superstep_stages = []  # stages of each super-step (for the record)
        self._renumbered()

    def _renumbered(self):
        n, dim = self.n_fluid, self.dim
        self.operator = None  # assembled again by the next force pass
        self._buffers = [np.zeros((n, dim)) for _ in range(4)] + [np.zeros((3, n, dim))]
        self._still = np.zeros((n, dim))  # the drift's zero acceleration (kick_drift)

    def _operator_storage(self) -> Operator:
        entries, n, dim = self.nlist.pairs, self.n_fluid, self.dim
        op = self.operator
        if op is None or len(op.index) != entries:
            op = Operator(np.zeros(n, np.int64), np.zeros(n, np.int64),
                          np.zeros(entries, np.int32), np.zeros(entries), np.zeros(entries),
                          np.zeros(entries), np.zeros(n), np.zeros((n, dim)),
                          np.zeros((n, dim * dim)), np.zeros(n), np.ones(n))
            self.operator = op
        return op

    def _pressure_pass(self, assemble: bool, hand_on: bool = True):
        particles, pairs, smoothing = self.particles(), self.pairs(), self.smoothing()
        lagged = self.lagged
        rates = equations.Rates(self.acc, self.correction, self.tensor, self.viscous,
                                lagged["grad_rho"].latest if self.antuono else self.grad_rho)
        op = self._operator_storage()
        grad_rho_prev = None
        if self.antuono:  # the main pass reads the handed-on value, a repeat the latest
            grad_rho_prev = self.grad_rho if hand_on else lagged["grad_rho"].latest.copy()
        pressure_and_operator(particles, pairs, self.walls(), smoothing, self.model(), rates,
                              op, assemble, self.tensor_corrected,
                              drho=None if self.summation else self.drho,
                              grad_rho_prev=grad_rho_prev)
        self.calls["pressure_pass"] += 1
        if not self.summation:
            self.calls["continuity_rate"] += 1
        if assemble:
            finalise_operator(self.pos, self.n_fluid, self.nlist.offsets, self.periods,
                              self.walls(), 1.0 / self.nu, self.correction, self.tensor,
                              self.tensor_corrected, op)
            self.spectral_bound = float(op.bound.max()) if self.n_fluid else 0.0
            if self.smoothing_c > 0.0:  # V's radius is that of L - (c/nu) L^2
                self.spectral_bound += self.smoothing_c / self.nu * self.spectral_bound**2
        if hand_on:
            for quantity in lagged.values():
                quantity.hand_on()

    def compute_forces(self):
        """Density (summation), pressure, wall extrapolation, A's acceleration and V
        assembled, at the current positions."""
        particles, eos = self.particles(), self.eos()
        self.calls["force_pass"] += 1
        if self.summation:
            equations.summation_density(particles, self.pairs(), self.smoothing(), eos)
            self.calls["summation_density"] += 1
        else:
            equations.equation_of_state(particles, eos)
        if self.open_ends is not None:
            self.open_ends.impose_pressure(self)
        if self.n_total > self.n_fluid:
            equations.extrapolate_walls(particles, self.pairs(), self.walls(), self.smoothing(),
                                        eos, self.force)
            self.calls["extrapolate_walls"] += 1
        self._pressure_pass(assemble=True)

    def acceleration(self) -> np.ndarray:
        """The whole acceleration V(v) of the current state (``acc`` holds A's alone)."""
        n = self.n_fluid
        out = np.zeros((n, self.dim))
        smooth = self.smoothing_c / self.nu if self.smoothing_c > 0.0 else 0.0
        operator_rate(self.vel, n, self.nlist.offsets, self.operator,
                      np.asarray(self.force, dtype=np.float64), self.acc, smooth,
                      self._buffers[2], out)
        return out

    def kick_force(self, start: float, tau: float) -> np.ndarray:
        """The body force a kick over [start, start + tau] holds: the steady force, or a
        time-dependent driving's mean over the kick by Simpson's rule (held at one end, the
        trapezoid's amplitude error (omega dt)^2 / 12 was 0.19 % at the period limit's
        43 steps a period: channel, alpha 4, 20 across)."""
        if self.driving is None:
            return np.asarray(self.force, dtype=np.float64)
        ends = [np.asarray(self.driving(t)[0], dtype=np.float64)
                for t in (start, start + 0.5 * tau, start + tau)]
        return (ends[0] + 4.0 * ends[1] + ends[2]) / 6.0

    def superstep(self, tau: float, start: float):
        """V(tau) from time ``start``: RKL2 with the stages its operator's bound needs, at
        fixed positions."""
        s = stages_for(self.spectral_bound * tau)
        mu, nu, mut, gt = rkl2_coefficients(s)
        y0, rate0, f, base, ring = self._buffers
        smooth = self.smoothing_c / self.nu if self.smoothing_c > 0.0 else 0.0
        rkl2_superstep(self.vel, self.n_fluid, self.nlist.offsets, self.operator,
                       self.kick_force(start, tau), self.acc, tau, mu, nu, mut, gt,
                       smooth, y0, rate0, ring, f, base)
        self.stages_taken += s
        self.superstep_stages.append(s)
        self.calls["viscous_stages"] += s

    def step(self, dt):
        """K(dt/2) D(dt) K(dt/2): the kicks are super-steps of v' = V(v) with the pressure
        force of their configuration held (so a steady state, where V(v) = 0, is kept
        exactly, whatever dt), the drift moves the particles at the half-step velocity
        (and a continuity density by the trapezoid of its rate at both ends, at that
        velocity); shifting as in System.step (System.drift_and_shift).
        A time-dependent driving: each kick holds its body force's mean over the kick
        (kick_force); the force pass sees the driving of t_{n+1} (set before it)."""
        n = self.n_fluid
        self.superstep(0.5 * dt, self.time)
        self.vforce[:n] = self.vel[:n]
        if not self.summation:  # D(x_n, v_{n+1/2})
            self._pressure_pass(assemble=False, hand_on=False)
            self.drho_previous = self.drho[:n].copy()
        self.drift_and_shift(dt, self._still)
        if not self.summation:
            rho_n = self.rho[:n].copy()
            self.rho[:n] += dt * self.drho_previous
        self.time += dt  # time advances in the drift: the second kick holds F(t_{n+1})
        if self.driving is not None:
            self.drive(self.time)
        self.compute_forces()
        if not self.summation:
            self.rho[:n] = rho_n + 0.5 * dt * (self.drho_previous + self.drho[:n])
            equations.equation_of_state(self.particles(), self.eos())
        self.superstep(0.5 * dt, self.time - 0.5 * dt)
