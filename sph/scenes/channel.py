"""Planar channel geometry shared by the poiseuille and couette scenes: fluid between
plane walls at y = -d and y = +d, periodic in x over a segment of length_ratio
diameters. Not a scene itself."""
from __future__ import annotations

import math

import numpy as np

from ..params import ParameterError
from . import Profile, layout


def geometry(p: dict) -> dict:
    g = layout.spacing(p, p["diameter"])
    along = layout.periodic_cells(p, g)
    walls = p["walls"]
    if not walls and layout.search_radius(p, g) >= p["diameter"] / 2:
        raise ParameterError("diameter", p["diameter"], "a width larger than twice the kernel "
                             "support when walls is false")
    if walls:
        layout.check_resolution(p, g)
    layers = layout.wall_layers(p, g) if walls else 0
    g.update(dim=2, particles_along=along, segment_length=along * g["dx"], wall_layers=layers,
             fluid_particles=g["particles_across"] * along, wall_particles=2 * layers * along,
             periods=(along * g["dx"], 0.0 if walls else p["diameter"]))
    g["neighbours_estimate"] = layout.neighbours_estimate(g, 2)
    return g


def fluid(p: dict, g: dict) -> tuple[np.ndarray, np.ndarray]:
    """Fluid positions (n, 2) and volumes (n,) per unit depth."""
    d, dx = p["diameter"] / 2, g["dx"]
    across, along, length = g["particles_across"], g["particles_along"], g["segment_length"]
    position = _layout(p["layout"], across, along, dx, d, length, p["seed"])
    position = layout.wrap(layout.jitter(p, position, dx), (length, 0.0))
    # rows start dx/2 from the walls, so a jitter below dx/2 never crosses one
    volume = np.full(len(position), length * 2 * d / len(position))
    return position, volume


def walls(p: dict, g: dict, top_velocity=(0.0, 0.0), bottom_velocity=(0.0, 0.0)) -> dict:
    """Wall particles in g['wall_layers'] rows behind each wall, on the fluid's columns."""
    d, dx, along = p["diameter"] / 2, g["dx"], g["particles_along"]
    if g["wall_layers"] == 0:
        return layout.no_wall(2)
    columns = (np.arange(along) + 0.5) * dx
    position, normal, distance, velocity = [], [], [], []
    for k in range(g["wall_layers"]):
        depth = (k + 0.5) * dx
        for sign, surface in ((-1.0, bottom_velocity), (1.0, top_velocity)):
            position.append(np.column_stack([columns, np.full(along, sign * (d + depth))]))
            normal.append(np.tile([0.0, sign], (along, 1)))
            distance.append(np.full(along, depth))
            velocity.append(np.tile(surface, (along, 1)))
    position = np.concatenate(position)
    return dict(wall_position=position, wall_normal=np.concatenate(normal),
                wall_distance=np.concatenate(distance), wall_velocity=np.concatenate(velocity),
                wall_volume=np.full(len(position), dx * dx))


def profile(p: dict, g: dict) -> Profile:
    d = p["diameter"] / 2
    bins = p["profile_bins"] or g["particles_across"]
    return Profile("y", "profile bin centre across the channel", lambda pos: pos[:, 1],
                   np.linspace(-d, d, bins + 1))


def escaped(d: float):
    return lambda pos: np.abs(pos[:, 1]) > d


def assemble(p: dict, g: dict, wall: dict) -> dict:
    """Fluid and wall arrays with masses: the common part of a channel Scene."""
    position, volume = fluid(p, g)
    mean_spacing = math.sqrt(volume[0])
    fluid_mass = layout.masses(p, volume, mean_spacing, g["h"], 2)
    wall.pop("wall_mass", None)
    wall_volume = wall.pop("wall_volume", np.zeros(0))
    wall_mass = layout.masses(p, wall_volume, g["dx"], g["h"], 2)
    return dict(fluid_position=position, fluid_mass=fluid_mass, wall_mass=wall_mass, **wall)


def sizes(g: dict) -> dict:
    return {key: g[key] for key in ("dx", "h", "support_radius", "particles_across",
                                    "particles_along", "segment_length", "wall_layers")}


def _layout(name, across, along, dx, d, length, seed):
    """Fluid positions (n, 2); lattice is isotropic, the others are the thesis's."""
    if name == "lattice":
        return layout.lattice((along, across), dx, (0.0, -d))
    if name == "box_symmetric":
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
