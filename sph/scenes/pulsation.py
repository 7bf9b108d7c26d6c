"""Pulsatile driving of the walled scenes: a body force (poiseuille, pipe) or the moving wall's
speed (couette) that is a waveform in time, declared once here. Not a scene itself.

With ``womersley`` = alpha given, the driving is S w(t),

    w(t) = pulse_mean + pulse_amplitude cos(omega t) + sum_k a_k cos(k omega t + phi_k)

(k = 2, 3, ... from ``pulse_harmonics``), omega = nu alpha^2 / L^2 with L = D / 2 (the pipe
radius, the channel half-width, the Couette half-gap), and S the scene's steady driving: its
body force from v0, body_force and forcing, or the Couette wall speed v0. The solver core sees
only ``Scene.driving(t)``: the body force per axis at t and the factor of the moving walls'
surface velocity with its rate (sph.integrator.System.drive).

The choices, each made once here:

* reference speed (c0 = sound_speed_factor x it, speed_bound, error_max): the largest
  centre-line speed of the periodic (long-time) state, S (|m| G_0 + sum_k |a_k| |G(k omega)|)
  with G the centre-line transfer function of the channel or the pipe (the exact largest for
  one harmonic, a bound with several); for Couette the largest wall speed S sum |parts|.
  Particles do exceed it a little: the Stokes layer's near-wall overshoot (Richardson's
  annular effect) and the start from rest reached 1.12 x it (pure oscillation, alpha 4-20,
  channel and pipe: the Mach number stays at 0.11 at the default sound_speed_factor).
* time step: the period of the driving's highest harmonic bounds it
  (sph.integrator.stable_time_step).
* error_l2: normalised by the largest L2 norm of the exact velocity at the particles over
  the driving period that contains the output (sph.analytic.pulsatile.peak_rms), so that it
  stays meaningful where the flow reverses and its instantaneous norm passes through zero.
* wall shear stress from the particles: the integral momentum balance of the force pass,
  tau_w / rho = (A / P) (F(t) - <a_x>), <a_x> the mass-weighted mean x acceleration of the
  fluid at that pass. Fluid-fluid pair forces cancel in the sum (the pressure and viscous
  pair terms are antisymmetric, their corrections symmetric), so m <a_x> - m F is the force
  of the walls on the fluid; A is the cross-section (per unit depth in 2D), P the wetted
  perimeter; the mean over all walls (the resting and the moving one for couette).
* flux from the particles: cross-section x mass-weighted mean velocity, against the exact
  (continuum) flux. It carries the particles' quadrature: on the pipe's rings the midpoint
  rule overstates a parabola's flux by (dx/R)^2 / 2 (tests/test_pipe.py), which dominates the
  flux amplitude error where the flow is quasi-steady (+1.1 % at alpha 1, 12 across) and not
  at alpha >= 4, where the oscillating profile is flat in the core (-0.04 % at 20 across).
* amplitude and phase: ``harmonic_fit`` over the last full period of the outputs, of the SPH
  series and of the exact series at the same times (``summary``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..params import ParameterError, pulse_harmonics

#: particles closer to the centre line (axis) than this x dx give the centre-line velocity:
#: the two middle rows (or the middle row) of the channel, the innermost ring of the pipe
CENTRE_BAND = 0.75
#: |kappa L| beyond which 1 / I0 and 1 / cosh are below 1e-12 and taken as 0
LARGE_ARGUMENT = 40.0


@dataclass(frozen=True)
class Pulse:
    """w(t) = mean + sum_k amplitude_k cos(k omega t + phase_k), k = 1, 2, ... (phases in
    radians), the waveform of the driving per unit of the steady one S."""
    omega: float
    mean: float
    harmonics: tuple  # ((amplitude, phase), ...) for k = 1, 2, ...

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def shortest_period(self) -> float:
        """The period of the highest harmonic with an amplitude (the fundamental's if none)."""
        highest = max((k for k, (a, _) in enumerate(self.harmonics, 1) if a != 0), default=1)
        return self.period / highest

    @property
    def peak(self) -> float:
        """|mean| + sum |amplitude_k|: a bound of |w| (reached with one harmonic)."""
        return abs(self.mean) + sum(abs(a) for a, _ in self.harmonics)

    def _parts(self):
        return [(k * self.omega, a, phase) for k, (a, phase) in enumerate(self.harmonics, 1)]

    def factor(self, t: float) -> float:
        return self.mean + sum(a * math.cos(w * t + phase) for w, a, phase in self._parts())

    def rate(self, t: float) -> float:
        """dw/dt."""
        return -sum(a * w * math.sin(w * t + phase) for w, a, phase in self._parts())

    def integral(self, t: float) -> float:
        """int_0^t w dt."""
        return self.mean * t + sum(a / w * (math.sin(w * t + phase) - math.sin(phase))
                                   for w, a, phase in self._parts())

    def waveform(self, scale: float):
        """The sph.analytic Waveform of S w(t), S = ``scale``."""
        from ..analytic.pulsatile import Waveform

        return Waveform(scale * self.mean, self.omega,
                        tuple((scale * a, phase) for a, phase in self.harmonics))


def pulse(p: dict) -> Pulse | None:
    """The case's waveform, or None for a steady driving (womersley null)."""
    if p["womersley"] is None:
        return None
    half = p["diameter"] / 2
    omega = p["viscosity"] * p["womersley"] ** 2 / half**2
    harmonics = ((p["pulse_amplitude"], 0.0),) + tuple(
        (a, math.radians(phase)) for a, phase in pulse_harmonics(p["pulse_harmonics"]))
    return Pulse(omega, p["pulse_mean"], harmonics)


# ---- centre-line transfer functions of the periodic state (numpy only: planning needs no scipy)
def _kappa(omega: float, nu: float) -> complex:
    return complex(np.sqrt(1j * omega / nu))


def channel_centre_gain(omega: float, half_width: float, nu: float) -> complex:
    """u(0) / F^ of the channel's periodic state at angular frequency omega > 0:
    (1 - 1 / cosh(kappa d)) / (i omega) (Uchida 1956; sph.analytic.pulsatile_channel)."""
    z = _kappa(omega, nu) * half_width
    sech = 0.0 if abs(z) > LARGE_ARGUMENT else 2.0 * np.exp(-z) / (1.0 + np.exp(-2.0 * z))
    return (1.0 - sech) / (1j * omega)


def pipe_centre_gain(omega: float, radius: float, nu: float) -> complex:
    """u(0) / F^ of Womersley's periodic state: (1 - 1 / I0(kappa R)) / (i omega), I0 from its
    power series (at |kappa R| <= 40 its largest term is ~1e15 against |I0| ~ 1e12: 1e-13
    relative; beyond, 1 / |I0| < 1e-11 is taken as 0)."""
    z = _kappa(omega, nu) * radius
    if abs(z) > LARGE_ARGUMENT:
        return 1.0 / (1j * omega)
    quarter, term, total, m = z * z / 4.0, 1.0 + 0j, 1.0 + 0j, 0
    while m < 2 * LARGE_ARGUMENT or abs(term) > 1e-17 * abs(total):
        m += 1
        term *= quarter / (m * m)
        total += term
    return (1.0 - 1.0 / total) / (1j * omega)


def centreline_peak(shape: Pulse, scale: float, steady_gain: float,
                    gain: Callable[[float], complex]) -> float:
    """|S| (|mean| G_0 + sum_k |a_k| |G(k omega)|): the largest centre-line speed of the
    periodic state (exact for one harmonic, an upper bound with several)."""
    return abs(scale) * (abs(shape.mean) * steady_gain + sum(
        abs(a) * abs(gain(w)) for w, a, _ in shape._parts()))


def driven_geometry(p: dict, force: tuple, reference_speed: float) -> dict:
    """What a pulsatile case adds to the geometry: the period and the largest body force
    over it (both bound the time step), the reference speed; refuses a zero driving."""
    shape = pulse(p)
    if not reference_speed > 0:
        name = "body_force" if p["body_force"] is not None else "v0"
        raise ParameterError(name, p[name], "a nonzero steady driving S when womersley is given "
                             "(the pulsatile driving is S times the waveform)")
    return dict(driving_period=shape.period, shortest_driving_period=shape.shortest_period,
                reference_speed=reference_speed,
                peak_body_force=tuple(abs(f) * shape.peak for f in force))


# ---- what the core calls: the driving at time t
def body_force_driving(shape: Pulse, force: tuple):
    """Scene.driving of a body-force-driven scene with walls at rest: t -> (S w(t) per axis,
    wall velocity factor 1, its rate 0)."""
    def driving(t):
        w = shape.factor(t)
        return tuple(f * w for f in force), 1.0, 0.0
    return driving


def wall_driving(shape: Pulse, dim: int):
    """Scene.driving of a wall-driven scene: no body force, the walls' surface velocity (the
    scene's wall_velocity, at S) times w(t), accelerating at S dw/dt."""
    zero = (0.0,) * dim

    def driving(t):
        return zero, shape.factor(t), shape.rate(t)
    return driving


class PeakNorm:
    """Scene.error_norm: max over the driving period [k T, (k + 1) T] that contains t of
    sqrt(sum_i |u_exact(x_i, s)|^2) over the particles (sph.analytic.pulsatile.peak_rms),
    from the distinct cross-section coordinates of the particles, cached per period."""

    SOURCE = ("the largest L2 norm of the exact velocity at the fluid particles over the "
              "driving period that contains the output (sph.analytic.pulsatile.peak_rms)")

    def __init__(self, exact_x: Callable, section: Callable, dx: float, period: float):
        self.exact_x, self.section, self.dx, self.period = exact_x, section, dx, period
        self.cache = {}

    def __call__(self, pos: np.ndarray, t: float) -> float:
        from ..analytic.pulsatile import peak_rms

        k = math.floor(t / self.period * (1 + 1e-12))
        # rows move along the flow only: their coordinates agree to round-off
        rounded = np.round(self.section(pos) / self.dx, 9) * self.dx
        where, counts = np.unique(rounded, return_counts=True)
        key = (k, where.tobytes(), counts.tobytes())
        if key not in self.cache:
            self.cache[key] = peak_rms(lambda s: self.exact_x(where, s), counts,
                                       k * self.period, self.period)
        return self.cache[key]


def flow_measures(shape: Pulse, force_x: float, area: float, perimeter: float, dim: int,
                  section: Callable, distance: Callable, dx: float, exact_x: Callable,
                  flux_exact: Callable, stress_exact: Callable) -> dict:
    """Scene fields extra_measures, rate_measures, extra_variables: the flux, the centre-line
    velocity and the mean wall shear stress, each beside its exact value.
    ``exact_x(coordinates, t)`` is the exact x velocity at the cross-section coordinates
    ``section(pos)`` (y or r), ``distance(pos)`` the distance from the centre line,
    ``flux_exact(t)`` and ``stress_exact(t)`` the exact flux and mean wall stress / rho."""
    def extra(pos, vel, mass, t):
        near = distance(pos) < CENTRE_BAND * dx
        sampled = exact_x(section(pos), t)
        return {"flux": area * float(np.sum(mass * vel[:, 0]) / np.sum(mass)),
                "flux_exact": float(flux_exact(t)),
                "flux_sampled_exact": area * float(np.sum(mass * sampled) / np.sum(mass)),
                "centreline_velocity": float(vel[near, 0].mean()),
                "centreline_velocity_exact": float(np.mean(exact_x(section(pos[near]), t)))}

    def rate(pos, vel, mass, acc, t):
        mean_acc = float(np.sum(mass * acc[:, 0]) / np.sum(mass))
        # the exact acceleration through the same mass-weighted mean (central difference)
        eps = SAMPLED_RATE_STEP * shape.period
        coordinates = section(pos)
        exact_acc = (exact_x(coordinates, t + eps) - exact_x(coordinates, t - eps)) / (2 * eps)
        mean_exact = float(np.sum(mass * exact_acc) / np.sum(mass))
        driving = force_x * shape.factor(t)
        return {"wall_shear_stress": area / perimeter * (driving - mean_acc),
                "wall_shear_stress_exact": float(stress_exact(t)),
                "wall_shear_stress_sampled_exact": area / perimeter * (driving - mean_exact)}

    flux_units = "m3 s-1" if dim == 3 else "m2 s-1"
    per = "" if dim == 3 else " per unit depth"
    variables = {
        "flux": (flux_units, f"volume flux{per} from the particles: cross-section x "
                 "mass-weighted mean x velocity"),
        "flux_exact": (flux_units, f"exact volume flux{per} (series from rest)"),
        "centreline_velocity": ("m s-1", f"mean x velocity of the fluid particles within "
                                f"{CENTRE_BAND:g} dx of the centre line"),
        "centreline_velocity_exact": ("m s-1", "exact x velocity averaged over the same "
                                      "particles"),
        "wall_shear_stress": ("m2 s-2", "mean wall shear stress / density from the particles: "
                              "(cross-section / wetted perimeter) x (body force - mass-weighted "
                              "mean x acceleration of the force pass)"),
        "wall_shear_stress_exact": ("m2 s-2", "exact mean wall shear stress / density, "
                                    "-nu du/dn at the walls (series from rest)"),
        "flux_sampled_exact": (flux_units, f"exact volume flux{per} through the particles' "
                               "own quadrature: cross-section x mass-weighted mean of the exact "
                               "x velocity at the particles"),
        "wall_shear_stress_sampled_exact": ("m2 s-2", "the momentum balance's wall stress / "
                                            "density of the exact flow through the particles' "
                                            "own quadrature (its mass-weighted mean "
                                            "acceleration)"),
    }
    return dict(extra_measures=extra, rate_measures=rate, extra_variables=variables)


FITTED = ("flux", "centreline_velocity", "wall_shear_stress")
#: the measures built on mass-weighted means (a midpoint quadrature over the particle rows,
#: O(dx^2) off the area integral: measured, alpha 4 pure oscillation, the exact flux through
#: it is 0.70 % / 0.17 % above the analytic one at 10 / 20 across in the channel, 0.51 % at
#: 20 in the pipe), fitted also against the exact flow through the same quadrature
SAMPLED = ("flux", "wall_shear_stress")
#: central-difference step of the exact acceleration, in periods
SAMPLED_RATE_STEP = 1e-5


def summary(shape: Pulse, units: dict):
    """Scene.summarise: after the run, over its last full period of outputs, the largest
    error_l2 and, for each series of FITTED it recorded, amplitude and phase (degrees, the
    driving's cos(omega t) at 0) of the SPH and of the exact series by harmonic_fit, their
    ratio - 1 and difference. NaN where the outputs do not cover a period with 3 samples."""
    attributes = {"driving_period": shape.period, "driving_angular_frequency": shape.omega}

    def summarise(records: list) -> dict:
        from ..analytic.pulsatile import harmonic_fit

        out = dict(attributes, last_period_start=math.nan, error_l2_last_period=math.nan)
        names = [n for n in FITTED if records and n in records[0]]
        for name in names:
            for key in ("amplitude", "amplitude_exact", "amplitude_error", "phase",
                        "phase_exact", "phase_error"):
                out[f"{name}_{key}"] = math.nan
        t = np.array([r["simulated_time"] for r in records])
        if len(t) < 2 or t[-1] - t[0] < shape.period * (1 - 1e-9):
            return out
        last = t >= t[-1] - shape.period * (1 + 1e-12)
        if last.sum() < 3:
            return out
        out.update(last_period_start=float(t[-1] - shape.period),
                   error_l2_last_period=float(max(r["error_l2"] for r, x in zip(records, last)
                                                  if x)))
        for name in names:
            fits = [harmonic_fit(t, [r[key] for r in records], shape.omega)
                    for key in (name, f"{name}_exact")]
            (_, amplitude, phase), (_, exact_amplitude, exact_phase) = fits
            difference = math.degrees(math.remainder(phase - exact_phase, 2 * math.pi))
            out.update({f"{name}_amplitude": amplitude, f"{name}_amplitude_exact": exact_amplitude,
                        f"{name}_amplitude_error": amplitude / exact_amplitude - 1,
                        f"{name}_phase": math.degrees(phase),
                        f"{name}_phase_exact": math.degrees(exact_phase),
                        f"{name}_phase_error": difference})
            if name in SAMPLED and f"{name}_sampled_exact" in records[0]:
                _, sampled_amplitude, sampled_phase = harmonic_fit(
                    t, [r[f"{name}_sampled_exact"] for r in records], shape.omega)
                out.update({
                    f"{name}_quadrature_bias": sampled_amplitude / exact_amplitude - 1,
                    f"{name}_amplitude_error_sampled": amplitude / sampled_amplitude - 1,
                    f"{name}_phase_error_sampled": math.degrees(
                        math.remainder(phase - sampled_phase, 2 * math.pi))})
        return out

    attribute_units = {"driving_period": "s", "driving_angular_frequency": "rad s-1",
                       "last_period_start": "s"}
    for name in FITTED:
        if name in units:
            attribute_units.update({f"{name}_amplitude": units[name],
                                    f"{name}_amplitude_exact": units[name],
                                    f"{name}_phase": "degree", f"{name}_phase_exact": "degree",
                                    f"{name}_phase_error": "degree"})
            if name in SAMPLED:
                attribute_units[f"{name}_phase_error_sampled"] = "degree"
    return dict(summarise=summarise, attribute_units=attribute_units)


def scene_fields(shape: Pulse, driving: Callable, exact_x: Callable, section: Callable,
                 dx: float, measures: dict | None = None) -> dict:
    """The Scene fields of a pulsatile case: its driving, the error_l2 normaliser, the
    measures (flow_measures) and the summary after the run."""
    fields = dict(driving=driving, error_norm=PeakNorm(exact_x, section, dx, shape.period),
                  error_norm_source=PeakNorm.SOURCE)
    units = {}
    if measures:
        fields.update(measures)
        units = {name: unit for name, (unit, _) in measures["extra_variables"].items()}
    fields.update(summary(shape, units))
    return fields
