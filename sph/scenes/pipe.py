"""Scene ``pipe``: start-up flow through a circular pipe, in 3D.

Fluid at rest in a pipe of diameter D = 2R along x, periodic over ``length_ratio``
diameters, driven from t = 0 by the body force F = 4 nu v0 / R^2 that gives the
steady centre-line velocity v0. The cross-section is filled with concentric rings
of particles (spacing dx radially and along each ring, ring k carrying the annulus
between its radius +- dx/2, so the volumes add up to pi R^2 exactly and the wall
is met cleanly at R - dx/2); wall particles continue the rings outside r = R.
Exact solution: the Bessel series of sph.analytic.pipe.

With ``womersley`` the force pulsates, F w(t) (sph.scenes.pulsation): Womersley flow from rest
(sph.analytic.pulsatile_pipe); the flux, the centre-line velocity and the wall shear stress
are measured (in place of flux_ratio, the start-up flow's).
"""
from __future__ import annotations

import math

import numpy as np

from . import Profile, Scene, layout, pulsation

EXACT_SOURCE = "start-up pipe flow, Bessel series (e.g. Batchelor 1967, sect. 4.3; Szymanski 1932)"
PULSATILE_SOURCE = "Womersley 1955, pulsatile pipe flow from rest (sph.analytic.pulsatile_pipe)"
PARALLEL_FLOW = True  # the flow is parallel to the walls: a lattice stays one, its rows sliding
VISCOUS_DECAY = 4 * 2.404825557695773**2  # slowest decay rate x D^2/nu: (2 j_01)^2 (sph.viscous)
IGNORED = {"walls": "its wall is always there; walls: false is the planar channel's "
                    "periodic box"}  # sph.scenes.geometry
LAYOUTS = ("lattice", "random")  # it builds no box layout


def body_force(p: dict) -> float:
    """F = 4 nu v0 / R^2, or the planar channel's 2 nu v0 / R^2 with forcing: thesis."""
    radius = p["diameter"] / 2
    if p["body_force"] is not None:
        return p["body_force"]
    return (2 if p["forcing"] == "thesis" else 4) * p["viscosity"] * p["v0"] / radius**2


def reference_speed(p: dict) -> float:
    radius, force = p["diameter"] / 2, body_force(p)
    return abs(force) * radius**2 / (4 * p["viscosity"]) if force != 0 else p["v0"]


def _across(p: dict) -> dict:
    """particles_across, or the count that puts about ``particles`` in the segment."""
    if p["particles_across"] is not None:
        return p
    across = max(2, round((4 * p["particles"] / (math.pi * max(p["length_ratio"], 1e-300))) ** (1 / 3)))
    return dict(p, particles_across=across, particles=None)


def ring_radii(across: int, dx: float) -> np.ndarray:
    """Fluid ring radii; an odd count puts one particle on the axis (radius 0)."""
    if across % 2 == 0:
        return (np.arange(across // 2) + 0.5) * dx
    return np.arange((across + 1) // 2) * dx


def ring_counts(radii: np.ndarray, dx: float) -> np.ndarray:
    return np.maximum(1, np.round(2 * np.pi * radii / dx)).astype(int)


def geometry(p: dict) -> dict:
    q = _across(p)
    g = layout.spacing(q, p["diameter"], dim=3)
    dx, radius = g["dx"], p["diameter"] / 2
    per_layer = int(ring_counts(ring_radii(g["particles_across"], dx), dx).sum())
    along = layout.periodic_cells(q, g)
    layout.check_resolution(p, g)
    layers = layout.wall_layers(p, g)
    wall_radii = radius + (np.arange(layers) + 0.5) * dx
    wall_per_layer = int(ring_counts(wall_radii, dx).sum())
    g.update(dim=3, particles_along=along, segment_length=along * dx, wall_layers=layers,
             fluid_particles=per_layer * along, wall_particles=wall_per_layer * along,
             periods=(along * dx, 0.0, 0.0), body_force=(body_force(p), 0.0, 0.0),
             reference_speed=reference_speed(p))
    g["neighbours_estimate"] = layout.neighbours_estimate(g, 3)
    shape = pulsation.pulse(p)
    if shape is not None:
        nu = p["viscosity"]
        speed = pulsation.centreline_peak(shape, body_force(p), radius**2 / (4 * nu),
                                          lambda w: pulsation.pipe_centre_gain(w, radius, nu))
        g.update(pulsation.driven_geometry(p, g["body_force"], speed))
    return g


def _rings(radii, dx, along, inner_edge):
    """Points on rings (each ring rotated by half a spacing from its inner neighbour),
    repeated in ``along`` layers; volumes of the annuli they carry."""
    points, volumes = [], []
    for k, (r, m) in enumerate(zip(radii, ring_counts(radii, dx))):
        phase = (0.5 * (k % 2)) * 2 * np.pi / m
        angle = phase + 2 * np.pi * np.arange(m) / m
        inner = max(r - 0.5 * dx, inner_edge) if r > 0 else 0.0
        area = np.pi * ((r + 0.5 * dx) ** 2 - inner**2)
        points.append(np.column_stack([r * np.cos(angle), r * np.sin(angle)]))
        volumes.append(np.full(m, area * dx / m))
    section, volume = np.concatenate(points), np.concatenate(volumes)
    x = (np.arange(along) + 0.5) * dx
    position = np.column_stack([np.repeat(x, len(section)), np.tile(section, (along, 1))])
    return position, np.tile(volume, along)


def build(p: dict) -> Scene:
    from ..analytic import pipe as exact_solution

    g = geometry(p)
    dx, radius, nu, h = g["dx"], p["diameter"] / 2, p["viscosity"], g["h"]
    force = g["body_force"][0]
    fluid, volume = _rings(ring_radii(g["particles_across"], dx), dx, g["particles_along"], 0.0)
    fluid = _disorder(p, fluid, dx, radius, g["segment_length"])
    wall, wall_volume = _rings(radius + (np.arange(g["wall_layers"]) + 0.5) * dx, dx,
                               g["particles_along"], radius)
    wall_r = np.hypot(wall[:, 1], wall[:, 2])
    normal = np.column_stack([np.zeros(len(wall)), wall[:, 1] / wall_r, wall[:, 2] / wall_r])

    v_ref = g["reference_speed"]
    shape = pulsation.pulse(p)
    if shape is None:
        def exact_r(r, t):
            return exact_solution.velocity(r, t, radius, nu, force)

        def flux(pos, vel, mass, t):
            mean = float(np.sum(mass * vel[:, 0]) / np.sum(mass))
            return {"flux_ratio": mean / (0.5 * v_ref) * np.sign(force or 1.0),
                    "flux_ratio_exact": float(exact_solution.flux_ratio(t, radius, nu))}

        measured = dict(extra_measures=flux, extra_variables={
            "flux_ratio": ("1", "volume flux / steady flux"),
            "flux_ratio_exact": ("1", "exact volume flux / steady flux")})
        source = EXACT_SOURCE
    else:
        from ..analytic import pulsatile_pipe

        waveform = shape.waveform(force)

        def exact_r(r, t):
            return pulsatile_pipe.velocity(r, t, radius, nu, waveform)

        def section(pos):
            return np.hypot(pos[:, 1], pos[:, 2])

        measures = pulsation.flow_measures(
            shape, force, np.pi * radius**2, 2 * np.pi * radius, 3, section, section, dx,
            exact_r, lambda t: pulsatile_pipe.flux(t, radius, nu, waveform),
            lambda t: pulsatile_pipe.wall_shear_stress(t, radius, nu, waveform))
        measured = pulsation.scene_fields(shape, pulsation.body_force_driving(
            shape, g["body_force"]), exact_r, section, dx, measures)
        source = PULSATILE_SOURCE

    def exact(pos, t):
        u = np.zeros_like(pos)
        u[:, 0] = exact_r(np.hypot(pos[:, 1], pos[:, 2]), t)
        return u

    bins = p["profile_bins"] or max(2, g["particles_across"] // 2)
    profile = Profile("r", "profile bin centre, distance from the pipe axis",
                      lambda pos: np.hypot(pos[:, 1], pos[:, 2]), np.linspace(0, radius, bins + 1))
    return Scene(
        "pipe", g["periods"], fluid_position=fluid, fluid_mass=layout.masses(p, volume, dx, h, 3),
        wall_position=wall, wall_mass=layout.masses(p, wall_volume, dx, h, 3), wall_normal=normal,
        wall_distance=wall_r - radius, wall_velocity=np.zeros_like(wall),
        wall_curvature=np.full(len(wall), 1 / radius),
        wall_axis=np.tile([1.0, 0.0, 0.0], (len(wall), 1)),
        body_force=g["body_force"], reference_speed=v_ref, exact_velocity=exact,
        exact_source=source, profile=profile,
        escaped=lambda pos: pos[:, 1] ** 2 + pos[:, 2] ** 2 > radius**2,
        sizes={key: g[key] for key in ("dx", "h", "support_radius", "particles_across",
                                       "particles_along", "segment_length", "wall_layers")},
        **measured)


def _disorder(p, fluid, dx, radius, length):
    """The random layout (uniform in the disc) or a jitter, kept dx/2 inside the wall."""
    if p["layout"] == "random":
        rng = np.random.default_rng(p["seed"])
        n = len(fluid)
        r = (radius - 0.5 * dx) * np.sqrt(rng.uniform(0, 1, n))
        angle = rng.uniform(0, 2 * np.pi, n)
        fluid = np.column_stack([rng.uniform(0, length, n), r * np.cos(angle), r * np.sin(angle)])
    fluid = layout.jitter(p, fluid, dx)
    r = np.hypot(fluid[:, 1], fluid[:, 2])
    limit = radius - 0.25 * dx
    scale = np.where(r > limit, limit / np.maximum(r, 1e-300), 1.0)
    fluid[:, 1:] *= scale[:, None]
    return layout.wrap(fluid, (length, 0.0, 0.0))
