"""Scenes: everything particular to one flow, one module each.

A scene module provides ``geometry(p)`` (sizes, forcing and reference speed from
the parameters, cheap: no particle arrays), ``build(p)`` (a :class:`Scene`
with particles, per-wall-particle data, forcing, the exact solution and what to
measure) and ``IGNORED``, the parameters it does not use (name -> what it has
instead), which :func:`geometry` refuses unless they are at their defaults (and
``LAYOUTS``, if it builds only some of the layouts). The
solver core reads only the :class:`Scene`; it knows no geometry. The exact solutions
(sph.analytic, scipy) are imported in ``build``: planning, and refusing, needs none.
"""
from __future__ import annotations

import importlib
import json
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..params import PARAMETERS, ParameterError
from ..params import SCENES as SCENE_NAMES

#: per-particle exact velocity (n, dim) at the positions (n, dim) and time t
ExactVelocity = Callable[[np.ndarray, float], np.ndarray]


@dataclass
class Profile:
    """What the measurement bins over: a coordinate of the particle positions."""
    name: str  # dimension name in the output: "y" or "r"
    long_name: str
    coordinate: Callable[[np.ndarray], np.ndarray]  # positions (n, dim) -> (n,)
    edges: np.ndarray  # bin edges, m
    component: int = 0  # velocity component the profile shows


@dataclass
class Scene:
    name: str
    periods: tuple  # period per axis, 0 = not periodic
    fluid_position: np.ndarray  # (n, dim) m
    fluid_mass: np.ndarray  # (n,) kg (per unit depth in 2D)
    wall_position: np.ndarray  # (n_wall, dim)
    wall_mass: np.ndarray  # (n_wall,)
    wall_normal: np.ndarray  # (n_wall, dim) unit, pointing from the fluid into the wall
    wall_distance: np.ndarray  # (n_wall,) distance behind the wall surface, m
    wall_velocity: np.ndarray  # (n_wall, dim) velocity of the wall surface, m s-1
    body_force: tuple  # per axis, m s-2
    reference_speed: float  # steady centre-line or wall speed, m s-1 (scales c0, error_max)
    exact_velocity: ExactVelocity | None  # None: no exact solution, see no_exact_reason
    exact_source: str
    profile: Profile | None
    escaped: Callable[[np.ndarray], np.ndarray] | None  # which fluid particles left the domain
    sizes: dict  # dx, h, particles_across, ... (become netCDF attributes)
    wall_curvature: np.ndarray | None = None  # (n_wall,) 1/m, concave towards the fluid; None = flat
    wall_axis: np.ndarray | None = None  # (n_wall, dim) along which a curved wall is flat
    initial_velocity: np.ndarray | None = None  # (n, dim); None = at rest
    initial_pressure: np.ndarray | None = None  # (n,); None = zero
    # (n, dim) positions -> (velocity, pressure) there, to start again after a relaxation
    initial_fields: Callable | None = None
    no_exact_reason: str = ""
    extra_measures: Callable | None = None  # (pos, vel, mass, t) -> {name: float}
    started: Callable | None = None  # (pos, vel, mass) of the fluid as the run starts, t = 0
    extra_variables: dict = field(default_factory=dict)  # name -> (units, long_name)
    # A time-dependent driving (None = steady: body_force and wall_velocity hold for all t):
    # t -> (body force per axis, factor of wall_velocity, its rate d/dt) at time t
    driving: Callable | None = None
    # what needs the force pass's accelerations: (pos, vel, mass, acc, t) -> {name: float}
    rate_measures: Callable | None = None
    # (pos, t) -> the norm error_l2 divides by (None = the exact velocity's at t), and what it is
    error_norm: Callable | None = None
    error_norm_source: str = ""
    summarise: Callable | None = None  # records -> {attribute: value}, after the run
    attribute_units: dict = field(default_factory=dict)  # attribute -> units, of summarise's
    # open ends (sph.open_ends.OpenEnds; None = closed or periodic): the fluid count changes
    open_ends: object | None = None
    measured: Callable | None = None  # positions -> mask of the particles errors are over
    axial: Profile | None = None  # lines along the duct: centre-line speed and pressure
    centreline_halfwidth: float = 0.0  # |transverse| below which a particle is on the axis

    def __post_init__(self):
        n_wall = len(self.wall_position)
        if self.wall_curvature is None:
            self.wall_curvature = np.zeros(n_wall)
        if self.wall_axis is None:
            self.wall_axis = np.zeros((n_wall, self.dim))

    @property
    def dim(self) -> int:
        return len(self.periods)


def module(name: str):
    """The scene module of that name (imported on first use)."""
    if name not in SCENE_NAMES:
        raise KeyError(f"unknown scene {name!r}; known: {', '.join(SCENE_NAMES)}")
    return importlib.import_module(f".{name}", __name__)


#: parameters only wall particles use
WALL_PARAMETERS = ("wall_velocity", "wall_layers")
#: parameters only scenes with open ends use (a scene module declaring OPEN_ENDS = True)
OPEN_PARAMETERS = ("inlet", "pressure_drop", "buffer_depth")


def geometry(p: dict) -> dict:
    """Cheap sizes of the case (no particle arrays), with ``unused_parameters``: those
    the scene module declares in ``IGNORED`` and, in a case without wall particles,
    WALL_PARAMETERS. Refuses any of them set to another value than its default, and a
    layout the scene does not build."""
    scene = module(p["scene"])
    unused = dict(getattr(scene, "IGNORED", {}))
    if not getattr(scene, "OPEN_ENDS", False):
        unused.update(dict.fromkeys(OPEN_PARAMETERS, "it has no inlet or outlet (scenes "
                                    "open_channel and open_pipe have)"))
    _refuse_unused(p, unused)
    layouts = getattr(scene, "LAYOUTS", PARAMETERS["layout"].choices)
    if p["layout"] not in layouts:
        raise ParameterError("layout", p["layout"], f"one of {', '.join(layouts)} for scene "
                             f"{p['scene']} (the box layouts are the planar channel's)")
    g = scene.geometry(p)
    if g["wall_particles"] == 0:
        walls = {name: "this case has no wall particles" for name in WALL_PARAMETERS
                 if name not in unused}
        _refuse_unused(p, walls)
        unused.update(walls)
    g["unused_parameters"] = tuple(unused)
    return g


def _refuse_unused(p: dict, unused: dict) -> None:
    for name, instead in unused.items():
        default = PARAMETERS[name].default
        if p[name] != default:
            raise ParameterError(name, p[name], f"{json.dumps(default)} (its default) or "
                                 f"absent: scene {p['scene']} does not use {name} ({instead})")


def build(p: dict) -> Scene:
    return module(p["scene"]).build(p)

