"""Pulsatile flow from rest between walls at y = +-d, driven by the body force F(t) along x.

Source: Uchida (1956), ZAMP 7, 403-422 (the channel analogue of Womersley 1955); series from rest
as in sph.analytic.pulsatile.

u_t = nu u_yy + F(t), u(+-d, t) = 0, u(y, 0) = 0, with F(t) = F_s + sum_k F_k cos(k omega t + phi_k)
(``pulsatile.Waveform``). With kappa_k = sqrt(i k omega / nu) the periodic (long-time) state is

    u_p = F_s (d^2 - y^2) / (2 nu)
          + sum_k Re[ F^_k / (i k omega) (1 - cosh(kappa_k y) / cosh(kappa_k d)) e^{i k omega t} ]

(F^_k = F_k e^{i phi_k}), evaluated as expm1(-kappa (d + y)) expm1(-kappa (d - y)) /
(1 + e^{-2 kappa d}) so that neither alpha = d sqrt(omega / nu) = 40 overflows nor alpha -> 0
cancels. From rest u = u_p - sum_n b_n a_n(t) cos(mu_n y), mu_n = (2n+1) pi / (2d),
b_n = 4 (-1)^n / ((2n+1) pi), lambda_n = nu mu_n^2, a_n of sph.analytic.pulsatile.
A constant force (omega = 0 or no harmonics) gives sph.analytic.poiseuille.

Wall shear stress: tau_w / rho = -nu du/dn at y = +d (n the outward normal): the x-force per unit
area and unit density the fluid exerts on either wall (positive for forward flow); multiply by
rho for Pa. Integral balance per unit depth: dQ/dt = 2 d F(t) - 2 tau_w / rho.
"""
from __future__ import annotations

import numpy as np

from . import pulsatile
from .pulsatile import Waveform

# The wall shear stress's transient terms decay like (2n+1)^-2 before their exponential, so this
# cap reaches the 1e-12 tolerance for nu t / d^2 >= ~1e-11 (the velocity's n^-3 sooner); beyond it
# the sum warns.
MAX_TERMS = 200_000


def _kappa(omegas, nu):
    return np.sqrt(1j * omegas / nu)  # (1 + i) sqrt(omega / 2 nu)


def _tanh(z):
    return -np.expm1(-2.0 * z) / (1.0 + np.exp(-2.0 * z))  # Re z > 0: no overflow


def _one_minus_tanh_ratio(z):
    """1 - tanh(z) / z; for |z| < 1 the series (z cosh z - sinh z) / (z cosh z) without the
    cancellation (z cosh z - sinh z = sum_m 2m z^{2m+1} / (2m+1)!)."""
    z = np.asarray(z, dtype=complex)
    out = 1.0 - _tanh(z) / z
    small = np.abs(z) < 1.0
    m = np.arange(1, 12)  # |z| < 1: terms below 1e-16 of the first by m = 11
    factorial = np.cumprod(np.arange(1.0, 24.0))[2 * m]  # (2m+1)!
    out[small] = (np.power.outer(z[small], 2 * m) * (2 * m / factorial)).sum(-1) / np.cosh(z[small])
    return out


def _rates(n, half_width, nu):
    mu = (2.0 * n + 1.0) * np.pi / (2.0 * half_width)
    return mu, nu * mu**2


def _b(n):
    return 4.0 * np.where(n % 2 == 0, 1.0, -1.0) / ((2.0 * n + 1.0) * np.pi)


def _velocity_scale(half_width, nu, waveform):
    return 4.0 / np.pi * pulsatile.response_scale(waveform, _rates(0, half_width, nu)[1])


def _check(t):
    if t < 0:
        raise ValueError(f"t = {t} < 0: the flow starts from rest at t = 0")


def quasi_steady_velocity(y, t, half_width, nu, waveform: Waveform):
    """F(t) (d^2 - y^2) / (2 nu): the Poiseuille profile of the instantaneous force."""
    y = np.asarray(y, dtype=float)
    return waveform(t) * (half_width**2 - y**2) / (2.0 * nu)


def periodic_velocity(y, t, half_width, nu, waveform: Waveform):
    """The periodic (long-time) state u_p(y, t) in closed form (broadcasting over y; t scalar)."""
    y = np.asarray(y, dtype=float)
    omegas, _ = waveform.oscillating()
    kappa = _kappa(omegas, nu)
    ky, kd = np.multiply.outer(y, kappa), kappa * half_width
    shape = np.expm1(-(kd + ky)) * np.expm1(-(kd - ky)) / (1.0 + np.exp(-2.0 * kd))
    return pulsatile.harmonic_sum(t, waveform, (half_width**2 - y**2) / (2.0 * nu),
                                  shape / (1j * omegas))


def velocity(y, t, half_width, nu, waveform: Waveform):
    """u_x(y, t) from rest (broadcasting over y in [-d, d]; t a scalar >= 0)."""
    _check(t)
    y = np.asarray(y, dtype=float)
    if t == 0:
        return np.zeros_like(y)
    scale = _velocity_scale(half_width, nu, waveform)
    if scale == 0:
        return np.zeros_like(y)
    transient = pulsatile.transient(
        t, waveform, lambda n: _rates(n, half_width, nu)[1], _b, scale, MAX_TERMS,
        "pulsatile_channel.velocity",
        shapes=lambda y_, n: np.cos(np.multiply.outer(y_, _rates(n, half_width, nu)[0])),
        points=y)
    return periodic_velocity(y, t, half_width, nu, waveform) - transient


def _scalar(t, half_width, nu, waveform, periodic, steady_gain, gain, coefficient, scale, name):
    """A quantity linear in u (centre-line velocity, flux, wall stress): its periodic state from
    its transfer function ``gain(kappa d, k omega)``, minus the transient sum with b_n times the
    mode's value of the quantity, ``coefficient(n)``."""
    omegas, _ = waveform.oscillating()
    gains = gain(_kappa(omegas, nu) * half_width, omegas)

    def periodic_part(t_):
        return pulsatile.harmonic_sum(t_, waveform, steady_gain, gains)

    if periodic:
        return periodic_part(np.asarray(t, dtype=float))[()]
    scale = scale * _velocity_scale(half_width, nu, waveform)
    if scale == 0:
        return np.zeros(np.shape(t))[()]

    def transient_part(t_):
        return pulsatile.transient(t_, waveform, lambda n: _rates(n, half_width, nu)[1],
                                   coefficient, scale, MAX_TERMS, name)

    return pulsatile.from_rest(t, periodic_part, transient_part)


def centreline_velocity(t, half_width, nu, waveform: Waveform, periodic=False):
    """u(0, t) from rest (periodic=True: the periodic state); t a scalar or an array >= 0."""
    return _scalar(t, half_width, nu, waveform, periodic, half_width**2 / (2.0 * nu),
                   lambda z, w: np.expm1(-z) ** 2 / (1.0 + np.exp(-2.0 * z)) / (1j * w),
                   _b, 1.0, "pulsatile_channel.centreline_velocity")


def flux(t, half_width, nu, waveform: Waveform, periodic=False):
    """Q(t) = int_{-d}^{d} u dy, the flow rate per unit depth (m^2/s), from rest
    (periodic=True: the periodic state); t a scalar or an array >= 0."""
    d = half_width
    return _scalar(t, d, nu, waveform, periodic, 2.0 * d**3 / (3.0 * nu),
                   lambda z, w: 2.0 * d * _one_minus_tanh_ratio(z) / (1j * w),
                   lambda n: d * _b(n) ** 2, 2.0 * d, "pulsatile_channel.flux")


def wall_shear_stress(t, half_width, nu, waveform: Waveform, periodic=False):
    """tau_w / rho = -nu du/dn at the walls (m^2/s^2; the same at both), from rest
    (periodic=True: the periodic state); t a scalar or an array >= 0."""
    d = half_width
    return _scalar(t, d, nu, waveform, periodic, d,
                   lambda z, w: d * _tanh(z) / z,
                   lambda n: np.full(np.shape(n), 2.0 * nu / d), nu / d,
                   "pulsatile_channel.wall_shear_stress")


def peak_rms(t_start, half_width, nu, waveform: Waveform, samples=128, nodes=200):
    """Largest RMS over y of u from rest over one period from t_start (Gauss-Legendre ``nodes``
    across the channel): the normaliser of error_l2 when the flow reverses."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    y = half_width * x
    return pulsatile.peak_rms(lambda t: velocity(y, t, half_width, nu, waveform), w / 2.0,
                              t_start, waveform.period, samples)
