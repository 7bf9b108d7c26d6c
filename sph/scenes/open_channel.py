"""Scene ``open_channel``: a planar channel (walls at y = +-D/2) with an inlet and an
outlet (sph.scenes.open_flow, sph.open_ends). Hagen-Poiseuille per unit depth:
Q = 2 d^3 dp / (3 mu L), d = D/2; development length: Durst et al. 2005's channel
correlation, L_e / H = [0.631^1.6 + (0.0442 Re)^1.6]^(1/1.6), H = D the channel's width and
Re = U H / nu (the width, as for their pipe's diameter: their creeping-flow limit 0.631 H
is the channel's)."""
from __future__ import annotations

import numpy as np

from . import Scene, layout, open_flow
from .open_flow import IGNORED, LAYOUTS, OPEN_ENDS, parallel_flow  # noqa: F401 (declared)

VISCOUS_DECAY = np.pi**2  # slowest decay rate x D^2/nu (sph.viscous)


def _start_up(s, t, d, nu, force):
    from ..analytic import poiseuille_velocity
    return poiseuille_velocity(s, t, d, nu, force)


def _section(p, g):
    d, dx, across = p["diameter"] / 2, g["dx"], g["particles_across"]
    y = -d + (np.arange(across) + 0.5) * dx
    return y[:, None], np.full(across, dx)


def _wall_section(p, g):
    d, dx = p["diameter"] / 2, g["dx"]
    depth = (np.arange(g["wall_layers"]) + 0.5) * dx
    y = np.concatenate([-(d + depth), d + depth])
    return dict(points=y[:, None], normals=np.sign(y)[:, None],
                distances=np.concatenate([depth, depth]), curvature=np.zeros(len(y)),
                volume=dx * dx)


DUCT = open_flow.Duct("channel", 2, drop_factor=2.0, mean_factor=2.0 / 3.0,
                      durst=(0.631, 0.0442), area=lambda d: 2 * d,
                      section=_section, wall_section=_wall_section, start_up=_start_up,
                      start_up_source="start-up plane Poiseuille flow (Morris, Fox & Zhu 1997 "
                      "eq. 23)")


def geometry(p: dict) -> dict:
    g = layout.spacing(p, p["diameter"])
    across = g["particles_across"]
    return open_flow.geometry(p, DUCT, g, across, 2 * layout.wall_layers(p, g))


def build(p: dict) -> Scene:
    return open_flow.build(p, DUCT, geometry(p))
