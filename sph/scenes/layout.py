"""Building blocks the scenes share: spacing and smoothing length, periodic segment
length, particle masses, lattices and seeded disorder."""
from __future__ import annotations

import math

import numpy as np

from .. import kernels, scheme
from ..params import ParameterError


def spacing(p: dict, extent: float, cells: float | None = None, dim: int = 2) -> dict:
    """Particle spacing dx = extent / particles across, smoothing length and support.

    ``cells`` is the number of spacings along the periodic axis per unit of
    ``particles`` (the thesis counts particles in a segment of length_ratio diameters).
    """
    kernel = kernels.get(p["kernel"])
    if p["particles_across"] is not None:
        across = p["particles_across"]
    else:
        across = max(2, round(math.sqrt(p["particles"] / max(cells or p["length_ratio"], 1e-300))))
    dx = extent / across
    h_over_dx = scheme.h_over_dx(p, dim)
    h = p["smoothing_length"] if p["smoothing_length"] is not None else h_over_dx * dx
    # candidates grow as (1 + skin / support)^dim: a thinner skin in 3D (pipe at 20 across,
    # one thread: 11.2 s with 0.5 dx, 9.4 s with 0.25 dx; same errors, one rebuild)
    skin = p["neighbour_skin"] if p["neighbour_skin"] is not None else (0.5 if dim < 3 else 0.25)
    return dict(dx=dx, h=h, h_over_dx=h / dx, support_radius=kernel.support * h,
                particles_across=across, neighbour_skin=skin)


def search_radius(p: dict, g: dict) -> float:
    return g["support_radius"] + g["neighbour_skin"] * g["dx"]


def periodic_cells(p: dict, g: dict, per_layer: int = 1) -> int:
    """Spacings along the periodic axis: length_ratio diameters, or the fewest the
    nearest-image neighbour search allows (more than twice the search radius)."""
    across, dx = g["particles_across"], g["dx"]
    shortest = math.floor(2 * search_radius(p, g) / dx) + 1
    if p["length_ratio"] == 0:
        return shortest
    if p["particles_across"] is not None:
        along = round(p["length_ratio"] * across)
    else:
        along = round(p["particles"] / (across * per_layer))
    if along < shortest:
        raise ParameterError("length_ratio", p["length_ratio"],
                             f">= {shortest / across:.3g} for this kernel and resolution "
                             f"(the segment must hold {shortest} particle spacings), "
                             "or 0 for the shortest allowed segment")
    return along


def check_resolution(p: dict, g: dict) -> None:
    """Refuse a walled scene whose fluid, across D, is narrower than the kernel support:
    every fluid particle's kernel would reach through the fluid to the far wall, and a
    profile across it is not resolved (a pipe 2 across ran 21 particles to 43 % error)."""
    radius, dx, across = g["support_radius"], g["dx"], g["particles_across"]
    if across * dx >= radius * (1 - 1e-9):
        return
    support = radius / g["h"]
    if p["smoothing_length"] is not None:
        raise ParameterError("smoothing_length", p["smoothing_length"],
                             f"<= {p['diameter'] / support:.4g} m (diameter / {support:g}): "
                             f"the fluid, {p['diameter']:g} m across, must be at least as wide "
                             f"as the support of kernel {p['kernel']} ({radius:.3g} m)")
    minimum = math.ceil(radius / dx * (1 - 1e-9))
    name = "particles_across" if p["particles_across"] is not None else "particles"
    raise ParameterError(name, p[name], f"a resolution of at least {minimum} particles "
                         f"across D (this gives {across}), or a smaller h_over_dx: the "
                         f"fluid must be at least as wide as the kernel support, "
                         f"{radius / dx:.3g} spacings for kernel {p['kernel']} at h = "
                         f"{g['h_over_dx']:.3g} dx")


def wall_layers(p: dict, g: dict) -> int:
    """Layers of wall particles: enough to cover the kernel support, ceil(support / dx)."""
    if p["wall_layers"] is not None:
        return p["wall_layers"]
    return math.ceil(g["support_radius"] / g["dx"] - 1e-9)


def lattice_mass(kernel_name: str, dx: float, h: float, density: float, dim: int) -> float:
    """Mass that makes the kernel sum on the square (cubic) lattice give exactly rho0."""
    kernel = kernels.get(kernel_name)
    reach = math.ceil(kernel.support * h / dx)
    offsets = np.arange(-reach, reach + 1) * dx
    grids = np.meshgrid(*([offsets] * dim))
    radius = np.sqrt(sum(g * g for g in grids))
    return density / kernel.value(radius, h, dim=dim).sum()


def masses(p: dict, volumes: np.ndarray, dx: float, h: float, dim: int) -> np.ndarray:
    """Particle masses proportional to their volumes, normalised so that a lattice of
    spacing ``dx`` sums to rho0 exactly (the lattice quadrature error removed)."""
    unit = lattice_mass(p["kernel"], dx, h, p["density"], dim)
    return unit * np.asarray(volumes, dtype=float) / dx**dim


def lattice(counts, dx, origin) -> np.ndarray:
    """Cell-centred lattice of counts[k] points along axis k from origin[k]."""
    axes = [origin[k] + (np.arange(n) + 0.5) * dx for k, n in enumerate(counts)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.column_stack([g.ravel() for g in grids])


def jitter(p: dict, position: np.ndarray, dx: float) -> np.ndarray:
    """Seeded uniform displacement of up to +-jitter dx along every axis."""
    if p["jitter"] <= 0:
        return position
    rng = np.random.default_rng([p["seed"], 1])
    return position + rng.uniform(-p["jitter"] * dx, p["jitter"] * dx, position.shape)


def wrap(position: np.ndarray, periods) -> np.ndarray:
    for k, period in enumerate(periods):
        if period > 0:
            position[:, k] %= period
    return position


def no_wall(dim: int) -> dict:
    return dict(wall_position=np.zeros((0, dim)), wall_mass=np.zeros(0),
                wall_normal=np.zeros((0, dim)), wall_distance=np.zeros(0),
                wall_velocity=np.zeros((0, dim)))


def neighbours_estimate(g: dict, dim: int) -> float:
    """Neighbours inside the support of a particle on a lattice."""
    ratio = g["support_radius"] / g["dx"]
    return math.pi * ratio**2 if dim == 2 else 4.0 / 3.0 * math.pi * ratio**3
