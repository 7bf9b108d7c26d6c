"""Time step and the kick-drift-kick update, second order for velocity-dependent forces.

The forces of a step see the predicted end-of-step velocity v_n + dt a_n, so the
velocity update is the trapezoidal rule and second order for the viscous term too
(plain kick-drift-kick evaluates it at the half-step velocity and is first order).
The step reuses the previous force pass's acceleration, so it is stable only for
|lambda_max| dt <= 1; the wall term stiffens with the number of wall layers, so the
viscous limit is divided by layers / 3 beyond three (``stable_time_step``). A
continuity density follows the same scheme, rho_{n+1} = rho_n + dt (D_n + D_{n+1}) / 2,
its rate computed in the force pass. The step size's effect on error and stability is
measured by the study ``extremes_dt`` of ``config/extended.yaml``
(page ``extremes/analysis.html``).
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numba import njit

from . import equations, neighbours, regularisation

#: wall layers at every kernel's default h/dx, where the default dt_factors were measured
REFERENCE_WALL_LAYERS = 3


#: steps per period of a time-dependent driving at dt_factor 1 (the period limit below)
STEPS_PER_PERIOD = 64


def stable_time_step(h, c0, v_max, force, nu, dt_factor, wall_layers=0, acoustic_factor=None,
                     period=None, smoothing_c=0.0, kernel_dt_factor=1.0):
    """min(a 0.25 h/(c0 + v), f 0.25 sqrt(h/|F|), f 0.125 h^2/nu x w / s, f T / 64) (Morris
    1997, eqs 10-12) with f = dt_factor, a = acoustic_factor (None = dt_factor), w = min(1,
    3 / wall_layers), s = viscous_stiffening(h, smoothing_c, kernel_dt_factor), T the
    shortest period of a time-dependent driving (its highest harmonic; None: steady). The
    period limit is one of accuracy: the trapezoidal rule integrates cos(omega t) with the
    amplitude error (omega dt)^2 / 12, 8e-4 at 64 steps a period (2e-3
    at the largest default f, 1.5; measured in the channel at alpha 20, 40 across: the flux
    amplitude error falls from -0.12 % to 0.005 % as f goes from 1.5 to 0.375, while
    error_l2, 0.7 %, is spatial); the viscous limit alone, which does not depend on omega,
    leaves 8 steps a period at alpha = 20 with 20 particles across. The wall term of the
    viscous operator grows
    with the extrapolation factor 1 + d_b/d_a, up to 2 x wall_layers for a fluid particle
    dx/2 from the wall, so a wider support (more layers) stiffens it: measured at 20
    across, quintic is stable to dt_factor 2 at h = 0.8 dx (3 layers) but only to 1 at
    1.5 dx (5 layers), cubic to 0.75 at 2 dx (4 layers); w keeps the defaults stable."""
    stiffening = (max(1.0, wall_layers / REFERENCE_WALL_LAYERS)
                  * viscous_stiffening(h, smoothing_c, kernel_dt_factor))
    acoustic = dt_factor if acoustic_factor is None else acoustic_factor
    limits = [acoustic * 0.25 * h / (c0 + v_max), dt_factor * 0.125 * h * h / nu / stiffening]
    if force != 0.0:
        limits.append(dt_factor * 0.25 * math.sqrt(h / abs(force)))
    if period is not None:
        limits.append(dt_factor * period / STEPS_PER_PERIOD)
    return min(limits)


def viscous_stiffening(h, smoothing_c, kernel_dt_factor):
    """1 + c / (f_k 0.125 h^2): how much the smoothing correction L_h - c L_h^2 (c in m^2, 0
    = off) raises the viscous operator's spectral radius, rho (1 + c rho / nu), at the rho
    the kernel's default dt_factor f_k is stable for, nu / (f_k 0.125 h^2) (1.56 to 1.8 at
    the kernels' defaults). Without it the explicit runs of cubic and Wendland at their
    default dt_factor diverge in the channel at Re 1, 20 across; with it quintic (16
    across) is stable to dt_factor 2.5, as it was to 2 without the correction."""
    return 1.0 + smoothing_c / (kernel_dt_factor * 0.125 * h * h)


@dataclass
class System:
    """Particle arrays (fluid first, then walls) and the constants the loops need.

    ``vel`` is the particle velocity; ``vforce`` the velocity the forces see: the
    predicted end-of-step velocity for the fluid, the wall model's value for walls.
    """
    pos: np.ndarray  # (n, dim)
    vel: np.ndarray
    rho: np.ndarray
    mass: np.ndarray  # (n,)
    wall_normal: np.ndarray  # (n_wall, dim) unit, from the fluid into the wall
    wall_distance: np.ndarray  # (n_wall,) behind the wall surface, m
    wall_velocity: np.ndarray  # (n_wall, dim) velocity of the wall surface
    wall_curvature: np.ndarray  # (n_wall,) 1 / radius of a wall concave towards the fluid, 0 = flat
    wall_axis: np.ndarray  # (n_wall, dim) direction along which a curved wall is flat (or 0)
    n_fluid: int
    periods: tuple  # per axis, 0 = not periodic
    kcode: int
    h: float
    sigma: float
    support: float  # in units of h
    nu: float
    eta2: float  # absolute, m^2
    force: tuple  # body force per axis
    rho0: float
    c0: float
    gamma: float
    tait: bool
    alpha: float
    summation: bool
    wall_model: int  # equations.MIRROR, LINEAR or QUADRATIC
    skin: float  # m
    corrected: bool  # Laplacian correction of the viscous term
    shift_diffusivity: float = 0.0  # K of the shift velocity -K grad C, m^2/s (0 = no shifting)
    shift_heun: bool = False  # Heun's rule for the shift (shift_particles), else forward Euler
    # the explicit stable step at the kernel's default dt_factors (a function of the physics
    # and the resolution), to which the shift's limits per step refer (shift_rates)
    shift_reference_step: float = 0.0
    delta: float = 0.0  # density diffusion coefficient (continuity density; 0 = off)
    dx: float = 0.0  # mean particle spacing, m
    antuono: bool = False  # density diffusion with Antuono et al. 2010's gradient term
    smoothing_c: float = 0.0  # c of the viscous smoothing correction L_h - c L_h^2, m^2 (0 = off)
    p_background: float = 0.0  # background pressure of the pressure gradient, Pa
    tensor_corrected: bool = False  # 2D: the tensor form of the Laplacian correction
    disordered: bool = False  # particles off any lattice: neighbour rows in cell order (neighbours.build)
    # t -> (body force per axis, factor of the walls' surface velocity, its rate) of a
    # time-dependent driving (sph.scenes.Scene.driving; None = steady: force and
    # wall_velocity hold for all t), applied by drive() before each force pass
    driving: Callable | None = None
    # open ends (sph.open_ends.OpenEnds; None = none): the buffers' pressure after each
    # density pass, their state held in a shift; the fluid count then changes
    open_ends: object | None = None
    pressure_gradient_scale: float = 1.0  # 1 / M of the pressure gradient (sph.scheme)
    time: float = 0.0  # simulated time of the state, s
    nlist: neighbours.NeighbourList | None = None
    rebuilds: int = 0
    steps_taken: int = 0
    mass_iterations: int = 0  # of the consistent-mass start (0 = masses as built)
    mass_correction: float = 0.0  # largest relative change of a mass at the start
    initial_density_deviation: float = 0.0  # max |rho/rho0 - 1| of the initial state
    calls: Counter = field(default_factory=Counter)  # loop name -> calls, to check lean runs

    def __post_init__(self):
        n, dim = self.pos.shape
        fluid = self.n_fluid
        self.acc = np.zeros((n, dim))
        self.vforce = self.vel.copy()
        self.p = np.zeros(n)
        self.drho = np.zeros(n)
        self.drho_previous = None  # drho/dt of the previous step (the trapezoidal density)
        self.correction = np.ones(n)
        self.moment = np.ones(fluid)  # the uncorrected run's scratch for rates.correction
        self.inv_rho = 1.0 / self.rho
        self.p_over_rho2 = np.zeros(n)
        self.periods = tuple(float(x) for x in self.periods)
        self.force = tuple(float(x) for x in self.force)
        # What a force pass yields for the next one (the Laplacian correction, the
        # smoothing correction's nu L_h u, Antuono's density gradient) is handed on as the
        # linear extrapolation of its last two values, so that the next pass, at positions
        # one step on, sees it to O(dt^2): a one-step-old value makes the step first order
        # wherever particles move relative to each other.
        self.lagged = {}
        if self.corrected and not self.tensor_corrected:
            self.lagged["correction"] = Extrapolated(self.correction[:fluid])
        # C_a of the tensor correction (c_xx, c_xy, c_yy)
        rows = fluid if self.tensor_corrected else 1
        self.tensor = np.tile(np.array([1.0, 0.0, 1.0]), (rows, 1))
        if self.tensor_corrected:
            self.lagged["tensor"] = Extrapolated(self.tensor)
        self.viscous = np.zeros((fluid if self.smoothing_c > 0.0 else 1, dim))
        if self.smoothing_c > 0.0:
            self.lagged["viscous"] = Extrapolated(self.viscous)
        self.grad_rho = np.zeros((fluid if self.antuono else 1, dim))
        if self.antuono:
            self.lagged["grad_rho"] = Extrapolated(self.grad_rho)
        shifting = self.shift_diffusivity > 0.0
        # concentration gradient, grad u, grad rho and the kernel sum of the shift (row
        # per particle: regularisation.shift_sums)
        self.shift_sums = np.zeros((fluid if shifting else 1,
                                    regularisation.shift_sum_columns(dim)))
        self.w_dx = regularisation.kernel_at_spacing(self, self.dx) if self.dx > 0 else 1.0
        # the shift velocity dv and the rates (grad u) . dv, (grad rho) . dv it implies
        self.shift_velocity = np.zeros((fluid if shifting else 1, dim))
        self.shift_du = np.zeros_like(self.shift_velocity)
        self.shift_drho = np.zeros(len(self.shift_velocity))
        # Heun's shift: the sums and rates of its first stage (heun_shift)
        heun = shifting and self.shift_heun
        self.shift_first = tuple(np.zeros((fluid if heun else 1,) + a.shape[1:])
                                 for a in (self.shift_sums, self.shift_velocity,
                                           self.shift_du, self.shift_drho))
        # mean continuity density less mean kernel sum at t = 0 (keep_kernel_sum_mean)
        self.kernel_sum_offset = None
        # a driven wall's surface velocity is wall_velocity at factor 1 times the driving's
        # factor; its acceleration enters the quadratic wall model (None: walls do not accelerate)
        self.wall_acceleration = None
        if self.driving is not None:
            self.wall_velocity_unit = self.wall_velocity.copy()
            self.wall_acceleration = np.zeros_like(self.wall_velocity)
            self.drive(self.time)

    def drive(self, t: float):
        """Set the driving of time t: the body force, the walls' surface velocity and its
        acceleration (a time-dependent driving only; the arrays are updated in place)."""
        force, factor, rate = self.driving(t)
        self.force = tuple(float(x) for x in force)
        np.multiply(self.wall_velocity_unit, factor, out=self.wall_velocity)
        np.multiply(self.wall_velocity_unit, rate, out=self.wall_acceleration)

    def acceleration(self) -> np.ndarray:
        """The fluid's acceleration of the latest force pass."""
        return self.acc[: self.n_fluid]

    def restart_lagged(self):
        """The lagged quantities start again from the next force pass (the state was set,
        not stepped: the initial state, or a test's)."""
        for quantity in self.lagged.values():
            quantity.restart()

    @property
    def n_total(self) -> int:
        return len(self.rho)

    @property
    def dim(self) -> int:
        return self.pos.shape[1]

    def update_neighbours(self):
        """Build the Verlet list (kick_drift tells when particles moved half the skin)."""
        self.nlist = neighbours.build(self.pos, self.n_fluid, self.support * self.h + self.skin,
                                      self.periods, sort=not self.disordered)
        self.rebuilds += 1

    def _common(self):
        return (self.kcode, self.h, self.sigma, self.support, self.periods)

    # the bundles the numba loops take (sph.equations); the arrays are shared, not copied
    def smoothing(self) -> equations.Smoothing:
        return equations.Smoothing(self.kcode, self.h, self.sigma, self.support, self.periods)

    def particles(self) -> equations.Particles:
        return equations.Particles(self.pos, self.vforce, self.mass, self.rho, self.p,
                                   self.inv_rho, self.p_over_rho2, self.n_fluid)

    def pairs(self) -> equations.Pairs:
        return equations.Pairs(self.nlist.offsets, self.nlist.neighbours)

    def walls(self) -> equations.Walls:
        return equations.Walls(self.wall_normal, self.wall_distance, self.wall_velocity,
                               self.wall_curvature, self.wall_axis, self.wall_model)

    def eos(self) -> equations.EquationOfState:
        return equations.EquationOfState(self.rho0, self.c0, self.gamma, self.tait,
                                         self.p_background, self.pressure_gradient_scale)

    def model(self) -> equations.Model:
        return equations.Model(self.nu, self.eta2, self.force, self.alpha, self.c0,
                               2.0 * self.delta * self.h * self.c0, self.smoothing_c)

    def compute_forces(self):
        """Density (summation), pressure, wall extrapolation and accelerations at the current
        positions and the force velocity ``vforce``."""
        particles, pairs, smoothing, eos = self.particles(), self.pairs(), self.smoothing(), self.eos()
        self.calls["force_pass"] += 1
        if self.summation:
            equations.summation_density(particles, pairs, smoothing, eos)
            self.calls["summation_density"] += 1
        else:
            equations.equation_of_state(particles, eos)
        if self.open_ends is not None:
            self.open_ends.impose_pressure(self)
        walls = self.walls()
        if self.n_total > self.n_fluid:
            equations.extrapolate_walls(particles, pairs, walls, smoothing, eos, self.force)
            self.calls["extrapolate_walls"] += 1
        lagged = self.lagged
        rates = equations.Rates(
            self.acc, lagged["correction"].latest if "correction" in lagged else self.moment,
            lagged["tensor"].latest if self.tensor_corrected else self.tensor,
            lagged["viscous"].latest if self.smoothing_c > 0.0 else self.viscous,
            lagged["grad_rho"].latest if self.antuono else self.grad_rho)
        equations.accelerations(
            particles, pairs, walls, smoothing, self.model(), self.correction, rates,
            drho=None if self.summation else self.drho,
            tensor=self.tensor if self.tensor_corrected else None,
            viscous_prev=self.viscous if self.smoothing_c > 0.0 else None,
            grad_rho_prev=self.grad_rho if self.antuono else None,
            wall_acceleration=self.wall_acceleration)
        self.calls["accelerations"] += 1
        if not self.summation:
            self.calls["continuity_rate"] += 1  # fused into the acceleration pass
            if self.delta > 0.0:
                self.calls["density_diffusion"] += 1
        for quantity in lagged.values():
            quantity.hand_on()

    def step(self, dt):
        """One kick-drift-kick step whose forces see the predicted end-of-step velocity
        v_n + dt a_n (a_n from the previous force pass), so the velocity update is the
        trapezoidal rule v_{n+1} = v_n + dt (a_n + a_{n+1}) / 2, second order also for the
        viscous term (plain KDK evaluates it at the half-step velocity and is first order
        there). Reusing a_n makes it a two-step scheme, stable for |lambda| dt <= 1 (half
        Heun's limit; the kernels' default dt_factor respect it, sph.kernels).

        Shifting (drift_and_shift) comes before the force pass, so that the forces see the
        shifted state. A continuity density follows the velocity's rule:
        the forces see rho_n + dt D_n, their pass gives D_{n+1}, then
        rho_{n+1} = rho_n + dt (D_n + D_{n+1}) / 2 (one pair pass for both).

        A time-dependent driving is set for t_{n+1} before the force pass (drive), so the
        step integrates it by the same trapezoidal rule, second order."""
        n = self.n_fluid
        self.drift_and_shift(dt, self.acc)
        if not self.summation:
            if self.drho_previous is None:
                self.drho_previous = self.drho[:n].copy()
            rho_n = self.rho[:n].copy()
            self.rho[:n] += dt * self.drho_previous
        self.time += dt
        if self.driving is not None:
            self.drive(self.time)
        self.compute_forces()
        if not self.summation:
            self.rho[:n] = rho_n + 0.5 * dt * (self.drho_previous + self.drho[:n])
            self.drho_previous[:] = self.drho[:n]
            equations.equation_of_state(self.particles(), self.eos())
        equations.kick(self.vel, self.acc, n, 0.5 * dt)

    def drift_and_shift(self, dt, acc):
        """The half kick with ``acc``, the drift and, where the particles shift, the shift
        (shift_particles) at the drift's midpoint: half drift, shift by dt, half drift, a
        Strang splitting of drift and shift. Placed after the whole drift, the shift
        lagged the advection by dt / 2 and the vortex's trajectory was first order in dt
        (the change per halving of dt_factor shrank 1.66x; 3.86x at the midpoint, 25 across,
        50 steps); Heun's rule there had shrunk 2.64x over 1500 steps of the walled channel
        from a random layout, 4.16x at the midpoint."""
        n = self.n_fluid
        shifting = self.shift_diffusivity > 0.0
        moved = equations.kick_drift(self.pos, self.vel, self.vforce, acc, n, dt,
                                     self.periods, self.nlist.reference,
                                     0.5 if shifting else 1.0)
        if moved >= 0.5 * self.skin:
            self.update_neighbours()
        self.steps_taken += 1
        if shifting:
            self.shift_particles(dt)
            # the drift's second half, at the shifted particles' corrected velocity
            moved = equations.drift(self.pos, self.vel, n, 0.5 * dt, self.periods,
                                    self.nlist.reference)
            if moved >= 0.5 * self.skin:
                self.update_neighbours()

    def shift_particles(self, dt):
        """delta-plus shifting: the particles move relative to the fluid with the shift
        velocity dv = -K grad C (sph.regularisation), before the force pass, the velocity
        and a continuity density with them by their Taylor rates (grad u) . dv and
        (grad rho) . dv; the density's mean then follows keep_continuity_mean. Two time
        rules (``shift_integrator``):

        * forward Euler (the default): one shift by dt dv, one shift pass a step;
        * Heun (heun_shift): a second shift pass a step (+46 % a step on the Taylor-Green
          bench); the same real stability interval.

        Both start at the drift's midpoint (drift_and_shift). The figures below were
        measured with both after the whole drift (Heun's first stage at the step's start),
        before they moved to the midpoint:

        Measured, Taylor-Green Re 100, t v0/L = 2, L2 / L1 / decay error, forward Euler ->
        Heun at the default step: quintic 50 across 0.158 / 0.119 / 0.196 % -> 0.175 /
        0.154 / 0.285 % (L2 with smaller steps: Heun 0.140 % at half the step, forward
        Euler 0.146 and 0.159 % at a quarter and an eighth); Wendland 50 across 0.80 ->
        1.17 %, 1.26 and 1.27 % with either at a quarter of the step
        (forward Euler's lower error at the default step is its first-order time error);
        quintic 25 across 0.398 -> 0.546 %, Wendland 25 across 1.96 -> 1.98 %. The profile
        change per halving of dt_factor (25 across, 50 steps) shrinks 1.66x with forward
        Euler, 4.05x with Heun (tests/test_scheme.py). The walled channel at Re 100 from a
        random layout, 16 across: Heun 4.32x over 300 steps (forward Euler 2.21x), but
        2.64x over 1500 steps, from a source found neither in the shift's limits nor in the
        density (it shows with summation density too)."""
        if self.shift_heun:
            self.heun_shift(dt)
            return
        n = self.n_fluid
        self.shift_rates(dt, self.shift_sums, self.shift_velocity, self.shift_du,
                         self.shift_drho)
        self.shift_by(dt * self.shift_velocity, dt * self.shift_du, dt * self.shift_drho[:n])
        if not self.summation:
            self.keep_continuity_mean(dt, self.shift_drho[:n])
        self.calls["shift"] += 1

    def heun_shift(self, dt):
        """Heun's rule for the shift: the rates dv_1 here (the drift's midpoint), a move by
        dt dv_1, the rates dv_2 there, then a move by dt (dv_2 - dv_1) / 2; the velocity and
        a continuity density by the same rule with their rates."""
        n = self.n_fluid
        _, dv1, du1, drho1 = self.shift_first
        self.shift_rates(dt, *self.shift_first)
        self.shift_by(dt * dv1, dt * du1, dt * drho1[:n])
        self.shift_rates(dt, self.shift_sums, self.shift_velocity, self.shift_du,
                         self.shift_drho)
        self.shift_by(0.5 * dt * (self.shift_velocity - dv1), 0.5 * dt * (self.shift_du - du1),
                      0.5 * dt * (self.shift_drho[:n] - drho1[:n]))
        if not self.summation:
            self.keep_continuity_mean(0.5 * dt, self.shift_drho[:n] + drho1[:n])
        self.calls["shift"] += 1

    def shift_by(self, dr, du, drho):
        """Move the fluid particles by ``dr`` relative to the fluid, their velocity (and
        the one the forces see) by ``du`` and a continuity density by ``drho``."""
        n = self.n_fluid
        self.vel[:n] += du
        self.vforce[:n] += du
        if not self.summation:
            self.rho[:n] += drho
        self.move_by_shift(dr)

    def shift_rates(self, dt, sums, dv, du, drho):
        """The shift sums at the current positions into ``sums`` (one shift pass), and the
        shift velocity ``dv`` with its rates ``du``, ``drho`` (regularisation.shift_velocity;
        none in an open end's buffer). Its limits (a move of at most 0.05 dx, and half the
        distance to a wall, per step) hold per step of max(dt, shift_reference_step): as
        speeds they do not grow as dt_factor shrinks, so the capped shift, and with it the
        trajectory, converges in dt (with the limits per dt, the vortex's shift was capped
        at the default step only, from step 60 of 200 at 25 across, and the change per
        halving of dt_factor over 200 steps grew 1.7x instead of shrinking)."""
        regularisation.shift_sums(self.particles(), self.pairs(), self.smoothing(), self.w_dx,
                                  sums)
        limit_dt = max(dt, self.shift_reference_step)
        regularisation.shift_velocity(self.particles(), self.pairs(), self.walls(),
                                      self.periods, sums, self.shift_diffusivity,
                                      0.05 * self.dx / limit_dt, limit_dt, dv, du, drho)
        if self.open_ends is not None:
            self.open_ends.hold_shift(dv, du, drho)
        self.calls["shift_pass"] += 1

    def move_by_shift(self, dr):
        moved = regularisation.apply_shift(self.pos, dr, self.n_fluid, self.periods,
                                           self.nlist.reference)
        if moved >= 0.5 * self.skin:
            self.update_neighbours()

    def keep_continuity_mean(self, dt, rate) -> None:
        """The shifted continuity density's mean, one rule for every flow. Where walls or
        open ends bound the fluid, the continuity rate exchanges volume across that
        boundary and the shift moves particles against it, so the mean follows the
        particles' own kernel sums (keep_kernel_sum_mean). A fully periodic fluid has no
        such exchange: its continuity rate conserves the mean, while the mean kernel sum
        moves with the disorder alone (a lattice's is a partition of unity, a disordered
        layout's is larger), so there the shift's Taylor step is kept from changing the
        mean (the Wendland vortex, 25 across: 2.9 % with the kernel sums' mean, 1.96 %
        with this). ``dt`` x ``rate``: the step's Taylor change of the density."""
        if self.mean_follows_kernel_sums():
            self.keep_kernel_sum_mean()
        else:
            self.rho[:self.n_fluid] -= dt * rate.mean()

    def mean_follows_kernel_sums(self) -> bool:
        """Whether walls or open ends bound the fluid (keep_continuity_mean's rule)."""
        return self.n_total > self.n_fluid or self.open_ends is not None

    def keep_kernel_sum_mean(self) -> None:
        """Shift every free particle's continuity density by one amount so that their mean
        stays the mean of their kernel sums (shift_sums' last column) plus the offset of the
        state the run starts from (start_kernel_sum_offset; else of the first shift).
        Shifted particles do not move with the velocity whose continuity rate the density
        integrates, so without this the mean drifts from the particles' own kernel sum
        (sph.regularisation). Free: every fluid particle but the open ends' buffers, whose
        state the ends set."""
        gap = self.kernel_sum_gap()
        if self.kernel_sum_offset is None:
            self.kernel_sum_offset = gap
        self.rho[self.free_fluid()] -= gap - self.kernel_sum_offset

    def start_kernel_sum_offset(self) -> None:
        """keep_kernel_sum_mean's offset from the current state (sph.solver.start: the state
        at t = 0), where that rule holds; taken at the first shift instead, it would depend
        on the step (the walled channel at Re 100 from a random layout, Heun's shift, 300
        steps: the change per halving of dt_factor shrinks 2.2x, from t = 0 4.3x)."""
        if self.shift_diffusivity <= 0.0 or self.summation or not self.mean_follows_kernel_sums():
            return
        regularisation.shift_sums(self.particles(), self.pairs(), self.smoothing(), self.w_dx,
                                  self.shift_sums)
        self.calls["shift_pass"] += 1
        self.kernel_sum_offset = self.kernel_sum_gap()

    def free_fluid(self):
        """The fluid particles whose state the run integrates: all but open ends' buffers."""
        return slice(0, self.n_fluid) if self.open_ends is None else self.open_ends.free()

    def kernel_sum_gap(self) -> float:
        """Mean continuity density less mean kernel sum (shift_sums' last column) of the
        free fluid."""
        free = self.free_fluid()
        return float(self.rho[free].mean() - self.shift_sums[free, -1].mean())

    def renumber_fluid(self, index: np.ndarray) -> None:
        """The fluid particles become those at ``index`` of the current ones (each kept,
        dropped or repeated: a repeat, a created particle, starts as a copy of its source);
        the walls stay. For open ends (sph.open_ends), whose fluid count changes. The lagged
        quantities keep their history per particle (a created particle's is its source's);
        the neighbour list is rebuilt."""
        n = self.n_fluid
        index = np.asarray(index, dtype=np.int64)
        full = np.concatenate([index, np.arange(n, self.n_total)])
        for name in ("pos", "vel", "vforce", "rho", "mass", "acc", "p", "drho", "correction",
                     "inv_rho", "p_over_rho2"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[full]))
        rows = {"moment": True, "tensor": self.tensor_corrected,
                "viscous": self.smoothing_c > 0.0, "grad_rho": self.antuono}
        shifting = self.shift_diffusivity > 0.0
        rows.update(dict.fromkeys(("shift_sums", "shift_velocity", "shift_du", "shift_drho"),
                                  shifting))
        for name, per_particle in rows.items():
            if per_particle:
                setattr(self, name, np.ascontiguousarray(getattr(self, name)[index]))
        if self.drho_previous is not None:
            self.drho_previous = self.drho_previous[index]
        if shifting and self.shift_heun:
            self.shift_first = tuple(np.ascontiguousarray(x[index]) for x in self.shift_first)
        self.n_fluid = len(index)
        targets = {"correction": self.correction[: self.n_fluid], "tensor": self.tensor,
                   "viscous": self.viscous, "grad_rho": self.grad_rho}
        for name, quantity in self.lagged.items():
            quantity.target = targets[name]
            quantity.latest = quantity.latest[index]
            if quantity.previous is not None:
                quantity.previous = quantity.previous[index]
        self._renumbered()
        self.update_neighbours()

    def _renumbered(self):
        """What a subclass keeps per fluid particle beyond the System's arrays."""

    def health(self):
        return equations.health(self.vel, self.rho, self.pos, self.n_fluid, self.rho0)

    def interactions(self) -> int:
        """Directed fluid-particle pairs inside the kernel support (what one force pass evaluates)."""
        nl = self.nlist
        return int(_count_inside(self.pos, self.n_fluid, nl.offsets, nl.neighbours,
                                 self.support * self.h, self.periods))

    def nearest_fluid_distances(self) -> np.ndarray:
        """Each fluid particle's distance to its nearest other fluid particle, m (inf where
        none is within the neighbour list's radius)."""
        nl = self.nlist
        nearest = np.full(self.n_fluid, np.inf)
        _nearest_fluid(self.pos, self.n_fluid, nl.offsets, nl.neighbours, self.periods, nearest)
        return nearest


@njit(cache=True)
def _nearest_fluid(pos, n_fluid, offsets, nbrs, periods, nearest):
    for a in range(n_fluid):
        for k in range(offsets[a], offsets[a + 1]):
            b = nbrs[k]
            if b < n_fluid and b != a:
                nearest[a] = min(nearest[a], equations.separation(pos, a, b, periods)[3])


@njit(cache=True)
def _count_inside(pos, n_fluid, offsets, nbrs, radius, periods):
    count = 0
    for a in range(n_fluid):
        for k in range(offsets[a], offsets[a + 1]):
            if equations.separation(pos, a, nbrs[k], periods)[3] < radius:
                count += 1
    return count


class Extrapolated:
    """A per-particle quantity that a force pass yields for the next one. The pass writes
    ``latest``; ``hand_on`` puts 2 latest - previous (its linear extrapolation one step on,
    O(dt^2) accurate) into ``target``, the array the next pass reads. Until there are two
    values, the latest one is handed on as it is."""

    def __init__(self, target: np.ndarray):
        self.target = target
        self.latest = target.copy()
        self.previous = None

    def restart(self):
        """Forget the history: the next value is handed on as it is (the state was set,
        not advanced)."""
        self.previous = None

    def hand_on(self):
        if self.previous is None:
            self.previous = self.latest.copy()
        np.subtract(2.0 * self.latest, self.previous, out=self.target)
        self.previous[...] = self.latest
