"""Pulsatile (Womersley) flow from rest in a circular pipe of radius R, body force F(t) along x.

Source: Womersley (1955), J. Physiol. 127, 553-563 (the periodic state); series from rest as in
sph.analytic.pulsatile on the modes of sph.analytic.pipe (Szymanski 1932).

u_t = nu (u_rr + u_r / r) + F(t), u(R, t) = 0, u(r, 0) = 0, F(t) = F_s + sum_k F_k cos(k omega t
+ phi_k) (``pulsatile.Waveform``). With kappa_k = sqrt(i k omega / nu) the periodic state is

    u_p = F_s (R^2 - r^2) / (4 nu)
          + sum_k Re[ F^_k / (i k omega) (1 - I0(kappa_k r) / I0(kappa_k R)) e^{i k omega t} ]

which is Womersley's 1 - J0(i^{3/2} alpha r/R) / J0(i^{3/2} alpha), alpha = R sqrt(k omega / nu)
(I0(kappa r) = J0(i kappa r)). The ratio is taken from the exponentially scaled
scipy.special.ive, so alpha = 40 does not overflow, and from the power series of I0(kappa R) -
I0(kappa r) for |kappa R| < 1, so alpha -> 0 does not cancel. From rest u = u_p - sum_n b_n
a_n(t) J0(j_n r / R), j_n the zeros of J0, b_n = 2 / (j_n J1(j_n)), lambda_n = nu j_n^2 / R^2.
A constant force gives sph.analytic.pipe.

Wall shear stress: tau_w / rho = -nu du/dr at r = R (m^2/s^2; the x-force per unit area and unit
density the fluid exerts on the wall, positive for forward flow; multiply by rho for Pa).
Integral balance: dQ/dt = pi R^2 F(t) - 2 pi R tau_w / rho.
"""
from __future__ import annotations

import numpy as np
from scipy.special import ive, j0, j1

from . import pipe, pulsatile
from .pulsatile import Waveform

MAX_TERMS = pipe.MAX_TERMS  # the zeros of J0 are shared with sph.analytic.pipe (computed once)
_SERIES = np.arange(1, 16)  # power-series terms m for |kappa R| < 1 ((1/4)^15 / (15!)^2 ~ 1e-33)
_SQUARED_FACTORIALS = np.cumprod(np.arange(1.0, 16.0)) ** 2  # (m!)^2


def _kappa(omegas, nu):
    return np.sqrt(1j * omegas / nu)


def _modes(n, radius, nu):
    lam, a = pipe._modes()  # a = 8 / (j^3 J1(j))
    zeros = lam[n]
    return zeros, nu * zeros**2 / radius**2, a[n] * zeros**2 / 4.0  # j_n, lambda_n, b_n


def _one_minus_i0_ratio(xi, z):
    """1 - I0(z xi) / I0(z) for xi = r / R (shape (...)) and z = kappa R (shape (K,))."""
    xi = np.asarray(xi, dtype=float)
    out = np.empty(xi.shape + z.shape, dtype=complex)
    for k, zk in enumerate(z):
        if abs(zk) < 1.0:  # sum_m (z/2)^{2m} (1 - xi^{2m}) / (m!)^2 over I0(z)
            q = (zk / 2.0) ** (2 * _SERIES) / _SQUARED_FACTORIALS
            out[..., k] = (1.0 - np.power.outer(xi, 2 * _SERIES)) @ q / (1.0 + q.sum())
        else:  # ive(0, x) = I0(x) e^{-|Re x|}
            out[..., k] = 1.0 - ive(0, zk * xi) / ive(0, zk) * np.exp(zk.real * (xi - 1.0))
    return out


def _one_minus_two_i1_ratio(z):
    """1 - 2 I1(z) / (z I0(z)); for |z| < 1 the series sum_m (z/2)^{2m} m / ((m+1) (m!)^2) over
    I0(z), which has no cancellation."""
    out = np.empty(z.shape, dtype=complex)
    for k, zk in enumerate(z):
        if abs(zk) < 1.0:
            q = (zk / 2.0) ** (2 * _SERIES) / _SQUARED_FACTORIALS
            out[k] = (q * _SERIES / (_SERIES + 1.0)).sum() / (1.0 + q.sum())
        else:
            out[k] = 1.0 - 2.0 * ive(1, zk) / (zk * ive(0, zk))
    return out


def _velocity_scale(radius, nu, waveform):
    _, lam, b = _modes(0, radius, nu)
    return abs(b) * pulsatile.response_scale(waveform, lam)


def quasi_steady_velocity(r, t, radius, nu, waveform: Waveform):
    """F(t) (R^2 - r^2) / (4 nu): the Hagen-Poiseuille profile of the instantaneous force."""
    r = np.asarray(r, dtype=float)
    return waveform(t) * (radius**2 - r**2) / (4.0 * nu)


def periodic_velocity(r, t, radius, nu, waveform: Waveform):
    """Womersley's periodic state u_p(r, t) in closed form (broadcasting over r; t scalar)."""
    r = np.asarray(r, dtype=float)
    omegas, _ = waveform.oscillating()
    shape = _one_minus_i0_ratio(r / radius, _kappa(omegas, nu) * radius)
    return pulsatile.harmonic_sum(t, waveform, (radius**2 - r**2) / (4.0 * nu),
                                  shape / (1j * omegas))


def velocity(r, t, radius, nu, waveform: Waveform):
    """Axial velocity u(r, t) from rest (broadcasting over r in [0, R]; t a scalar >= 0)."""
    if t < 0:
        raise ValueError(f"t = {t} < 0: the flow starts from rest at t = 0")
    r = np.asarray(r, dtype=float)
    scale = _velocity_scale(radius, nu, waveform)
    if t == 0 or scale == 0:
        return np.zeros_like(r)
    transient = pulsatile.transient(
        t, waveform, lambda n: _modes(n, radius, nu)[1], lambda n: _modes(n, radius, nu)[2],
        scale, MAX_TERMS, "pulsatile_pipe.velocity",
        shapes=lambda r_, n: j0(np.multiply.outer(r_ / radius, _modes(n, radius, nu)[0])),
        points=r)
    return periodic_velocity(r, t, radius, nu, waveform) - transient


def _scalar(t, radius, nu, waveform, periodic, steady_gain, gain, value, scale, name):
    """A quantity linear in u: its periodic state from its transfer function ``gain``, minus the
    transient sum with b_n times the mode's ``value``."""
    omegas, _ = waveform.oscillating()
    gains = gain(_kappa(omegas, nu) * radius, omegas)

    def periodic_part(t_):
        return pulsatile.harmonic_sum(t_, waveform, steady_gain, gains)

    if periodic:
        return periodic_part(np.asarray(t, dtype=float))[()]
    scale = scale * _velocity_scale(radius, nu, waveform)
    if scale == 0:
        return np.zeros(np.shape(t))[()]

    def transient_part(t_):
        return pulsatile.transient(
            t_, waveform, lambda n: _modes(n, radius, nu)[1],
            lambda n: _modes(n, radius, nu)[2] * value(_modes(n, radius, nu)[0]), scale,
            MAX_TERMS, name)

    return pulsatile.from_rest(t, periodic_part, transient_part)


def centreline_velocity(t, radius, nu, waveform: Waveform, periodic=False):
    """u(0, t) from rest (periodic=True: the periodic state); t a scalar or an array >= 0."""
    return _scalar(t, radius, nu, waveform, periodic, radius**2 / (4.0 * nu),
                   lambda z, w: _one_minus_i0_ratio(0.0, z) / (1j * w),
                   lambda j: np.ones_like(j), 1.0, "pulsatile_pipe.centreline_velocity")


def flux(t, radius, nu, waveform: Waveform, periodic=False):
    """Volume flux Q(t) = 2 pi int_0^R u r dr (m^3/s) from rest (periodic=True: the periodic
    state); t a scalar or an array >= 0."""
    area = np.pi * radius**2
    return _scalar(t, radius, nu, waveform, periodic, area * radius**2 / (8.0 * nu),
                   lambda z, w: area * _one_minus_two_i1_ratio(z) / (1j * w),
                   lambda j: 2.0 * area * j1(j) / j, area, "pulsatile_pipe.flux")


def wall_shear_stress(t, radius, nu, waveform: Waveform, periodic=False):
    """tau_w / rho = -nu du/dr at r = R (m^2/s^2) from rest (periodic=True: the periodic state);
    t a scalar or an array >= 0."""
    return _scalar(t, radius, nu, waveform, periodic, radius / 2.0,
                   lambda z, w: radius * ive(1, z) / (z * ive(0, z)),
                   lambda j: nu * j / radius * j1(j), nu / radius,
                   "pulsatile_pipe.wall_shear_stress")


def peak_rms(t_start, radius, nu, waveform: Waveform, samples=128, nodes=200):
    """Largest area-weighted RMS of u from rest over the section, over one period from t_start
    (Gauss-Legendre ``nodes`` in r, weight 2 r dr / R^2): the normaliser of error_l2 when the
    flow reverses."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    r = radius * (x + 1.0) / 2.0
    return pulsatile.peak_rms(lambda t: velocity(r, t, radius, nu, waveform), w * r / radius,
                              t_start, waveform.period, samples)
