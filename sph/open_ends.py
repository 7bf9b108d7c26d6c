"""Open ends along x: an inlet and an outlet buffer whose particles are created and removed.

Buffer zones as in Tafuni, Domínguez, Vacondio & Crespo 2018 (CMAME 342, 604): fluid
particles in a layer ``depth`` deep upstream of the inlet plane x_in and downstream of the
outlet plane x_out take part in every sum of the loops like any fluid particle; what the
ends prescribe replaces their state:

* a velocity inlet (``plug`` or ``profile``): the inlet buffer moves at the inflow
  velocity u_in(y), and so do the walls beside it (sph.scenes.open_flow); its pressure is
  the fluid's next to the inlet (zero normal gradient), per bin across the duct as in
  Tafuni et al.'s per-particle extrapolation (one value for the whole section was a
  push along the axis and a brake at the walls next to the plane, where the entering
  plug's pressure varies across: measured, channel Re 10, 20 across, development length
  -8.7 -> -7.7 % of Durst et al.'s);
* a pressure end (the ``pressure`` inlet, and every outlet): the buffer holds its pressure
  (the density of that pressure), and its velocity is the fluid's next to the plane (zero
  normal gradient, per bin across the duct);
* an inlet-buffer particle that crosses x_in becomes fluid and leaves a new buffer particle
  ``depth`` upstream of it (same transverse position, mass and inflow state): particles are
  created; a particle that leaves the buffers' outer ends is removed.

The depth must hold the kernel support twice over: the fluid next to a plane sees buffer
particles up to one support radius deep, and their own density and pressure need a full
support behind them. The core loops know none of this: the system calls ``impose_pressure``
after each density pass, ``hold_shift`` before a particle shift, and the solver calls
``exchange`` after each step (sph.solver). The fluid count changes, so the system's arrays
are renumbered (System.renumber_fluid) whenever a particle is created or removed; the count
may not exceed ``capacity`` (sph.budget counts the memory at capacity): a run that would is
stopped as diverged, naming the count, since inflow outrunning outflow is not a steady pipe.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import equations

FLUID, INLET, OUTLET = 0, 1, 2
KIND_NAMES = {FLUID: "fluid", INLET: "inlet buffer", OUTLET: "outlet buffer"}
#: buffer depth / kernel support radius that the ends need (see the module docstring)
MINIMUM_DEPTH = 2.0
#: the fluid slab next to a plane whose state the zero-gradient ends copy, / support radius
SLAB = 1.0
#: how far past a plane a creation or removal may wait, / support radius (exchange)
LAG = 0.5


def densities(pressure, rho0, c0, gamma, tait):
    """equations.density_from_pressure over an array."""
    return equations.densities_from_pressures(np.ascontiguousarray(pressure, dtype=float),
                                              rho0, c0, gamma, bool(tait))


@dataclass
class OpenEnds:
    x_in: float  # inlet plane, m
    x_out: float  # outlet plane, m
    depth: float  # buffer depth, m
    inlet: str  # "pressure", "plug" or "profile"
    inflow: Callable[[np.ndarray], np.ndarray] | None  # velocity inlet: positions -> u_x
    p_in: float  # pressure inlet: Pa (gauge)
    p_out: float  # outlet pressure, Pa
    slab: float  # thickness of the fluid slab next to a plane, m
    lag: float  # how far past a plane a creation or removal may wait, m (see exchange)
    transverse: Callable[[np.ndarray], np.ndarray]  # positions -> coordinate across the duct
    edges: np.ndarray  # bins across the duct for the zero-gradient copies
    capacity: int  # the most fluid particles (buffers included) the run may hold
    section_size: int  # particles per layer across the duct (the initial order is by layer)
    area: float  # of the cross-section, m^2 (per unit depth in 2D, m)
    kind: np.ndarray = field(default=None)  # (n_fluid,) FLUID, INLET or OUTLET
    created: int = 0
    removed: int = 0
    created_mass: float = 0.0
    removed_mass: float = 0.0
    initial_mass: float = 0.0
    exchanges: int = 0  # steps at which particles were created or removed

    def classify(self, x: np.ndarray) -> np.ndarray:
        return np.where(x < self.x_in, INLET, np.where(x > self.x_out, OUTLET, FLUID))

    def start(self, system) -> None:
        """Kinds of the initial particles; every layer across the duct gets the masses of the
        middle layer (whose kernel sum is complete: at the buffers' outer ends it is not,
        and consistent masses there would be too heavy), scaled by the initial density / rho0
        (a particle of the inlet's pressure is denser: at the lattice spacing its kernel sum
        is that density, and the particles created behind it copy its mass)."""
        n = system.n_fluid
        self.kind = self.classify(system.pos[:n, 0]).astype(np.int8)
        self.pending = np.zeros(n, dtype=bool)  # entered the fluid, its new particle to come
        self.returned = np.zeros(n, dtype=bool)  # back in the inlet buffer from the fluid
        self._held = {}  # kind -> (mask, densities) of the last force pass
        self._wall_x = system.pos[n:, 0].copy()
        if system.wall_acceleration is None:  # it carries the pressure gradient's part
            system.wall_acceleration = np.zeros_like(system.wall_velocity)
        low, high = self.x_in - self.depth, self.x_out + self.depth
        self._gradient_edges = np.linspace(low, high, max(3, int(round((high - low) / self.slab))) + 1)
        layers = n // self.section_size
        middle = system.mass[: layers * self.section_size].reshape(layers, -1)[layers // 2]
        system.mass[:n] = np.tile(middle, layers) * system.rho[:n] / system.rho0
        self.initial_mass = float(system.mass[:n].sum())
        self.impose_velocity(system)

    # --- called by the system ---
    def impose_pressure(self, system) -> None:
        """Buffer densities of their pressures, then their state. A buffer's pressure
        continues the fluid's linearly across the plane, p(x) = p_plane + g (x - x_plane),
        g fitted over the fluid slab next to it: held constant, the buffer would be a kink
        in which the pressure gradient of the fluid beside it is one-sided (measured: 10
        across, the fluid's drop 8 % short of dp). p_plane is the prescribed pressure at a
        pressure end, the fitted one at a velocity inlet (zero normal gradient of the
        pressure's deviation from linear; per transverse bin, with the slope of the whole
        section)."""
        n = system.n_fluid
        x, rho = system.pos[:n, 0], system.rho[:n]
        for kind, plane, side, prescribed in (
                (INLET, self.x_in, +1, self.p_in if self.inlet == "pressure" else None),
                (OUTLET, self.x_out, -1, self.p_out)):
            mask = self.kind == kind
            if not mask.any():
                continue
            intercept, slope = self._pressure_fit(system.p[:n], x, plane, side)
            if prescribed is None:  # per transverse bin, the fluid's p - g (x - plane) near it
                at_plane = self._copied(system.p[:n] - slope * (x - plane), system.pos[:n],
                                        plane, mask, side, depth=2 * self.slab)
            else:
                at_plane = prescribed
            pressure = at_plane + slope * (x[mask] - plane)
            rho[mask] = densities(pressure, system.rho0, system.c0, system.gamma, system.tait)
            self._held[kind] = (mask, rho[mask].copy())
        equations.equation_of_state(system.particles(), system.eos())
        self._wall_gradient(system)

    def restore_pressure(self, system) -> None:
        """The buffers' densities of the last force pass (a step's continuity update moves
        them after it), and their state."""
        n = system.n_fluid
        for mask, rho in self._held.values():
            if len(mask) == n:
                system.rho[:n][mask] = rho
        equations.equation_of_state(system.particles(), system.eos())

    def _wall_gradient(self, system) -> None:
        """The walls' momentum balance sees the pressure gradient: nu lap u = a_w - F + grad
        p / rho at a no-slip wall, which the wall model's source F - a_w takes as a_w =
        (dp/dx) / rho0 along x (the driving of a pressure-driven duct is its pressure
        gradient; with F alone the model would extrapolate as if undriven: measured, the
        open pipe 8 across ran 10 % above the Hagen-Poiseuille flow rate). dp/dx: central
        differences of the mean pressure in slabs one support thick, at each wall particle."""
        n = system.n_fluid
        edges = self._gradient_edges
        bins = len(edges) - 1
        x = system.pos[:n, 0]
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        count = np.bincount(which, minlength=bins)
        mean = np.bincount(which, system.p[:n], minlength=bins) / np.maximum(count, 1)
        centres = 0.5 * (edges[1:] + edges[:-1])
        filled = count > 0
        slope = np.gradient(mean[filled], centres[filled])
        system.wall_acceleration[:, 0] = np.interp(self._wall_x, centres[filled], slope) / system.rho0

    def _pressure_fit(self, pressure, x, plane, side) -> tuple[float, float]:
        """Least-squares line p = a + g (x - plane) over the fluid within two slabs of the
        plane (a, g); (the mean, 0) where the slab holds too few particles."""
        distance = side * (x - plane)
        near = (self.kind == FLUID) & (distance >= 0) & (distance <= 2 * self.slab)
        if near.sum() < 3:
            return (float(pressure[near].mean()) if near.any() else 0.0), 0.0
        offset, values = x[near] - plane, pressure[near]
        mean_x, mean_p = offset.mean(), values.mean()
        spread = np.mean((offset - mean_x) ** 2)
        slope = float(np.mean((offset - mean_x) * (values - mean_p)) / spread) if spread > 0 else 0.0
        return float(mean_p - slope * mean_x), slope

    def free(self) -> np.ndarray:
        """Indices of the fluid rows whose state the ends do not set (not in a buffer)."""
        return np.flatnonzero(self.kind == FLUID)

    def hold_shift(self, shift_velocity, shift_du, shift_drho) -> None:
        """Buffer particles are not shifted: their state is the ends' (a truncated support
        at a buffer's outer end would shift them outwards, leaving voids)."""
        held = self.kind != FLUID
        shift_velocity[held] = 0.0
        shift_du[held] = 0.0
        shift_drho[held] = 0.0

    # --- called by the solver after each step ---
    def impose_velocity(self, system) -> None:
        """Inflow velocity in a velocity inlet (steady: no acceleration); zero-gradient
        velocity and acceleration at pressure ends. The acceleration matters: the next
        step's forces see each particle's predicted velocity v + dt a, and a buffer held at
        v would lag the fluid beside it by dt a, a divergence at the plane (measured, 10
        across, starting from rest: the fluid's pressure 2.4 % of dp below its line next to
        the inlet and above it next to the outlet, its speed 4 % slow at mid-length)."""
        n = system.n_fluid
        pos, vel, acc = system.pos[:n], system.vel[:n], system.acc[:n]
        for mask, plane, side, prescribed in (
                (self.kind == INLET, self.x_in, +1, self.inlet != "pressure"),
                (self.kind == OUTLET, self.x_out, -1, False)):
            if not mask.any():
                continue
            if prescribed:
                value = np.zeros((int(mask.sum()), vel.shape[1]))
                value[:, 0] = self.inflow(pos[mask])
                rate = 0.0
            else:
                both = self._copied(np.concatenate([vel, acc], axis=1), pos, plane, mask, side)
                value, rate = np.split(both, 2, axis=1)
            vel[mask] = value
            system.vforce[:n][mask] = value
            acc[mask] = rate  # the next kick and drift carry them with the fluid beside them

    def exchange(self, system) -> str:
        """After a step: the buffers' velocity and density (the step's continuity update
        moved them), kinds from positions; then, when due, new inlet-buffer particles behind
        those that entered the fluid and removal of those beyond the buffers' outer ends.
        Due: a particle that entered is ``lag`` past the inlet, or one is ``lag`` beyond an
        outer end. Both can wait: a new particle is put ``depth`` behind its source, where
        a row of the inlet buffer moving as one would have it, and the buffers' parts more
        than a support from the planes act on no fluid particle (their densities and
        velocities are the ends', not their neighbours'); each exchange renumbers the
        particles and rebuilds the neighbour list (lag 0: 3x the rebuilds of the periodic
        channel). Returns a problem ('' if none): the capacity exceeded."""
        self.impose_velocity(system)
        self.restore_pressure(system)
        n = system.n_fluid
        x = system.pos[:n, 0]
        kind = self.classify(x).astype(np.int8)
        # a fluid particle back in the inlet buffer: its new particle is there already, so
        # it goes (measured: kept, near-wall particles pushed back across the plane added
        # two particles to a buffer of 80 within 0.1 s, and the buffer's rows clumped)
        self.returned |= (self.kind == FLUID) & (kind == INLET) & ~self.pending
        self.pending |= (self.kind == INLET) & (kind != INLET)
        self.pending &= kind != INLET  # back before its new particle came: none comes
        self.kind = kind
        low, high = self.x_in - self.depth, self.x_out + self.depth
        due = ((self.pending & (x > self.x_in + self.lag)).any() or self.returned.any()
               or (x > high + self.lag).any() or (x < low - self.lag).any())
        if not due:
            return ""
        entered = np.flatnonzero(self.pending)
        gone = (x < low) | (x > high) | self.returned
        kept = np.flatnonzero(~gone)
        index = np.concatenate([kept, entered])
        self.removed += int(gone.sum())
        self.removed_mass += float(system.mass[:n][gone].sum())
        self.created += int(entered.size)
        self.created_mass += float(system.mass[:n][entered].sum())
        self.exchanges += 1
        system.renumber_fluid(index)
        new = slice(len(kept), len(index))
        system.pos[new, 0] -= self.depth
        self.kind = np.concatenate([kind[kept], np.full(entered.size, INLET, np.int8)])
        self.pending = np.zeros(system.n_fluid, dtype=bool)
        self.returned = np.zeros(system.n_fluid, dtype=bool)
        self._held = {}
        self.impose_velocity(system)
        self.impose_pressure(system)
        if system.n_fluid > self.capacity:
            return (f"fluid particle count {system.n_fluid} > capacity {self.capacity} "
                    "(inflow outran outflow)")
        return ""

    # --- measurement ---
    def record(self, system) -> dict:
        n = system.n_fluid
        mass = float(system.mass[:n].sum())
        expected = self.initial_mass + self.created_mass - self.removed_mass
        return dict(particles_in_domain=n, particles_fluid=int((self.kind == FLUID).sum()),
                    particles_inlet=int((self.kind == INLET).sum()),
                    particles_outlet=int((self.kind == OUTLET).sum()),
                    particles_created=self.created, particles_removed=self.removed,
                    mass_in_domain=mass, mass_balance_error=(mass - expected) / self.initial_mass)

    def _transverse_bins(self, pos) -> tuple[int, np.ndarray]:
        """The number of bins across the duct and each particle's bin."""
        bins = len(self.edges) - 1
        where = np.searchsorted(self.edges, self.transverse(pos), side="right") - 1
        return bins, np.clip(where, 0, bins - 1)

    def _copied(self, values, pos, plane, mask, side, depth=None) -> np.ndarray:
        """Per transverse bin, the mean of ``values`` ((n,) or (n, k)) over the fluid within
        ``depth`` (default: one slab) of ``plane`` (downstream of it for side +1, upstream
        for -1), at the masked particles."""
        x = pos[:, 0]
        depth = self.slab if depth is None else depth
        slab = (self.kind == FLUID) & (side * (x - plane) >= 0) & (side * (x - plane) <= depth)
        bins, where = self._transverse_bins(pos)
        columns = values.reshape(len(values), -1)
        count = np.bincount(where[slab], minlength=bins)
        mean = np.zeros((bins, columns.shape[1]))
        for c in range(columns.shape[1]):
            total = np.bincount(where[slab], columns[slab, c], minlength=bins)
            mean[:, c] = np.divide(total, count, out=np.zeros(bins), where=count > 0)
        if (count == 0).any():  # a bin without fluid next to the plane: the slab's mean
            mean[count == 0] = columns[slab].mean(axis=0) if slab.any() else 0.0
        return mean[where[mask]].reshape((-1,) + values.shape[1:])
