"""Every run parameter, defined once.

This table drives validation, ``python -m sph params``, the JSON schema the
pipeline validates its config against and the netCDF attributes of each case.
A value of ``None`` as default means "derived" (the meaning says from what).
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any

KERNELS = ("gaussian", "quadratic", "cubic", "quintic", "wendland")
SCENES = ("poiseuille", "pipe", "couette", "taylor_green", "open_channel",
          "open_pipe")
LAYOUTS = ("lattice", "box_symmetric", "box_nonsymmetric", "random")


class ParameterError(ValueError):
    """Invalid input: names the parameter, the value given and what is allowed."""

    def __init__(self, name: str, value: Any, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"parameter '{name}': got {value!r}; allowed: {allowed}")


class ParameterWarning(UserWarning):
    """A case that runs, but perhaps not as meant (also recorded in the case's attributes)."""


@dataclass(frozen=True)
class Parameter:
    name: str
    default: Any
    unit: str
    kind: type  # float, int, str or bool
    meaning: str
    minimum: float | None = None  # inclusive
    maximum: float | None = None  # inclusive
    exclusive_minimum: bool = False
    choices: tuple[str, ...] | None = None
    nullable: bool = False  # None is a legal value (derived)
    physics: bool = True  # enters the parameter hash (threads does not change results)

    def allowed(self) -> str:
        if self.choices:
            text = "one of " + ", ".join(self.choices)
        elif self.kind is bool:
            text = "true or false"
        elif self.kind is str:
            text = "a string"
        else:
            kind = "an integer" if self.kind is int else "a number"
            lo = "" if self.minimum is None else (
                f"> {self.minimum:g}" if self.exclusive_minimum else f">= {self.minimum:g}")
            hi = "" if self.maximum is None else f"<= {self.maximum:g}"
            text = " ".join(t for t in (kind, lo, "and" if lo and hi else "", hi) if t)
        return text + (" (or null for the derived default)" if self.nullable else "")

    def check(self, value: Any) -> Any:
        if value is None:
            if self.nullable:
                return None
            raise ParameterError(self.name, value, self.allowed())
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(self.name, value, self.allowed())
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                allowed = self.allowed()
                if not self.choices and isinstance(value, (int, float)):
                    allowed += " (in quotes: YAML reads some text as a number, 1:30 as 90)"
                raise ParameterError(self.name, value, allowed)
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            allowed = self.allowed()
            if isinstance(value, str) and _looks_numeric(value):
                allowed += " (YAML reads 1e-4 without a dot as text: write 1.0e-4)"
            raise ParameterError(self.name, value, allowed)
        if self.kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ParameterError(self.name, value, self.allowed())
            value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ParameterError(self.name, value, self.allowed())
        if self.minimum is not None:
            if value < self.minimum or (self.exclusive_minimum and value == self.minimum):
                raise ParameterError(self.name, value, self.allowed())
        if self.maximum is not None and value > self.maximum:
            raise ParameterError(self.name, value, self.allowed())
        return value


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


_P = Parameter
PARAMETERS: dict[str, Parameter] = {p.name: p for p in [
    _P("scene", "poiseuille", "-", str, "the flow (sph/scenes/): planar channel, 3D circular "
       "pipe, plane Couette flow, decaying 2D vortex in a periodic box, or planar channel and "
       "pipe with an inlet and an outlet", choices=SCENES),
    _P("kernel", "quintic", "-", str, "smoothing kernel", choices=KERNELS),
    _P("particles", 2500, "-", int, "fluid particles in the segment, as the thesis counts them "
       "(sets the spacing; null when particles_across is given)", 4, 10_000_000, nullable=True),
    _P("particles_across", None, "-", int, "fluid particles across D; overrides particles",
       2, 10_000, nullable=True),
    _P("diameter", 1e-3, "m", float, "D: channel width, pipe diameter, Couette gap or "
       "Taylor-Green box side", 0.0, 100.0,
       exclusive_minimum=True),
    _P("length_ratio", 3.0, "-", float, "periodic segment length / D (the thesis's Lr); 0 = "
       "the shortest the kernel support allows", 0.0, 1000.0),
    _P("h_over_dx", None, "-", float, "smoothing length / particle spacing (null = the "
       "kernel's default on a lattice, or its wider one for disordered particles; sph.kernels)", 0.5, 4.0, nullable=True),
    _P("smoothing_length", None, "m", float, "smoothing length h; overrides h_over_dx",
       0.0, 100.0, exclusive_minimum=True, nullable=True),
    _P("viscosity", 1e-6, "m2 s-1", float, "kinematic viscosity nu", 0.0, 1.0,
       exclusive_minimum=True),
    _P("density", 1000.0, "kg m-3", float, "rest density rho0", 0.0, 1e5, exclusive_minimum=True),
    _P("v0", 1.25e-5, "m s-1", float, "steady centre-line velocity (poiseuille, pipe), wall "
       "speed (couette) or vortex amplitude (taylor_green)", 0.0, 1e3, exclusive_minimum=True),
    _P("body_force", None, "m s-2", float, "body force along x (null = from v0 and forcing)",
       -1e6, 1e6, nullable=True),
    _P("forcing", "v0", "-", str, "the derived body force: v0 = the one that reaches v0 in "
       "this scene; thesis = the planar channel's F = 2 nu v0 / d^2 in every scene",
       choices=("v0", "thesis")),
    _P("womersley", None, "-", float, "Womersley number alpha = (D/2) sqrt(omega / nu) of a "
       "pulsatile driving (pipe radius, channel half-width, Couette half-gap); the driving "
       "(body force; couette: the moving wall's speed) is then S (pulse_mean + pulse_amplitude "
       "cos(omega t) + pulse_harmonics), S the steady one of v0, body_force and forcing; null = "
       "steady", 0.0, 1e4, exclusive_minimum=True, nullable=True),
    _P("pulse_amplitude", 1.0, "-", float, "pulsatile driving: amplitude of cos(omega t) / S "
       "(= F_o / F_s at pulse_mean 1); needs womersley", 0.0, 1e3),
    _P("pulse_mean", 1.0, "-", float, "pulsatile driving: its steady part / S (0 = pure "
       "oscillation, the flow reverses); needs womersley", -1e3, 1e3),
    _P("pulse_harmonics", "", "-", str, "pulsatile driving: harmonics k = 2, 3, ... as "
       "comma-separated amplitude/S:phase-in-degrees pairs, amplitude_k cos(k omega t + "
       "phase_k), e.g. '0.5:30,0.2:-60' (empty = none; quote it in YAML); needs womersley"),
    _P("inlet", "pressure", "-", str, "open_channel, open_pipe: the inlet's condition: pressure = "
       "pressure_drop between inlet and outlet; plug = uniform inflow at 2 v0 / 3; profile = "
       "the developed parabola of centre-line speed v0 (the outlet holds gauge pressure 0)",
       choices=("pressure", "plug", "profile")),
    _P("pressure_drop", None, "Pa", float, "open scenes, inlet pressure: inlet pressure - "
       "outlet pressure (null = the one whose developed centre-line speed is v0)", -1e9, 1e9,
       nullable=True),
    _P("buffer_depth", 2.0, "-", float, "open scenes: depth of the inlet and outlet buffers "
       "/ kernel support radius (the fluid next to a plane and the buffer particles it sees "
       "need one support each; sph.open_ends)", 2.0, 100.0),
    _P("eos", "tait", "-", str, "equation of state", choices=("tait", "linear")),
    _P("gamma", 7.0, "-", float, "Tait exponent", 1.0, 20.0),
    _P("sound_speed_factor", 10.0, "-", float, "artificial sound speed c0 / reference speed",
       0.0, 1e6,
       exclusive_minimum=True),
    _P("density_method", "auto", "-", str, "density from kernel summation or the continuity "
       "equation; auto = continuity for disordered or shifted particles or an initial pressure "
       "field, summation otherwise (sph.scheme)",
       choices=("auto", "summation", "continuity")),
    _P("eta2", 1e-4, "-", float, "Morris viscosity regularisation eta^2 / h^2", 0.0, 1.0,
       exclusive_minimum=True),
    _P("laplacian_correction", True, "-", bool, "scale the viscous term so the kernel's "
       "discrete second moment is exact"),
    _P("laplacian_correction_form", "auto", "-", str, "form of the Laplacian correction: trace "
       "= one factor per particle, tensor = a 2 x 2 matrix (2D); auto = tensor in a walled "
       "2D flow (sph.scheme)", choices=("auto", "trace", "tensor")),
    _P("background_pressure", None, "-", float, "pressure added in the pressure gradient, / "
       "(rho0 U^2); null = the kernel's value in a walled flow, else 0 (sph.scheme)",
       0.0, 1000.0, nullable=True),
    _P("smoothing_correction", "auto", "-", str, "fourth-order viscous term L_h - c L_h^2; "
       "auto = on in every flow, its explicit step shortened to match (sph.scheme)",
       choices=("auto", "none", "on")),
    _P("wall_velocity", "quadratic", "-", str, "wall-particle velocity in the viscous term: "
       "wall-normal quadratic, linear (Morris 1997) or mirror (Adami 2012) extrapolation",
       choices=("quadratic", "morris", "adami")),
    _P("wall_layers", None, "-", int, "wall particle layers (null = enough for the kernel "
       "support)", 1, 50, nullable=True),
    _P("walls", True, "-", bool, "poiseuille: no-slip walls at y = +-D/2; false = periodic in "
       "y too"),
    _P("artificial_viscosity", 0.0, "-", float, "Monaghan artificial viscosity alpha (0 = off)",
       0.0, 10.0),
    _P("t_end", 0.6, "s", float, "simulated time", 0.0, 1e4, exclusive_minimum=True),
    _P("output_interval", 0.01, "s", float, "time between measurements", 0.0, 1e4,
       exclusive_minimum=True),
    _P("dt_factor", None, "-", float, "time step / the stable estimate of sph.integrator (null "
       "= the kernel's default, sph.kernels)", 0.0, 100.0, exclusive_minimum=True, nullable=True),
    _P("viscous_integrator", "auto", "-", str, "time integration of the viscous term: "
       "explicit = in the kick-drift-kick step, within dt <= f 0.125 h^2/nu; rkl2 = "
       "Strang-split Runge-Kutta-Legendre super-steps at the accuracy step (sph.viscous); "
       "auto = rkl2 where that step is >= 4 explicit steps, explicit elsewhere",
       choices=("auto", "explicit", "rkl2")),
    _P("dt_accuracy", 0.5, "-", float, "rkl2's time step / sqrt(tau_1 dx^2/nu), tau_1 = the "
       "slowest viscous decay time of the flow (within the acoustic and body-force limits; "
       "sph.viscous)", 0.0, 100.0, exclusive_minimum=True),
    _P("particle_mass", "consistent", "-", str, "consistent = masses scaled so the initial "
       "summation density is rho0 everywhere; lattice = rho0 x the ideal lattice volume",
       choices=("consistent", "lattice")),
    _P("shifting", "auto", "-", str, "delta-plus particle shifting during the run; auto = on "
       "for disordered particles: a random layout, a jitter or a flow not parallel to walls "
       "(sph.scheme)",
       choices=("auto", "none", "on")),
    _P("shifting_coefficient", None, "-", float, "A of the shift diffusivity K = A h U "
       "(null = 4 in a walled flow, 16 without walls; sph.scheme)", 0.0, 1000.0,
       exclusive_minimum=True, nullable=True),
    _P("shift_integrator", "euler", "-", str, "time rule of the shift: euler = one forward-"
       "Euler shift per step at the drift's midpoint (one shift pass), heun = Heun's rule "
       "(two shift passes, +46 % a step on the Taylor-Green bench; sph.integrator)",
       choices=("euler", "heun")),
    _P("density_diffusion", None, "-", float, "delta of the delta-SPH density diffusion (null "
       "= 0.1 with continuity density, 0 with summation)", 0.0, 1.0, nullable=True),
    _P("density_diffusion_form", "auto", "-", str, "density difference of the density "
       "diffusion: molteni = rho_a - rho_b, antuono = less the mean gradient; auto = "
       "molteni", choices=("auto", "molteni", "antuono")),
    _P("relaxation", "auto", "-", str, "settle the fluid particles before t = 0, walls fixed; "
       "auto = on for a random layout or jitter > 0", choices=("auto", "none", "on")),
    _P("relaxation_iterations", 500, "-", int, "most relaxation iterations",
       1, 100_000),
    _P("layout", "lattice", "-", str, "initial particle layout (lattice = isotropic; the "
       "others are the thesis's)", choices=LAYOUTS),
    _P("jitter", 0.0, "-", float, "random displacement of each initial fluid particle / "
       "spacing", 0.0, 0.5),
    _P("seed", 0, "-", int, "seed for the random layout and the jitter", 0, 2**32 - 1),
    _P("profile_bins", None, "-", int, "bins of the velocity profile across y or along r (null "
       "= from particles across)", 2, 10_000, nullable=True),
    _P("density_tolerance", 0.1, "-", float, "diverged when max |rho/rho0 - 1| exceeds this",
       0.0, 10.0, exclusive_minimum=True),
    _P("speed_bound", 10.0, "-", float, "diverged when a particle speed exceeds this x the "
       "reference speed",
       1.0, 1e9),
    _P("clumping_spacing", 0.5, "-", float, "clumped (recorded, the run goes on) when the "
       "closest two fluid particles come nearer than this x the spacing dx (sph.solver)",
       0.0, 1.0, exclusive_minimum=True),
    _P("neighbour_skin", None, "-", float, "Verlet-list skin / particle spacing (null = 0.5 in "
       "2D, 0.25 in 3D)", 0.0, 5.0, nullable=True),
    _P("threads", 1, "-", int, "threads for the particle loops", 1, 256, physics=False),
    _P("max_memory_mb", None, "MB", float, "refuse the case if its memory estimate exceeds "
       "this (null = the memory available here)",
       0.0, 1e12, exclusive_minimum=True, nullable=True, physics=False),
    _P("max_steps", 100_000_000, "-", int, "refuse the case if it needs more time steps",
       1, 1e9, physics=False),
    _P("max_cpu_hours", 1000.0, "h", float, "refuse the case if its estimated single-thread "
       "time exceeds this", 0.0, 1e9,
       exclusive_minimum=True, physics=False),
]}


def defaults() -> dict[str, Any]:
    return {name: p.default for name, p in PARAMETERS.items()}


def validate(params: dict[str, Any] | None) -> dict[str, Any]:
    """Return a complete, checked copy of ``params`` (defaults filled in).

    Raises ParameterError naming the parameter, the value and what is allowed.
    """
    params = dict(params or {})
    unknown = sorted(set(params) - set(PARAMETERS))
    if unknown:
        raise ParameterError(unknown[0], params[unknown[0]],
                             "a known parameter name (see `python -m sph params`)")
    checked = {name: p.check(params.get(name, p.default)) for name, p in PARAMETERS.items()}
    if checked["output_interval"] > checked["t_end"]:
        raise ParameterError("output_interval", checked["output_interval"],
                             f"a number <= t_end ({checked['t_end']:g} s)")
    outputs = checked["t_end"] / checked["output_interval"]
    if abs(outputs - round(outputs)) > 1e-9 * outputs:  # refused, not silently cut short
        low, high = math.floor(outputs), math.ceil(outputs)
        raise ParameterError("t_end", checked["t_end"], "a whole multiple of output_interval "
                             f"({checked['output_interval']:g} s), e.g. "
                             f"{low * checked['output_interval']:.10g} or "
                             f"{high * checked['output_interval']:.10g} s (or change "
                             "output_interval)")
    if checked["length_ratio"] == 0 and checked["particles_across"] is None:
        raise ParameterError("length_ratio", 0.0, "> 0 when particles is given; the shortest "
                             "segment (length_ratio 0) needs particles_across")
    if checked["smoothing_length"] is not None and params.get("h_over_dx") is not None:
        raise ParameterError("h_over_dx", params["h_over_dx"],
                             "null when smoothing_length is given (set only one)")
    if checked["particles_across"] is not None:
        if params.get("particles") is not None:
            raise ParameterError("particles", params["particles"],
                                 "absent or null when particles_across is given (set only one)")
        checked["particles"] = None
    elif checked["particles"] is None:
        raise ParameterError("particles", None, "an integer >= 4 unless particles_across is given")
    _check_pulse(checked)
    return checked


PULSE_PARAMETERS = ("pulse_amplitude", "pulse_mean", "pulse_harmonics")
HARMONICS_FORMAT = ("comma-separated amplitude:phase_degrees pairs of finite numbers for "
                    "harmonics k = 2, 3, ..., amplitudes >= 0, e.g. '0.5:30,0.2:-60' (or '')")


def pulse_harmonics(text: str) -> tuple[tuple[float, float], ...]:
    """The harmonics k = 2, 3, ... of ``pulse_harmonics``: ((amplitude / S, phase in
    degrees), ...); ParameterError if the text is not HARMONICS_FORMAT."""
    harmonics = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        amplitude, colon, phase = item.partition(":")
        try:
            pair = (float(amplitude), float(phase))
        except ValueError:
            pair = None
        if not colon or pair is None or not all(map(math.isfinite, pair)) or pair[0] < 0:
            raise ParameterError("pulse_harmonics", text, HARMONICS_FORMAT)
        harmonics.append(pair)
    if text.strip() and not harmonics:
        raise ParameterError("pulse_harmonics", text, HARMONICS_FORMAT)
    return tuple(harmonics)


def _check_pulse(p: dict[str, Any]) -> None:
    """A pulsatile driving needs its frequency (womersley), well-formed harmonics and a part
    that is not zero."""
    harmonics = pulse_harmonics(p["pulse_harmonics"])
    if p["womersley"] is None:
        for name in PULSE_PARAMETERS:
            if p[name] != PARAMETERS[name].default:
                raise ParameterError(name, p[name], f"{json.dumps(PARAMETERS[name].default)} "
                                     "(its default) or absent unless womersley is given (a "
                                     "pulsatile driving needs its frequency)")
        return
    if p["pulse_mean"] == 0 and p["pulse_amplitude"] == 0 and not any(a for a, _ in harmonics):
        raise ParameterError("pulse_amplitude", 0.0, "> 0 when pulse_mean is 0 and "
                             "pulse_harmonics has no amplitude (the driving would be zero)")


def parameter_hash(params: dict[str, Any]) -> str:
    """Short stable hash of the physics parameters (not of threads)."""
    physics = {k: v for k, v in params.items() if PARAMETERS[k].physics}
    text = json.dumps(physics, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def json_schema() -> dict[str, Any]:
    """JSON schema (draft 7) of one case's parameters, generated from the table."""
    props = {}
    for p in PARAMETERS.values():
        kind = {float: "number", int: "integer", str: "string", bool: "boolean"}[p.kind]
        prop: dict[str, Any] = {"description": f"{p.meaning} [{p.unit}]",
                                "type": [kind, "null"] if p.nullable else kind}
        if p.choices:
            prop["enum"] = list(p.choices) + ([None] if p.nullable else [])
        if p.minimum is not None:
            prop["exclusiveMinimum" if p.exclusive_minimum else "minimum"] = p.minimum
        if p.maximum is not None:
            prop["maximum"] = p.maximum
        if p.default is not None:
            prop["default"] = p.default
        props[p.name] = prop
    return {"$schema": "http://json-schema.org/draft-07/schema#", "type": "object",
            "properties": props, "additionalProperties": False}


def describe() -> str:
    """Human-readable table for ``python -m sph params``."""
    rows = [("name", "default", "unit", "allowed", "meaning")]
    for p in PARAMETERS.values():
        default = "derived" if p.default is None else str(p.default).lower() \
            if isinstance(p.default, bool) else str(p.default)
        rows.append((p.name, default, p.unit, p.allowed(), p.meaning))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join(f"{r[0]:<{widths[0]}}  {r[1]:<{widths[1]}}  {r[2]:<{widths[2]}}  "
                     f"{r[4]}  [{r[3]}]" for r in rows)
