"""Time step and the kick-drift-kick (velocity Verlet) update."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import equations, neighbours

WALL_BETA_MAX = 1e3  # the lattice keeps d_a >= dx/2, so the exact extrapolation is never clamped


def stable_time_step(h, c0, v_max, force, nu, dt_factor):
    """dt_factor x min(0.25 h/(c0 + v), 0.25 sqrt(h/|F|), 0.125 h^2/nu) (Morris 1997, eqs 10-12)."""
    limits = [0.25 * h / (c0 + v_max), 0.125 * h * h / nu]
    if force != 0.0:
        limits.append(0.25 * math.sqrt(h / abs(force)))
    return dt_factor * min(limits)


@dataclass
class System:
    """Particle arrays (fluid first, then walls) and the constants the loops need."""
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    drho: np.ndarray
    wall_depth: np.ndarray
    n_fluid: int
    mass: float
    kcode: int
    h: float
    sigma: float
    support: float  # in units of h
    length: float
    height: float
    half_width: float
    nu: float
    eta2: float  # absolute, m^2
    force: float
    rho0: float
    c0: float
    gamma: float
    tait: bool
    alpha: float
    summation: bool
    morris_walls: bool
    walls: bool
    skin: float  # m
    corrected: bool  # Laplacian correction of the viscous term
    nlist: neighbours.NeighbourList | None = None
    rebuilds: int = 0
    correction: np.ndarray | None = None  # 1 / moment of the previous force pass
    moment: np.ndarray | None = None
    inv_rho: np.ndarray | None = None
    p_over_rho2: np.ndarray | None = None

    def __post_init__(self):
        self.correction = np.ones(self.n_total)
        self.moment = np.ones(self.n_total)
        self.inv_rho = 1.0 / self.rho
        self.p_over_rho2 = np.zeros(self.n_total)

    @property
    def n_total(self) -> int:
        return len(self.rho)

    def update_neighbours(self):
        """Build the Verlet list (kick_drift tells when particles moved half the skin)."""
        self.nlist = neighbours.build(self.pos, self.n_fluid, self.support * self.h + self.skin,
                                      self.length, self.height)
        self.rebuilds += 1

    def compute_forces(self):
        """Density (summation), pressure, wall extrapolation and accelerations at the current state."""
        nl = self.nlist
        common = (self.kcode, self.h, self.sigma, self.support, self.length, self.height)
        eos = (self.rho0, self.c0, self.gamma, self.tait)
        if self.summation:
            equations.summation_density(self.pos, self.n_fluid, nl.offsets, nl.neighbours,
                                        self.mass, *common, *eos, self.rho, self.p,
                                        self.inv_rho, self.p_over_rho2)
        else:
            equations.equation_of_state(self.rho, self.n_fluid, *eos, self.p, self.inv_rho,
                                        self.p_over_rho2)
        if self.n_total > self.n_fluid:
            equations.extrapolate_walls(self.pos, self.vel, self.rho, self.p, self.n_fluid,
                                        self.n_total, nl.offsets, nl.neighbours, *common,
                                        self.force, 0.0, *eos, self.inv_rho,
                                        self.p_over_rho2)
        equations.accelerations(self.pos, self.vel, self.inv_rho, self.p_over_rho2, self.n_fluid,
                                nl.offsets, nl.neighbours, self.wall_depth, self.half_width,
                                self.mass,
                                *common, self.nu, self.eta2, self.force, 0.0, self.alpha,
                                self.c0, self.morris_walls, WALL_BETA_MAX, self.correction,
                                self.moment, self.acc)
        if self.corrected:
            np.divide(1.0, self.moment[: self.n_fluid], out=self.correction[: self.n_fluid])

    def step(self, dt):
        """One kick-drift-kick step; forces use the half-step velocity."""
        n = self.n_fluid
        moved = equations.kick_drift(self.pos, self.vel, self.acc, n, dt, self.length,
                                     self.height, self.half_width, self.nlist.reference)
        if moved >= 0.5 * self.skin:
            self.update_neighbours()
        if not self.summation:
            nl = self.nlist
            equations.continuity_rate(self.pos, self.vel, n, nl.offsets, nl.neighbours,
                                      self.mass, self.kcode, self.h, self.sigma, self.support,
                                      self.length, self.height, self.drho)
            self.rho[:n] += dt * self.drho[:n]
        self.compute_forces()
        equations.kick(self.vel, self.acc, n, 0.5 * dt)

    def health(self):
        return equations.health(self.pos, self.vel, self.rho, self.n_fluid, self.rho0,
                                self.half_width, self.walls)

    def interactions(self) -> int:
        """Directed fluid-particle pairs inside the kernel support (what one force pass evaluates)."""
        nl = self.nlist
        return int(_count_inside(self.pos, self.n_fluid, nl.offsets, nl.neighbours,
                                 self.support * self.h, self.length, self.height))


@njit(cache=True)
def _count_inside(pos, n_fluid, offsets, nbrs, radius, length, height):
    count = 0
    for a in range(n_fluid):
        for k in range(offsets[a], offsets[a + 1]):
            b = nbrs[k]
            if equations.separation(pos, a, b, length, height)[2] < radius:
                count += 1
    return count
