"""What the open scenes share (not a scene): a duct along x from the inlet plane x = 0 to
the outlet plane x = L = length_ratio D, with an inlet and an outlet buffer
``buffer_depth`` support radii deep beyond them (sph.open_ends), walls all along, no body
force. A scene module (open_channel, open_pipe) gives its cross-section as a :class:`Duct`.

They are scenes of their own, not options of ``poiseuille`` and ``pipe``: the periodic
scenes keep their periodic box and their series, while these have an axis that is not
periodic, particle kinds and measures along x.

* ``inlet: pressure``: pressure_drop between inlet and outlet (null = the one whose
  developed flow has the centre-line speed v0). Developed, the flow is the duct's
  Poiseuille flow with F = dp / (rho L); from rest, incompressibly, the start-up series of
  the periodic duct with that F holds all along it (the pressure is linear from t = 0+,
  and the run starts from that pressure), so the errors are measured against it, over the
  fluid more than one diameter from the planes.
* ``inlet: plug``: uniform inflow at the developed flow's mean speed, a developing flow with
  no exact solution; its development length L_e, where the centre-line speed reaches 99 %
  of its developed value, against Durst, Ray, Unsal & Bayoumi 2005 (J. Fluids Eng. 127,
  1154): L_e / D = [a^1.6 + (b Re)^1.6]^(1/1.6), Re = U D / nu with U the mean speed.
* ``inlet: profile``: the developed profile enters: a check that the open ends keep a
  developed flow developed.

The outlet holds gauge pressure 0. The developing flow is not parallel to the walls, so a
plug inlet's particles are disordered (sph.scheme); the other inlets' flow is parallel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .. import open_ends
from ..params import ParameterError
from . import Profile, Scene, layout

OPEN_ENDS = True  # the scenes take inlet, pressure_drop and buffer_depth (sph.scenes.geometry)
IGNORED = {
    "walls": "its walls are always there",
    "body_force": "no body force: pressure_drop or the inflow drives it",
    "forcing": "no body force: pressure_drop or the inflow drives it",
    **{name: "its driving is steady (pulsatile open ends are not built)" for name in
       ("womersley", "pulse_amplitude", "pulse_mean", "pulse_harmonics")},
}
LAYOUTS = ("lattice",)
AXIAL_BIN = 2  # spacings per bin of the lines along x
#: the most fluid particles an open run may hold / its initial count (sph.open_ends)
CAPACITY_MARGIN = 1.25
#: the share of the outputs, at the end of a run, that the development length averages
STEADY_SHARE = 0.25


def steady_part(values):
    """The last STEADY_SHARE of a run's outputs (at least one): what the steady means average."""
    return values[-max(1, int(round(STEADY_SHARE * len(values)))):]


def developed_window(length: float, diameter: float) -> tuple[float, float]:
    """Where a long enough duct has developed: one to two diameters before the outlet
    (x from the inlet plane; the summary's and the open page's downstream values)."""
    return length - 2 * diameter, length - diameter


@dataclass(frozen=True)
class Duct:
    """A cross-section and its laminar flow: u(s) = v0 (1 - s^2 / R^2), s the distance from
    the axis and R = D / 2 (half-width or radius)."""
    name: str
    dim: int
    drop_factor: float  # dp = drop_factor rho nu v0 L / R^2 (channel 2, pipe 4)
    mean_factor: float  # mean speed / centre-line speed (2/3, 1/2)
    durst: tuple  # (a, b) of Durst et al. 2005
    area: Callable[[float], float]  # R -> cross-section (per unit depth in 2D)
    # (p, g) -> fluid section points (m, dim - 1), their volumes per unit length (m,)
    section: Callable
    # (p, g) -> dict of wall section: points, normals, distances behind, curvature
    wall_section: Callable
    start_up: Callable  # (s, t, R, nu, F) -> u_x of the start-up from rest
    start_up_source: str


def transverse(pos: np.ndarray) -> np.ndarray:
    """Distance from the axis (|y| in 2D)."""
    return np.abs(pos[:, 1]) if pos.shape[1] == 2 else np.hypot(pos[:, 1], pos[:, 2])


def pressure_drop(p: dict, duct: Duct) -> float:
    """The given one, or the one whose developed centre-line speed is v0."""
    if p["pressure_drop"] is not None:
        return p["pressure_drop"]
    radius = p["diameter"] / 2
    return (duct.drop_factor * p["density"] * p["viscosity"] * p["v0"]
            * p["length_ratio"] * p["diameter"] / radius**2)


def reference_speed(p: dict, duct: Duct) -> float:
    """The developed centre-line speed: v0, or that of the given pressure drop."""
    if p["inlet"] == "pressure" and p["pressure_drop"] is not None:
        radius, length = p["diameter"] / 2, p["length_ratio"] * p["diameter"]
        return (abs(p["pressure_drop"]) * radius**2
                / (duct.drop_factor * p["density"] * p["viscosity"] * length))
    return p["v0"]


def durst_length(duct: Duct, reynolds: float, diameter: float) -> float:
    """Development length from a plug inflow (Durst et al. 2005)."""
    a, b = duct.durst
    return diameter * (a**1.6 + (b * reynolds) ** 1.6) ** (1 / 1.6)


def parallel_flow(p: dict) -> bool:
    """Declared physics: only the plug inflow develops (its streamlines bend)."""
    return p["inlet"] != "plug"


def geometry(p: dict, duct: Duct, spacing: dict, section_count: int,
             wall_count: int) -> dict:
    """Sizes of the open duct; ``section_count``/``wall_count``: particles per layer."""
    if p["length_ratio"] <= 0:
        raise ParameterError("length_ratio", p["length_ratio"], f"> 0 for scene "
                             f"{p['scene']} (the distance from inlet to outlet / D)")
    if p["inlet"] != "pressure" and p["pressure_drop"] is not None:
        raise ParameterError("pressure_drop", p["pressure_drop"], "null with inlet "
                             f"{p['inlet']} (a velocity inlet: the flow sets the pressure)")
    g = spacing
    layout.check_resolution(p, g)
    dx, across = g["dx"], g["particles_across"]
    along = round(p["length_ratio"] * across)
    if along * dx < 2 * g["support_radius"] * (1 - 1e-9):
        raise ParameterError("length_ratio", p["length_ratio"], f">= "
                             f"{2 * g['support_radius'] / p['diameter']:.3g} (inlet and outlet "
                             "at least two support radii apart)")
    buffer = math.ceil(p["buffer_depth"] * g["support_radius"] / dx - 1e-9)
    layers = layout.wall_layers(p, g)
    columns = along + 2 * buffer
    drop = pressure_drop(p if p["inlet"] == "pressure" else dict(p, pressure_drop=None), duct)
    g.update(dim=duct.dim, particles_along=along, segment_length=along * dx,
             wall_layers=layers, buffer_columns=buffer, buffer_depth_m=buffer * dx,
             fluid_particles=section_count * columns,
             wall_particles=wall_count * (columns + 2 * layers),  # past the buffers' ends
             periods=(0.0,) * duct.dim, body_force=(0.0,) * duct.dim,
             reference_speed=reference_speed(p, duct),
             open_capacity=int(math.ceil(CAPACITY_MARGIN * section_count * columns)),
             # the pressure differences the driving sets up (sph.solver.sound_speed): the
             # developed flow's drop (the plug's entrance adds a fraction of it)
             pressure_scale=abs(drop),
             initial_pressure=p["inlet"] == "pressure",  # declared: continuity density
             # the wall model's source carries the pressure gradient (sph.open_ends), which
             # rkl2's assembled wall source does not
             wall_source_varies=True)
    g["neighbours_estimate"] = layout.neighbours_estimate(g, duct.dim)
    return g


def _columns(section: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.column_stack([np.repeat(x, len(section)), np.tile(section, (len(x), 1))])


def build(p: dict, duct: Duct, g: dict) -> Scene:
    radius, dx, nu = p["diameter"] / 2, g["dx"], p["viscosity"]
    along, buffer, layers = g["particles_along"], g["buffer_columns"], g["wall_layers"]
    length = along * dx
    section, volume = duct.section(p, g)
    x = (np.arange(along + 2 * buffer) + 0.5 - buffer) * dx
    position = _columns(section, x)
    fluid_mass = layout.masses(p, np.tile(volume * dx, len(x)), dx, g["h"], duct.dim)
    wall = duct.wall_section(p, g)
    wall_x = (np.arange(along + 2 * buffer + 2 * layers) + 0.5 - buffer - layers) * dx
    wall_position = _columns(wall["points"], wall_x)
    count = len(wall_x)
    zeros = np.zeros((len(wall["points"]) * count, 1))
    v0 = g["reference_speed"]
    dp = pressure_drop(p, duct) if p["inlet"] == "pressure" else 0.0
    force = dp / (p["density"] * length)

    def inflow(pos):
        if p["inlet"] == "plug":
            return np.full(len(pos), duct.mean_factor * v0)
        return v0 * (1 - (transverse(pos) / radius) ** 2)

    across = g["particles_across"]
    ends = open_ends.OpenEnds(
        x_in=0.0, x_out=length, depth=buffer * dx, inlet=p["inlet"],
        inflow=None if p["inlet"] == "pressure" else inflow, p_in=dp, p_out=0.0,
        slab=open_ends.SLAB * g["support_radius"], lag=open_ends.LAG * g["support_radius"],
        transverse=transverse,
        edges=np.linspace(0.0, radius, max(2, across // 2) + 1), capacity=g["open_capacity"],
        section_size=len(section), area=duct.area(radius))
    measured, exact, reason, initial_pressure = None, None, "", None
    if p["inlet"] == "pressure":
        def exact(pos, t):
            u = np.zeros_like(pos)
            u[:, 0] = duct.start_up(transverse(pos), t, radius, nu, force)
            return u

        def measured(pos):
            return (pos[:, 0] > 2 * radius) & (pos[:, 0] < length - 2 * radius)
        # at t = 0+ an incompressible fluid has the linear pressure: the run starts from it
        initial_pressure = dp * np.clip(1 - position[:, 0] / length, 0.0, 1.0)
    else:
        reason = (f"inlet {p['inlet']}: a developing flow; its development length is measured "
                  "against Durst et al. 2005 (entrance_length)")
    initial_velocity = np.zeros_like(position)
    wall_velocity = np.zeros_like(wall_position)
    if p["inlet"] != "pressure":  # the inflow fills the duct at t = 0: an inflow started
        # against fluid at rest is a water hammer, dp = rho c0 U (density 7 % at Re 50)
        initial_velocity[:, 0] = inflow(position)
        # The walls beside the inlet buffer are there for the kernel's support only: the
        # problem's walls start at the inlet plane, upstream of which the inflow holds. At
        # rest, the buffer's plug sliding along them was a drag on the fluid by the corner
        # of order mu U per wall at any resolution (measured, channel Re 10, 20 across,
        # with the two changes of sph.open_ends and the wall term of the continuity
        # equation: development length -9.7 -> -7.7 % of Durst et al.'s, mid-length flow
        # rate -1.4 -> -0.4 % of the inflow's)
        upstream = wall_position[:, 0] < ends.x_in
        wall_velocity[upstream, 0] = np.maximum(inflow(wall_position[upstream]), 0.0)
    sizes = {key: g[key] for key in ("dx", "h", "support_radius", "particles_across",
                                     "particles_along", "segment_length", "wall_layers",
                                     "buffer_columns", "buffer_depth_m", "open_capacity")}
    mean = duct.mean_factor * v0
    sizes.update(pressure_drop_applied=dp, pressure_gradient_force=force,
                 developed_flow_rate=mean * duct.area(radius),
                 durst_entrance_length=durst_length(duct, mean * 2 * radius / nu, 2 * radius))
    bins = p["profile_bins"] or max(2, across // 2)
    return Scene(
        p["scene"], g["periods"], fluid_position=position, fluid_mass=fluid_mass,
        wall_position=wall_position, wall_mass=layout.masses(p, np.tile(np.broadcast_to(
            wall["volume"], (len(wall["points"]),)), count), dx, g["h"], duct.dim),
        wall_normal=np.column_stack([zeros, np.tile(wall["normals"], (count, 1))]),
        wall_distance=np.tile(wall["distances"], count),
        wall_velocity=wall_velocity,
        wall_curvature=np.tile(wall["curvature"], count),
        wall_axis=np.tile(np.eye(duct.dim)[0] * (wall["curvature"][0] > 0), (len(wall_position), 1)),
        body_force=g["body_force"], reference_speed=v0, exact_velocity=exact,
        exact_source=duct.start_up_source + " with F = dp / (rho L), over the fluid more than "
        "one diameter from the inlet and outlet" if exact else "", no_exact_reason=reason,
        profile=Profile("r", "profile bin centre, distance from the axis", transverse,
                        np.linspace(0.0, radius, bins + 1)),
        escaped=lambda pos: transverse(pos) > radius, sizes=sizes,
        initial_velocity=initial_velocity, initial_pressure=initial_pressure, open_ends=ends,
        measured=measured, centreline_halfwidth=dx,
        axial=Profile("x", "bin centre along the duct, from the inlet", lambda pos: pos[:, 0],
                      np.arange(0.0, length + 1e-12 * length, AXIAL_BIN * dx)),
        summarise=lambda records: summary(records, duct, radius),
        attribute_units={"entrance_length": "m", "developed_centreline_speed": "m s-1",
                         "durst_entrance_length": "m", "pressure_drop_applied": "Pa",
                         "steady_flow_rate": "m3 s-1" if duct.dim == 3 else "m2 s-1",
                         "pressure_gradient_force": "m s-2",
                         "developed_flow_rate": "m3 s-1" if duct.dim == 3 else "m2 s-1"})


def entrance_length(centres: np.ndarray, centreline: np.ndarray, developed: float,
                    fraction: float = 0.99) -> float:
    """Where the centre-line line first reaches ``fraction`` of its developed value,
    linearly between bin centres (NaN if it never does)."""
    target = fraction * developed
    above = np.flatnonzero(np.isfinite(centreline) & (centreline >= target))
    if not above.size:
        return math.nan
    k = above[0]
    if k == 0:
        return float(centres[0])
    u0, u1 = centreline[k - 1], centreline[k]
    return float(centres[k - 1] + (target - u0) / (u1 - u0) * (centres[k] - centres[k - 1]))


def summary(records: list, duct: Duct, radius: float) -> dict:
    """The development length by Durst et al.'s definition, where the centre-line speed
    reaches 99 % of its fully developed value, taken on the line of development ratios
    (sph.measure.development_ratio: each bin's centre line against the developed speed of
    its own flux) averaged over the last STEADY_SHARE of the outputs (a disordered flow's
    line is noisy). In an incompressible flow, whose flux is the same along the duct,
    this is the criterion against one flow rate. Beside it, the mean ratio two to one
    diameters before the outlet (1 where the discrete flow has developed there), and, for
    the reader, the developed centre-line speed of the mean mid-length flow rate."""
    if not records or "development_along_x" not in records[-1]:
        return {}
    last = steady_part(records)
    ratio = np.nanmean([r["development_along_x"] for r in last], axis=0)
    flow = float(np.mean([r["flow_rate"] for r in last]))
    offset2 = float(np.mean([r["centreline_offset2"] for r in last]))
    developed = flow / (duct.mean_factor * duct.area(radius)) * (1 - offset2 / radius**2)
    centres = records[-1]["axial_centres"]
    length = centres[-1] + 0.5 * (centres[1] - centres[0])
    low, high = developed_window(length, 2 * radius)
    window = (centres >= low) & (centres <= high)
    downstream = float(np.nanmean(ratio[window])) if window.any() else math.nan
    return dict(entrance_length=entrance_length(centres, ratio, 1.0),
                development_downstream=downstream, developed_centreline_speed=developed,
                steady_flow_rate=flow, steady_outputs=len(last))
