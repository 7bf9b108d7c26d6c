"""Case set-ups. Each scene builds only what it needs.

``poiseuille``: fluid between no-slip walls at y = +-d (d = diameter / 2),
periodic in x over a segment of ``length_ratio`` diameters, at rest at t = 0
and driven by the body force F = 2 nu v0 / d^2 along x (thesis eq. 1.48).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels
from .params import ParameterError


@dataclass
class Scene:
    fluid_position: np.ndarray  # (n, 2) m
    wall_position: np.ndarray  # (n_wall, 2) m
    wall_normal_distance: np.ndarray  # (n_wall,) distance below/above the wall plane, m
    length: float  # periodic length in x, m
    height: float  # periodic length in y (walls=False) or 0, m
    half_width: float  # d, m
    dx: float  # particle spacing, m
    h: float  # smoothing length, m
    mass: float  # per particle (per unit depth), kg m-1
    particles_across: int
    particles_along: int
    wall_layers: int


def resolve_geometry(p: dict) -> dict:
    """Spacing, smoothing length and segment size from the parameters (cheap)."""
    kernel = kernels.get(p["kernel"])
    diameter = p["diameter"]
    if p["particles_across"] is not None:
        across = p["particles_across"]
    else:
        across = max(2, round(math.sqrt(p["particles"] / max(p["length_ratio"], 1e-300))))
    dx = diameter / across
    h_over_dx = p["h_over_dx"] if p["h_over_dx"] is not None else kernel.h_over_dx
    h = p["smoothing_length"] if p["smoothing_length"] is not None else h_over_dx * dx
    support = kernel.support * h
    # The periodic neighbour search takes the nearest image only: the segment must be
    # longer than twice the search radius (support plus Verlet skin).
    min_along = math.floor(2 * (support + p["neighbour_skin"] * dx) / dx) + 1
    if p["length_ratio"] == 0:
        along = min_along
    elif p["particles_across"] is not None:
        along = round(p["length_ratio"] * across)
    else:
        along = round(p["particles"] / across)
    if along < min_along:
        raise ParameterError("length_ratio", p["length_ratio"],
                             f">= {min_along / across:.3g} for this kernel and resolution "
                             f"(the segment must hold {min_along} particle spacings), "
                             "or 0 for the shortest allowed segment")
    if not p["walls"] and support + p["neighbour_skin"] * dx >= diameter / 2:
        raise ParameterError("diameter", diameter, "a width larger than twice the kernel "
                             "support when walls is false")
    layers = p["wall_layers"] if p["wall_layers"] is not None else math.ceil(support / dx)
    return dict(dx=dx, h=h, h_over_dx=h / dx, support_radius=support, particles_across=across,
                particles_along=along, segment_length=along * dx,
                wall_layers=layers if p["walls"] else 0)


def lattice_mass(kernel: kernels.Kernel, dx: float, h: float, density: float) -> float:
    """Mass that makes the kernel sum on the square lattice give exactly rho0."""
    reach = math.ceil(kernel.support * h / dx)
    offsets = np.arange(-reach, reach + 1) * dx
    gx, gy = np.meshgrid(offsets, offsets)
    total = kernel.value(np.hypot(gx, gy), h, dim=2).sum()
    return density / total


def poiseuille(p: dict) -> Scene:
    g = resolve_geometry(p)
    dx, d = g["dx"], p["diameter"] / 2
    across, along = g["particles_across"], g["particles_along"]
    length = g["segment_length"]
    fluid = _layout(p["layout"], across, along, dx, d, length, p["seed"])
    if p["jitter"] > 0:
        rng = np.random.default_rng([p["seed"], 1])
        fluid = fluid + rng.uniform(-p["jitter"] * dx, p["jitter"] * dx, fluid.shape)
        fluid[:, 0] %= length  # rows start dx/2 from the walls: jitter < dx/2 never crosses
    columns = (np.arange(along) + 0.5) * dx
    walls, normal = [], []
    for k in range(g["wall_layers"]):
        depth = (k + 0.5) * dx
        for sign in (-1.0, 1.0):
            walls.append(np.column_stack([columns, np.full(along, sign * (d + depth))]))
            normal.append(np.full(along, depth))
    wall = np.concatenate(walls) if walls else np.zeros((0, 2))
    normal_distance = np.concatenate(normal) if normal else np.zeros(0)
    mean_spacing = math.sqrt(length * 2 * d / len(fluid))
    mass = lattice_mass(kernels.get(p["kernel"]), mean_spacing, g["h"], p["density"])
    return Scene(fluid, wall, normal_distance, length, 0.0 if p["walls"] else 2 * d, d, dx,
                 g["h"], mass, across, along, g["wall_layers"])


def _layout(name, across, along, dx, d, length, seed):
    """Fluid positions (n, 2); lattice is isotropic, the others are the thesis's."""
    if name == "lattice":
        x = (np.arange(along) + 0.5) * dx
        y = -d + (np.arange(across) + 0.5) * dx
    elif name == "box_symmetric":
        # thesis particledistri = 1: n x n points, equal gaps to both walls (anisotropic)
        n = round(math.sqrt(across * along))
        x = length / n * (np.arange(n) + 0.5)
        y = -d + 2 * d / (n + 1) * np.arange(1, n + 1)
    elif name == "box_nonsymmetric":
        # thesis particledistri = 0: n x n points offset by a wall gap a = 0.02 D at one side
        n = round(math.sqrt(across * along))
        gap = 0.02 * 2 * d
        x = gap / 2 + (length - gap) / n * np.arange(n)
        y = -d + gap / 2 + (2 * d - gap) / n * np.arange(1, n + 1) - 0.5 * (2 * d - gap) / n
    elif name == "random":
        rng = np.random.default_rng(seed)
        n = across * along
        return np.column_stack([rng.uniform(0, length, n),
                                rng.uniform(-d + 0.5 * dx, d - 0.5 * dx, n)])
    else:
        raise ParameterError("layout", name, "a known layout")
    gx, gy = np.meshgrid(x, y, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()])


SCENES = {"poiseuille": poiseuille}


def build(p: dict) -> Scene:
    return SCENES[p["scene"]](p)
