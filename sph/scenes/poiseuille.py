"""Scene ``poiseuille``: start-up plane Poiseuille flow (the thesis's planar model).

Fluid between no-slip walls at y = +-d (d = diameter / 2), periodic in x over a
segment of ``length_ratio`` diameters, at rest at t = 0 and driven by the body
force F = 2 nu v0 / d^2 along x (thesis eq. 1.48). Exact solution: the Fourier
series of sph.analytic.poiseuille (thesis eq. 1.47, corrected). With
``walls: false`` the box is periodic in y too and the exact solution is u = F t.
"""
from __future__ import annotations

import numpy as np

from . import Scene, channel

EXACT_SOURCE = "Morris, Fox & Zhu 1997 eq. 23 (thesis eq. 1.47 with its (2n+1)^3 restored)"
PARALLEL_FLOW = True  # the flow is parallel to the walls: a lattice stays one, its rows sliding
VISCOUS_DECAY = np.pi**2  # slowest decay rate x D^2/nu (sph.viscous)
IGNORED: dict = {}  # it uses every parameter (the wall ones only with walls, sph.scenes.geometry)


def body_force(p: dict) -> float:
    d = p["diameter"] / 2
    return p["body_force"] if p["body_force"] is not None else 2 * p["viscosity"] * p["v0"] / d**2


def reference_speed(p: dict) -> float:
    """Steady centre-line velocity of the force actually applied (v0 unless overridden)."""
    d, force = p["diameter"] / 2, body_force(p)
    return abs(force) * d * d / (2 * p["viscosity"]) if force != 0 else p["v0"]


def geometry(p: dict) -> dict:
    g = channel.geometry(p)
    g.update(body_force=(body_force(p), 0.0), reference_speed=reference_speed(p))
    return g


def build(p: dict) -> Scene:
    from ..analytic import poiseuille_velocity

    g = geometry(p)
    d, nu, force = p["diameter"] / 2, p["viscosity"], g["body_force"][0]
    arrays = channel.assemble(p, g, channel.walls(p, g))
    if p["walls"]:
        def exact(pos, t):
            u = np.zeros_like(pos)
            u[:, 0] = poiseuille_velocity(pos[:, 1], t, d, nu, force)
            return u
        source, escaped = EXACT_SOURCE, channel.escaped(d)
    else:
        def exact(pos, t):
            u = np.zeros_like(pos)
            u[:, 0] = force * t
            return u
        source, escaped = "uniform acceleration of a periodic box: u = F t", None
    return Scene("poiseuille", g["periods"], **arrays, body_force=g["body_force"],
                 reference_speed=g["reference_speed"], exact_velocity=exact,
                 exact_source=source, profile=channel.profile(p, g), escaped=escaped,
                 sizes=channel.sizes(g))
