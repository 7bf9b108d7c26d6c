"""Scene ``couette``: start-up plane Couette flow.

Fluid at rest between a wall at y = -d at rest and a wall at y = +d that moves at
v0 along x from t = 0 (d = diameter / 2), periodic in x, no body force. Exact
solution: the series of Morris, Fox & Zhu 1997 (eq. 22), sph.analytic.couette.

With ``womersley`` the wall speed pulsates, v0 w(t) (sph.scenes.pulsation): Stokes' second
problem in a finite gap, from rest (sph.analytic.oscillating_couette); the flux, the
centre-line velocity and the mean of the two walls' shear stresses are measured.
"""
from __future__ import annotations

import numpy as np

from ..params import ParameterError
from . import Scene, channel, pulsation

EXACT_SOURCE = "Morris, Fox & Zhu 1997 eq. 22 (start-up Couette flow)"
PARALLEL_FLOW = True  # the flow is parallel to the walls: a lattice stays one, its rows sliding
PULSATILE_SOURCE = ("Stokes 1851, oscillating wall in a finite gap from rest "
                    "(sph.analytic.oscillating_couette)")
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
    shape = pulsation.pulse(p)
    if shape is not None:  # the largest wall speed
        g.update(pulsation.driven_geometry(p, g["body_force"], p["v0"] * shape.peak),
                 accelerating_walls=True)
    return g


def build(p: dict) -> Scene:
    from ..analytic import couette as exact_solution

    g = geometry(p)
    d, nu, speed = p["diameter"] / 2, p["viscosity"], p["v0"]
    arrays = channel.assemble(p, g, channel.walls(p, g, top_velocity=(speed, 0.0)))
    shape = pulsation.pulse(p)
    fields, source = {}, EXACT_SOURCE
    if shape is None:
        def exact_y(y, t):
            return exact_solution.velocity(y, t, d, nu, speed)
    else:
        from ..analytic import oscillating_couette

        wall = shape.waveform(speed)

        def exact_y(y, t):
            return oscillating_couette.velocity(y, t, d, nu, wall)

        def stress(t):
            lower, upper = oscillating_couette.wall_shear_stress(t, d, nu, wall)
            return 0.5 * (lower + upper)

        def section(pos):
            return pos[:, 1]

        measures = pulsation.flow_measures(
            shape, 0.0, 2 * d, 2.0, 2, section, lambda pos: np.abs(pos[:, 1]), g["dx"],
            exact_y, lambda t: oscillating_couette.flux(t, d, nu, wall), stress)
        fields = pulsation.scene_fields(shape, pulsation.wall_driving(shape, 2), exact_y,
                                        section, g["dx"], measures)
        source = PULSATILE_SOURCE

    def exact(pos, t):
        u = np.zeros_like(pos)
        u[:, 0] = exact_y(pos[:, 1], t)
        return u

    return Scene("couette", g["periods"], **arrays, body_force=g["body_force"],
                 reference_speed=g["reference_speed"], exact_velocity=exact,
                 exact_source=source, profile=channel.profile(p, g),
                 escaped=channel.escaped(d), sizes=channel.sizes(g), **fields)
