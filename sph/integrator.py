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

import numpy as np
from numba import njit

from . import equations, neighbours, regularisation

WALL_BETA_MAX = 1e3  # the lattice keeps d_a >= dx/2, so the exact extrapolation is never clamped


#: wall layers at every kernel's default h/dx, where the default dt_factors were measured
REFERENCE_WALL_LAYERS = 3


def stable_time_step(h, c0, v_max, force, nu, dt_factor, wall_layers=0, acoustic_factor=None):
    """min(a 0.25 h/(c0 + v), f 0.25 sqrt(h/|F|), f 0.125 h^2/nu x w) (Morris 1997,
    eqs 10-12) with f = dt_factor, a = acoustic_factor (None = dt_factor), w = min(1, 3 /
    wall_layers). The wall term of the viscous operator grows
    with the extrapolation factor 1 + d_b/d_a, up to 2 x wall_layers for a fluid particle
    dx/2 from the wall, so a wider support (more layers) stiffens it: measured at 20
    across, quintic is stable to dt_factor 2 at h = 0.8 dx (3 layers) but only to 1 at
    1.5 dx (5 layers), cubic to 0.75 at 2 dx (4 layers); w keeps the defaults stable."""
    stiffening = max(1.0, wall_layers / REFERENCE_WALL_LAYERS)
    acoustic = dt_factor if acoustic_factor is None else acoustic_factor
    limits = [acoustic * 0.25 * h / (c0 + v_max), dt_factor * 0.125 * h * h / nu / stiffening]
    if force != 0.0:
        limits.append(dt_factor * 0.25 * math.sqrt(h / abs(force)))
    return min(limits)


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
    shift_coefficient: float = 0.0  # A of the shifting diffusivity D = A h U dt (0 = off)
    shift_speed: float = 0.0  # U, the reference speed of the shifting diffusivity
    shift_interval: int = 1  # shift every this many steps, by the displacement of as many
    delta: float = 0.0  # density diffusion coefficient (continuity density; 0 = off)
    dx: float = 0.0  # mean particle spacing, m
    antuono: bool = False  # density diffusion with Antuono et al. 2010's gradient term
    smoothing_c: float = 0.0  # c of the viscous smoothing correction L_h - c L_h^2, m^2 (0 = off)
    p_background: float = 0.0  # background pressure of the pressure gradient, Pa
    tensor_corrected: bool = False  # 2D: the tensor form of the Laplacian correction
    disordered: bool = False  # particles off any lattice: neighbour rows in cell order (neighbours.build)
    nlist: neighbours.NeighbourList | None = None
    rebuilds: int = 0
    steps_taken: int = 0
    mass_iterations: int = 0  # of the consistent-mass start (0 = masses as built)
    mass_correction: float = 0.0  # largest relative change of a mass at the start
    initial_density_deviation: float = 0.0  # max |rho/rho0 - 1| of the initial state
    calls: Counter = field(default_factory=Counter)  # loop name -> calls, to check lean runs

    def __post_init__(self):
        n, dim = self.pos.shape
        self.acc = np.zeros((n, dim))
        self.vforce = self.vel.copy()
        self.p = np.zeros(n)
        self.drho = np.zeros(n)
        self.drho_previous = None  # drho/dt of the previous step (the trapezoidal density)
        self.correction = np.ones(n)
        # C_a of the tensor correction (c_xx, c_xy, c_yy) and the fourth moments behind it
        rows = self.n_fluid if self.tensor_corrected else 1
        self.tensor = np.tile(np.array([1.0, 0.0, 1.0]), (rows, 1))
        self.fourth = np.zeros((rows, 5))
        self.moment = np.ones(n)
        self.inv_rho = 1.0 / self.rho
        self.p_over_rho2 = np.zeros(n)
        self.periods = tuple(float(x) for x in self.periods)
        self.force = tuple(float(x) for x in self.force)
        self.shift = np.zeros((self.n_fluid, dim))
        # concentration gradient, grad u and grad rho of the shift (row per particle)
        self.shift_sums = np.zeros((self.n_fluid if self.shift_coefficient > 0.0 else 1,
                                    2 * dim + dim * dim))
        self.w_dx = regularisation.kernel_at_spacing(self, self.dx) if self.dx > 0 else 1.0
        self.shift_du = np.zeros((self.n_fluid, dim))
        self.shift_drho = np.zeros(self.n_fluid)
        self.viscous = np.zeros((self.n_fluid if self.smoothing_c > 0.0 else 1, dim))
        self.viscous_next = np.zeros_like(self.viscous)
        self.grad_rho = np.zeros((self.n_fluid if self.antuono else 1, dim))
        self.grad_rho_next = np.zeros_like(self.grad_rho)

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

    def compute_forces(self):
        """Density (summation), pressure, wall extrapolation and accelerations at the current
        positions and the force velocity ``vforce``."""
        nl = self.nlist
        eos = (self.rho0, self.c0, self.gamma, self.tait)
        if self.summation:
            equations.summation_density(self.pos, self.n_fluid, nl.offsets, nl.neighbours,
                                        self.mass, *self._common(), *eos, self.rho, self.p,
                                        self.inv_rho, self.p_over_rho2, self.p_background)
            self.calls["summation_density"] += 1
        else:
            equations.equation_of_state(self.rho, self.n_fluid, *eos, self.p, self.inv_rho,
                                        self.p_over_rho2, self.p_background)
        if self.n_total > self.n_fluid:
            equations.extrapolate_walls(self.pos, self.vforce, self.rho, self.p, self.n_fluid,
                                        self.n_total, nl.offsets, nl.neighbours,
                                        self.wall_velocity, self.wall_normal, *self._common(),
                                        self.force, *eos, self.inv_rho, self.p_over_rho2,
                                        self.p_background)
            self.calls["extrapolate_walls"] += 1
        equations.accelerations(self.pos, self.vforce, self.inv_rho, self.p_over_rho2,
                                self.mass, self.n_fluid, nl.offsets, nl.neighbours,
                                self.wall_normal, self.wall_distance, self.wall_velocity,
                                self.wall_curvature, self.wall_axis, *self._common(), self.nu, self.eta2, self.force, self.alpha,
                                self.c0, self.wall_model, WALL_BETA_MAX, self.correction,
                                self.moment, self.smoothing_c,
                                self.viscous if self.smoothing_c > 0.0 else None,
                                self.viscous_next, self.acc, self.rho,
                                2.0 * self.delta * self.h * self.c0,
                                self.grad_rho if self.antuono else None, self.grad_rho_next,
                                None if self.summation else self.drho,
                                self.tensor if self.tensor_corrected else None, self.fourth)
        self.calls["accelerations"] += 1
        if not self.summation:
            self.calls["continuity_rate"] += 1  # fused into the acceleration pass
            if self.delta > 0.0:
                self.calls["density_diffusion"] += 1
            if self.antuono:
                self.grad_rho, self.grad_rho_next = self.grad_rho_next, self.grad_rho
        if self.smoothing_c > 0.0:
            self.viscous, self.viscous_next = self.viscous_next, self.viscous
        if self.tensor_corrected:
            equations.tensor_correction(self.fourth, self.n_fluid, self.tensor)
        elif self.corrected:
            np.divide(1.0, self.moment[: self.n_fluid], out=self.correction[: self.n_fluid])

    def step(self, dt):
        """One kick-drift-kick step whose forces see the predicted end-of-step velocity
        v_n + dt a_n (a_n from the previous force pass), so the velocity update is the
        trapezoidal rule v_{n+1} = v_n + dt (a_n + a_{n+1}) / 2, second order also for the
        viscous term (plain KDK evaluates it at the half-step velocity and is first order
        there). Reusing a_n makes it a two-step scheme, stable for |lambda| dt <= 1 (half
        Heun's limit; the kernels' default dt_factor respect it, sph.kernels)."""
        n = self.n_fluid
        moved = equations.kick_drift(self.pos, self.vel, self.vforce, self.acc, n, dt,
                                     self.periods, self.nlist.reference)
        if moved >= 0.5 * self.skin:
            self.update_neighbours()
        self.steps_taken += 1
        if self.shifts_at(self.steps_taken):
            self.shift_particles(dt * self.shift_interval)
        if not self.summation:
            # continuity density: the forces see the predicted rho_n + dt D_n (as they see
            # v_n + dt a_n), their pass gives D_{n+1}, and then the trapezoidal rule like the
            # velocity's: rho_{n+1} = rho_n + dt (D_n + D_{n+1}) / 2. (The rate at x_{n+1}
            # with v_{n+1/2} alone is first order in dt: at Re 100 it was most of the
            # vortex's decay error at 32 across.) One pair pass instead of two.
            if self.drho_previous is None:
                self.drho_previous = self.drho[:n].copy()
            rho_n = self.rho[:n].copy()
            self.rho[:n] += dt * self.drho_previous
        self.compute_forces()
        if not self.summation:
            self.rho[:n] = rho_n + 0.5 * dt * (self.drho_previous + self.drho[:n])
            self.drho_previous[:] = self.drho[:n]
            equations.equation_of_state(self.rho, n, self.rho0, self.c0, self.gamma, self.tait,
                                        self.p, self.inv_rho, self.p_over_rho2,
                                        self.p_background)
        equations.kick(self.vel, self.acc, n, 0.5 * dt)

    def shifts_at(self, step: int) -> bool:
        return self.shift_coefficient > 0.0 and step % self.shift_interval == 0

    def shift_particles(self, dt):
        """delta-plus shifting with D = A h U dt and the Taylor correction of the velocity
        (and of a continuity density), see sph.regularisation; before the force pass, so
        that it sees the shifted state (sums taken from the previous force pass instead,
        one step old, raised the vortex's errors by 30-70 %). With the smoothing correction
        on (its nu L_h u at hand) the velocity's correction is second order."""
        n, nl = self.n_fluid, self.nlist
        coefficient = self.shift_coefficient * self.h * self.shift_speed * dt
        regularisation.shift_sums(self.pos, self.vforce, self.rho, self.mass, n, nl.offsets,
                                  nl.neighbours, *self._common(), self.w_dx, self.shift_sums)
        regularisation.shift_from_sums(self.pos, self.shift_sums, n, nl.offsets, nl.neighbours,
                                       self.wall_normal, self.wall_distance, self.periods,
                                       coefficient, 0.05 * self.dx, self.shift, self.shift_du,
                                       self.shift_drho)
        if self.smoothing_c > 0.0:
            # second-order Taylor term 1/2 dr dr : grad grad u, isotropic part
            # |dr|^2 / (2 dim) lap u, with lap u = (nu L_h u) / nu of the last force pass:
            # without it the shifted velocity is biased by O(|dr|^2) per step, an O(dt)
            # error in total that kept the vortex's energy too high
            r2 = np.einsum("ij,ij->i", self.shift, self.shift)
            self.shift_du += (0.5 / (self.dim * self.nu)) * r2[:, None] * self.viscous
        self.vel[:n] += self.shift_du
        self.vforce[:n] += self.shift_du
        if not self.summation:
            self.rho[:n] += self.shift_drho
        moved = regularisation.apply_shift(self.pos, self.shift, n, self.periods, nl.reference)
        self.calls["shift"] += 1
        if moved >= 0.5 * self.skin:
            self.update_neighbours()

    def health(self):
        return equations.health(self.vel, self.rho, self.pos, self.n_fluid, self.rho0)

    def interactions(self) -> int:
        """Directed fluid-particle pairs inside the kernel support (what one force pass evaluates)."""
        nl = self.nlist
        return int(_count_inside(self.pos, self.n_fluid, nl.offsets, nl.neighbours,
                                 self.support * self.h, self.periods))


@njit(cache=True)
def _count_inside(pos, n_fluid, offsets, nbrs, radius, periods):
    count = 0
    for a in range(n_fluid):
        for k in range(offsets[a], offsets[a + 1]):
            if equations.separation(pos, a, nbrs[k], periods)[3] < radius:
                count += 1
    return count
