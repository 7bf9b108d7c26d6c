"""Scene ``poiseuille``: start-up plane Poiseuille flow (the thesis's planar model).

Fluid between no-slip walls at y = +-d (d = diameter / 2), periodic in x over a
segment of ``length_ratio`` diameters, at rest at t = 0 and driven by the body
force F = 2 nu v0 / d^2 along x (thesis eq. 1.48). Exact solution: the Fourier
series of sph.analytic.poiseuille (thesis eq. 1.47, corrected). With
``walls: false`` the box is periodic in y too and the exact solution is u = F t.

With ``womersley`` the force pulsates, F w(t) (sph.scenes.pulsation): pulsatile channel
flow from rest (Uchida 1956, sph.analytic.pulsatile_channel), or without walls
u = F int_0^t w; the flux, the centre-line velocity and the wall shear stress are measured.
"""
from __future__ import annotations

import numpy as np

from . import Scene, channel, pulsation

EXACT_SOURCE = "Morris, Fox & Zhu 1997 eq. 23 (thesis eq. 1.47 with its (2n+1)^3 restored)"
PULSATILE_SOURCE = "Uchida 1956, pulsatile channel flow from rest (sph.analytic.pulsatile_channel)"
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
    shape = pulsation.pulse(p)
    if shape is not None:  # the walled channel's periodic centre-line peak, walls or not
        d, nu = p["diameter"] / 2, p["viscosity"]
        speed = pulsation.centreline_peak(shape, body_force(p), d * d / (2 * nu),
                                          lambda w: pulsation.channel_centre_gain(w, d, nu))
        g.update(pulsation.driven_geometry(p, g["body_force"], speed))
    return g


def build(p: dict) -> Scene:
    from ..analytic import poiseuille_velocity

    g = geometry(p)
    d, nu, force = p["diameter"] / 2, p["viscosity"], g["body_force"][0]
    arrays = channel.assemble(p, g, channel.walls(p, g))
    shape = pulsation.pulse(p)
    if shape is not None:
        return _pulsatile(p, g, arrays, shape)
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


def _pulsatile(p: dict, g: dict, arrays: dict, shape: pulsation.Pulse) -> Scene:
    from ..analytic import pulsatile_channel as exact_solution

    d, nu, force = p["diameter"] / 2, p["viscosity"], g["body_force"][0]
    waveform = shape.waveform(force)
    measures, escaped = None, None
    if p["walls"]:
        def exact_x(y, t):
            return exact_solution.velocity(y, t, d, nu, waveform)
        measures = pulsation.flow_measures(
            shape, force, 2 * d, 2.0, 2, lambda pos: pos[:, 1], lambda pos: np.abs(pos[:, 1]),
            g["dx"], exact_x, lambda t: exact_solution.flux(t, d, nu, waveform),
            lambda t: exact_solution.wall_shear_stress(t, d, nu, waveform))
        source, escaped = PULSATILE_SOURCE, channel.escaped(d)
    else:
        def exact_x(y, t):
            return np.full(np.shape(y), force * shape.integral(t))
        source = "uniform acceleration of a periodic box: u = F int_0^t w(t) dt"

    def exact(pos, t):
        u = np.zeros_like(pos)
        u[:, 0] = exact_x(pos[:, 1], t)
        return u

    return Scene("poiseuille", g["periods"], **arrays, body_force=g["body_force"],
                 reference_speed=g["reference_speed"], exact_velocity=exact,
                 exact_source=source, profile=channel.profile(p, g), escaped=escaped,
                 sizes=channel.sizes(g),
                 **pulsation.scene_fields(shape, pulsation.body_force_driving(
                     shape, g["body_force"]), exact_x, lambda pos: pos[:, 1], g["dx"], measures))
