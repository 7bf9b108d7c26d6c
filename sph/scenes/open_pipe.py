"""Scene ``open_pipe``: a circular pipe along x, in 3D, with an inlet and an outlet
(sph.scenes.open_flow, sph.open_ends), its cross-section the rings of scene ``pipe``.
Hagen-Poiseuille: Q = pi R^4 dp / (8 mu L); development length: Durst et al. 2005,
L_e / D = [0.619^1.6 + (0.0567 Re)^1.6]^(1/1.6), Re = U D / nu."""
from __future__ import annotations

import numpy as np

from . import Scene, layout, open_flow, pipe
from .open_flow import IGNORED, LAYOUTS, OPEN_ENDS, parallel_flow  # noqa: F401 (declared)

VISCOUS_DECAY = pipe.VISCOUS_DECAY


def _start_up(s, t, radius, nu, force):
    from ..analytic import pipe as exact_solution
    return exact_solution.velocity(s, t, radius, nu, force)


def _rings(radii, dx, inner_edge):
    """Points of one layer of rings and the areas they carry (pipe._rings, one layer)."""
    position, volume = pipe._rings(radii, dx, 1, inner_edge)
    return position[:, 1:], volume / dx


def _section(p, g):
    return _rings(pipe.ring_radii(g["particles_across"], g["dx"]), g["dx"], 0.0)


def _wall_section(p, g):
    radius, dx = p["diameter"] / 2, g["dx"]
    points, area = _rings(radius + (np.arange(g["wall_layers"]) + 0.5) * dx, dx, radius)
    r = np.hypot(points[:, 0], points[:, 1])
    return dict(points=points, normals=points / r[:, None], distances=r - radius,
                curvature=np.full(len(r), 1 / radius), volume=area * dx)


DUCT = open_flow.Duct("pipe", 3, drop_factor=4.0, mean_factor=0.5, durst=(0.619, 0.0567), area=lambda r: np.pi * r * r, section=_section,
                      wall_section=_wall_section, start_up=_start_up,
                      start_up_source=pipe.EXACT_SOURCE)


def geometry(p: dict) -> dict:
    g = layout.spacing(p, p["diameter"], dim=3)
    dx, radius = g["dx"], p["diameter"] / 2
    per_layer = int(pipe.ring_counts(pipe.ring_radii(g["particles_across"], dx), dx).sum())
    walls = int(pipe.ring_counts(radius + (np.arange(layout.wall_layers(p, g)) + 0.5) * dx,
                                 dx).sum())
    return open_flow.geometry(p, DUCT, g, per_layer, walls)


def build(p: dict) -> Scene:
    return open_flow.build(p, DUCT, geometry(p))
