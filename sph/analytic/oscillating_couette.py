"""Couette flow from rest with an oscillating wall: Stokes' second problem in a finite gap.

Source: Stokes (1851), Trans. Camb. Phil. Soc. 9, 8-106 (the oscillating plate); finite gap and
series from rest as in sph.analytic.pulsatile.

Fluid at rest in y in [-d, d] until t = 0; the wall at y = -d stays at rest, the wall at y = +d
moves along x from t = 0 at U(t) = U_s + sum_k U_k cos(k omega t + phi_k) (``pulsatile.Waveform``),
so u_t = nu u_yy, u(-d, t) = 0, u(d, t) = U(t). With D = 2d, s = (y + d) / D and
kappa_k = sqrt(i k omega / nu) the periodic state is

    u_p = U_s s + sum_k Re[ U^_k sinh(kappa_k (y + d)) / sinh(kappa_k D) e^{i k omega t} ]

(U^_k = U_k e^{i phi_k}; the ratio as e^{-kappa (d - y)} expm1(-2 kappa (y + d)) /
expm1(-2 kappa D), stable for any alpha = d sqrt(omega / nu)). Projecting u_t = nu u_yy on
sin(n pi s) gives c_n' = -lambda_n c_n + b_n U(t) with lambda_n = nu n^2 pi^2 / D^2 and
b_n = lambda_n 2 (-1)^{n+1} / (n pi), so from rest u = u_p - sum_{n>=1} b_n a_n(t) sin(n pi s)
(a_n of sph.analytic.pulsatile). A constant U (omega = 0 or no harmonics) gives
sph.analytic.couette.

Wall shear stress at each wall: tau_w / rho = -nu du/dn (n the fluid's outward normal), the
x-force per unit area and unit density the fluid exerts on that wall: nu u_y(-d) on the resting
wall, -nu u_y(d) on the moving one (m^2/s^2; multiply by rho for Pa). Balance per unit depth:
dQ/dt = -(tau_lower + tau_upper) / rho.
"""
from __future__ import annotations

import numpy as np

from . import pulsatile
from .pulsatile import Waveform

# Velocity terms decay only like 1/n and the wall stress's not at all before the exponential, as
# in sph.analytic.couette: this cap covers nu t / D^2 >= ~4e-11 (beyond it the sum warns).
MAX_TERMS = 200_000


def _kappa(omegas, nu):
    return np.sqrt(1j * omegas / nu)


def _rates(n, half_gap, nu):
    mu = (n + 1.0) * np.pi / (2.0 * half_gap)  # mode n + 1 >= 1
    return mu, nu * mu**2


def _b(n, half_gap, nu):
    lam = _rates(n, half_gap, nu)[1]
    return lam * 2.0 * np.where(n % 2 == 0, 1.0, -1.0) / ((n + 1.0) * np.pi)  # (-1)^{(n+1)+1}


def _speed_scale(waveform):
    omegas, amplitudes = waveform.oscillating()
    return abs(waveform.mean) + float(np.abs(amplitudes).sum())


def quasi_steady_velocity(y, t, half_gap, nu, wall: Waveform):
    """U(t) (y + d) / (2d): the linear Couette profile of the instantaneous wall speed."""
    y = np.asarray(y, dtype=float)
    return wall(t) * (y + half_gap) / (2.0 * half_gap)


def periodic_velocity(y, t, half_gap, nu, wall: Waveform):
    """The periodic state u_p(y, t) in closed form (broadcasting over y; t scalar)."""
    y = np.asarray(y, dtype=float)
    omegas, _ = wall.oscillating()
    kappa = _kappa(omegas, nu)
    shape = (np.exp(-np.multiply.outer(half_gap - y, kappa))
             * np.expm1(-2.0 * np.multiply.outer(y + half_gap, kappa))
             / np.expm1(-4.0 * kappa * half_gap))
    return pulsatile.harmonic_sum(t, wall, (y + half_gap) / (2.0 * half_gap), shape)


def velocity(y, t, half_gap, nu, wall: Waveform):
    """u_x(y, t) from rest (broadcasting over y in [-d, d]; t a scalar >= 0).

    At t = 0 it is the initial condition: 0 inside the gap, U(0) at the moving wall y >= d.
    """
    if t < 0:
        raise ValueError(f"t = {t} < 0: the wall starts moving at t = 0")
    y = np.asarray(y, dtype=float)
    if t == 0:
        return np.where(y >= half_gap, float(wall(0.0)), 0.0)
    scale = _speed_scale(wall)
    if scale == 0:
        return np.zeros_like(y)
    s = (y + half_gap) / (2.0 * half_gap)
    transient = pulsatile.transient(
        t, wall, lambda n: _rates(n, half_gap, nu)[1], lambda n: _b(n, half_gap, nu), scale,
        MAX_TERMS, "oscillating_couette.velocity",
        shapes=lambda s_, n: np.sin(np.multiply.outer(s_, n + 1.0) * np.pi), points=s)
    return periodic_velocity(y, t, half_gap, nu, wall) - transient


def _scalar(t, half_gap, nu, wall, periodic, steady_gain, gain, value, scale, name, at_rest=0.0,
            envelope=None):
    omegas, _ = wall.oscillating()
    gains = gain(_kappa(omegas, nu) * 2.0 * half_gap)

    def periodic_part(t_):
        return pulsatile.harmonic_sum(t_, wall, steady_gain, gains)

    if periodic:
        return periodic_part(np.asarray(t, dtype=float))[()]
    scale = scale * _speed_scale(wall)
    if scale == 0:
        return np.zeros(np.shape(t))[()]

    def transient_part(t_):
        return pulsatile.transient(t_, wall, lambda n: _rates(n, half_gap, nu)[1],
                                   lambda n: _b(n, half_gap, nu) * value(n + 1.0), scale,
                                   MAX_TERMS, name,
                                   envelope=envelope and (lambda n: envelope(n + 1.0)))

    return pulsatile.from_rest(t, periodic_part, transient_part, at_rest)


def flux(t, half_gap, nu, wall: Waveform, periodic=False):
    """Q(t) = int_{-d}^{d} u dy per unit depth (m^2/s) from rest (periodic=True: the periodic
    state); t a scalar or an array >= 0."""
    gap = 2.0 * half_gap
    return _scalar(t, half_gap, nu, wall, periodic, half_gap,
                   lambda z: gap * -np.expm1(-z) / (z * (1.0 + np.exp(-z))),  # tanh(z/2) / kappa
                   lambda m: gap * (1.0 - np.where(m % 2 == 0, 1.0, -1.0)) / (m * np.pi), gap,
                   "oscillating_couette.flux",
                   # even modes carry no flux: bound the terms by the odd modes' envelope
                   envelope=lambda m: 2.0 * gap * np.abs(_b(m - 1.0, half_gap, nu)) / (m * np.pi))


def wall_shear_stress(t, half_gap, nu, wall: Waveform, periodic=False):
    """(tau_lower, tau_upper) / rho: -nu du/dn on the resting wall y = -d and on the moving wall
    y = +d (m^2/s^2), from rest (periodic=True: the periodic state); t a scalar or an array >= 0.
    At t = 0 the moving wall's is -inf sign(U(0)) (the impulsive start), or 0 if U(0) = 0."""
    gap = 2.0 * half_gap
    u0 = float(wall(0.0))
    lower = _scalar(t, half_gap, nu, wall, periodic, nu / gap,
                    lambda z: -2.0 * nu / gap * z * np.exp(-z) / np.expm1(-2.0 * z),
                    lambda m: nu * m * np.pi / gap, nu / gap,
                    "oscillating_couette.wall_shear_stress")
    impulse = -np.copysign(np.inf, u0) if u0 else 0.0
    upper = _scalar(t, half_gap, nu, wall, periodic, -nu / gap,
                    lambda z: nu / gap * z * (1.0 + np.exp(-2.0 * z)) / np.expm1(-2.0 * z),
                    lambda m: -nu * m * np.pi / gap * np.where(m % 2 == 0, 1.0, -1.0), nu / gap,
                    "oscillating_couette.wall_shear_stress", at_rest=impulse)
    return lower, upper


def peak_rms(t_start, half_gap, nu, wall: Waveform, samples=128, nodes=200):
    """Largest RMS over y of u from rest over one period from t_start (Gauss-Legendre ``nodes``
    across the gap): the normaliser of error_l2 when the flow reverses."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    y = half_gap * x
    return pulsatile.peak_rms(lambda t: velocity(y, t, half_gap, nu, wall), w / 2.0, t_start,
                              wall.period, samples)
