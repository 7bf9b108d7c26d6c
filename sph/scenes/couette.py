"""Scene ``couette``: start-up plane Couette flow.

Fluid at rest between a wall at y = -d at rest and a wall at y = +d that moves at
v0 along x from t = 0 (d = diameter / 2), periodic in x, no body force. Exact
solution: the series of Morris, Fox & Zhu 1997 (eq. 22), sph.analytic.couette.
"""
from __future__ import annotations

import numpy as np

from ..params import ParameterError
from . import Scene, channel

EXACT_SOURCE = "Morris, Fox & Zhu 1997 eq. 22 (start-up Couette flow)"
PARALLEL_FLOW = True  # the flow is parallel to the walls: a lattice stays one, its rows sliding
VISCOUS_DECAY = np.pi**2  # slowest decay rate x D^2/nu (sph.viscous)
IGNORED = {"forcing": "it has no body force: the moving wall drives it"}  # sph.scenes.geometry


def geometry(p: dict) -> dict:
    if not p["walls"]:
        raise ParameterError("walls", False, "true for scene couette (the moving wall drives it)")
    if p["body_force"] not in (None, 0.0):
        raise ParameterError("body_force", p["body_force"], "null or 0 for scene couette "
                             "(driven by the moving wall alone)")
    g = channel.geometry(p)
    g.update(body_force=(0.0, 0.0), reference_speed=p["v0"])
    return g


def build(p: dict) -> Scene:
    from ..analytic import couette as exact_solution

    g = geometry(p)
    d, nu, speed = p["diameter"] / 2, p["viscosity"], p["v0"]
    arrays = channel.assemble(p, g, channel.walls(p, g, top_velocity=(speed, 0.0)))

    def exact(pos, t):
        u = np.zeros_like(pos)
        u[:, 0] = exact_solution.velocity(pos[:, 1], t, d, nu, speed)
        return u

    return Scene("couette", g["periods"], **arrays, body_force=g["body_force"],
                 reference_speed=speed, exact_velocity=exact, exact_source=EXACT_SOURCE,
                 profile=channel.profile(p, g), escaped=channel.escaped(d),
                 sizes=channel.sizes(g))
