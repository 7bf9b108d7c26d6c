"""Pulsatile driving, shared by the pulsatile exact solutions from rest (channel, pipe, gap).

Source: Womersley (1955), J. Physiol. 127, 553-563 (harmonic driving, alpha = R sqrt(omega/nu)).

A waveform is F(t) = F_s + sum_k F_k cos(k omega t + phi_k), k = 1, 2, ... (a body force for
``pulsatile_channel`` and ``pulsatile_pipe``, the moving wall's speed for ``oscillating_couette``).

Method of the three flows. Each eigenmode phi_n of the cross-section (Laplacian eigenvalue
-mu_n^2, decay rate lambda_n = nu mu_n^2) with the expansion 1 = sum_n b_n phi_n obeys
c_n' = -lambda_n c_n + b_n F(t), c_n(0) = 0, so for F = Re[F^ e^{i w t}]

    c_n(t) = b_n Re[F^ (e^{i w t} - e^{-lambda_n t}) / (lambda_n + i w)]

(w = 0: b_n F (1 - e^{-lambda_n t}) / lambda_n). The e^{i w t} part summed over n is the periodic
(long-time) solution, which each module evaluates in closed form (its mode sum converges only
like b_n / lambda_n); the rest is the decaying transient -sum_n b_n a_n(t) phi_n with

    a_n(t) = e^{-lambda_n t} [F_mean / lambda_n + sum_k Re(F^_k / (lambda_n + i k omega))]

which converges fast for t > 0 and is summed by ``transient`` with the adaptive truncation of
``sph.analytic._series`` (at t = 0 it cancels the periodic profile, so small t needs many terms:
~1000 at nu t / L^2 = 1e-6). Each dropped term is below 1e-12 of the quantity's scale; their
tail was measured below 1e-11 of it (4e-12 for the flux at nu t / L^2 = 1e-4).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._series import truncated_sum


@dataclass(frozen=True)
class Waveform:
    """F(t) = steady + sum_k amplitude_k cos(k omega t + phase_k), k = 1, 2, ...

    ``harmonics`` lists (amplitude, phase) for k = 1, 2, ... in order (phase in radians;
    amplitude 0 skips a harmonic). omega = 0 makes every harmonic a constant cos(phase_k):
    the start-up flow of a steady force. ``waveform(t)`` evaluates F (numpy broadcasting).
    ``harmonic_fit(t, samples, omega, harmonics=K)`` gives the parts of a measured waveform.
    """

    steady: float
    omega: float = 0.0
    harmonics: tuple = ()

    def __post_init__(self):
        harmonics = tuple((float(a), float(p)) for a, p in self.harmonics)
        object.__setattr__(self, "harmonics", harmonics)
        values = (self.steady, self.omega) + sum(harmonics, ())
        if not all(math.isfinite(v) for v in values) or self.omega < 0:
            raise ValueError(f"waveform needs finite values and omega >= 0, got {self}")

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        value = np.full(t.shape, float(self.steady))
        for k, (amplitude, phase) in enumerate(self.harmonics, start=1):
            value = value + amplitude * np.cos(k * self.omega * t + phase)
        return value[()]

    @property
    def period(self) -> float:
        """2 pi / omega (inf for omega = 0)."""
        return 2.0 * np.pi / self.omega if self.omega > 0 else math.inf

    @property
    def mean(self) -> float:
        """The time-constant part (omega = 0: steady + sum_k amplitude_k cos(phase_k))."""
        if self.omega > 0:
            return float(self.steady)
        return float(self.steady + sum(a * np.cos(p) for a, p in self.harmonics))

    def oscillating(self):
        """(k omega, complex amplitude F_k e^{i phi_k}) arrays of the harmonics with omega > 0."""
        if self.omega == 0:
            return np.zeros(0), np.zeros(0, dtype=complex)
        pairs = [(k * self.omega, a * np.exp(1j * p))
                 for k, (a, p) in enumerate(self.harmonics, start=1) if a != 0]
        return (np.array([w for w, _ in pairs], dtype=float),
                np.array([c for _, c in pairs], dtype=complex))


def womersley_number(length, omega, nu):
    """alpha = L sqrt(omega / nu) (L the pipe radius or the channel half-width)."""
    return length * np.sqrt(np.asarray(omega, dtype=float) / nu)


def angular_frequency(alpha, length, nu):
    """omega = nu alpha^2 / L^2, the inverse of ``womersley_number``."""
    return nu * np.asarray(alpha, dtype=float) ** 2 / length**2


def response_scale(waveform: Waveform, rate):
    """|F_mean| / lambda + sum_k |F^_k| / |lambda + i k omega|: the response of the slowest
    mode (rate lambda) per unit b_n, the velocity scale the truncation tolerance refers to."""
    omegas, amplitudes = waveform.oscillating()
    return abs(waveform.mean) / rate + float(np.sum(np.abs(amplitudes / (rate + 1j * omegas))))


def harmonic_sum(t, waveform: Waveform, steady_gain, gain):
    """mean steady_gain + Re sum_k F^_k gain_k e^{i k omega t}: the periodic state of a linear
    response with transfer function ``gain`` (gain_k its value at k omega, shape (..., K) for
    points and a scalar t, shape (K,) for a scalar quantity and t an array of times)."""
    omegas, amplitudes = waveform.oscillating()
    t = np.asarray(t, dtype=float)
    phasors = amplitudes * np.exp(1j * np.multiply.outer(t, omegas))
    if t.ndim == 0:
        return waveform.mean * steady_gain + np.real(np.asarray(gain) @ phasors)
    return waveform.mean * steady_gain + np.real(phasors @ np.asarray(gain))


def transient(t, waveform: Waveform, rate, coefficient, scale, max_terms, name,
              shapes=None, points=None, envelope=None):
    """sum_n coefficient(n) a_n(t) [shapes(points, n)], n = 0, 1, ... (see the module docstring).

    ``rate(n)`` gives lambda_n (1/s), ``coefficient(n)`` b_n times the mode's value of the
    quantity (a centre-line value, a flux, a wall derivative). Without ``shapes``, t may be an
    array (t > 0) and the result has its shape; with ``shapes`` (the mode shapes at the points,
    shape points.shape + (len(n),), |phi_n| <= 1) t is a scalar and the result has the points'
    shape. Terms are summed while their bound is above 1e-12 ``scale``; ``envelope(n)``, if
    given, replaces |coefficient(n)| in the bound (it must decrease where coefficients vanish,
    e.g. every other mode, or the first zero would end the sum).
    """
    t = np.asarray(t, dtype=float)
    mean = waveform.mean
    omegas, amplitudes = waveform.oscillating()
    t_min = float(t.min())

    def amplitude(n):
        lam = rate(n)
        static = mean / lam + np.real(amplitudes[:, None] / (lam + 1j * omegas[:, None])).sum(0)
        return static * np.exp(-np.multiply.outer(t, lam))

    def bound(n):
        lam = rate(n)
        static = abs(mean) / lam + np.abs(amplitudes[:, None] / (lam + 1j * omegas[:, None])).sum(0)
        size = np.abs(coefficient(n)) if envelope is None else envelope(n)
        return size * static * np.exp(-lam * t_min)

    if shapes is None:
        def term(n):
            return amplitude(n) @ coefficient(n)
        shape = t.shape
    else:
        def term(n):
            return np.tensordot(shapes(points, n), coefficient(n) * amplitude(n),
                                axes=([-1], [0]))
        shape = np.shape(points)
    return truncated_sum(shape, term, bound, scale, max_terms, name)


def from_rest(t, periodic, transient_part, at_rest=0.0):
    """periodic(t) - transient_part(t) for an array of times t > 0, ``at_rest`` at t = 0 (where
    the transient series converges only algebraically); t < 0 is refused."""
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("t < 0: the flow starts from rest at t = 0")
    value = np.full(t.shape, float(at_rest))
    later = t > 0
    if later.any():
        value[later] = periodic(t[later]) - transient_part(t[later])
    return value[()]


def harmonic_fit(t, signal, omega, harmonics=1):
    """(mean, amplitude, phase) of signal ~ mean + sum_k amplitude_k cos(k omega t + phase_k)
    by least squares over the last full period 2 pi / omega of the samples (t ascending).

    The first ``harmonics`` harmonics are fitted together (so higher harmonics present in the
    signal do not leak into the first on a non-uniform sampling); amplitude and phase are floats
    for harmonics = 1, arrays (k = 1..harmonics) otherwise. The phase is in (-pi, pi] with the
    Waveform's convention, so a response that lags by 90 degrees has phase_force - pi/2.
    """
    t, signal = np.asarray(t, dtype=float), np.asarray(signal, dtype=float)
    if omega <= 0:
        raise ValueError(f"omega = {omega}: needs a positive angular frequency")
    period = 2.0 * np.pi / omega
    if t[-1] - t[0] < period * (1 - 1e-9):
        raise ValueError(f"samples span {t[-1] - t[0]:g} s, less than a period ({period:g} s)")
    last = t >= t[-1] - period * (1 + 1e-12)
    t, signal = t[last], signal[last]
    if t.size < 2 * harmonics + 1:
        raise ValueError(f"{t.size} samples in the last period: too few for {harmonics} harmonics")
    k = np.arange(1, harmonics + 1)
    phase = np.multiply.outer(t, k) * omega
    design = np.column_stack([np.ones_like(t), np.cos(phase), np.sin(phase)])
    fit = np.linalg.lstsq(design, signal, rcond=None)[0]
    a, b = fit[1:harmonics + 1], fit[harmonics + 1:]
    amplitude, phases = np.hypot(a, b), np.arctan2(-b, a)
    if harmonics == 1:
        return float(fit[0]), float(amplitude[0]), float(phases[0])
    return float(fit[0]), amplitude, phases


def peak_rms(field, weights, t_start, period, samples=128):
    """max over t in [t_start, t_start + period] of sqrt(sum_i w_i field(t)_i^2) (weights summing
    to 1: quadrature weights of a profile grid, or particle masses / their total).

    The normaliser of error_l2 for a flow that reverses: the instantaneous norm of the exact
    field passes near 0 twice a period, this one does not. The largest of ``samples`` equally
    spaced times is refined by a bounded scalar search between its neighbours.
    """
    weights = np.asarray(weights, dtype=float)

    def rms(t):
        return float(np.sqrt(np.sum(weights * np.asarray(field(t), dtype=float) ** 2)))

    if not math.isfinite(period):
        return rms(t_start)
    step = period / samples
    times = t_start + step * np.arange(samples + 1)
    values = np.array([rms(t) for t in times])
    best = int(np.argmax(values))
    low, high = times[max(best - 1, 0)], times[min(best + 1, samples)]
    from scipy.optimize import minimize_scalar  # 0.2 s to import: only where a case asks

    refined = minimize_scalar(lambda t: -rms(t), bounds=(low, high), method="bounded",
                              options=dict(xatol=1e-6 * step))
    return max(float(values[best]), -float(refined.fun))
