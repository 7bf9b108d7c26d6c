"""Start-up flow from rest in a circular pipe of radius R under a body force F.

Source: Szymanski (1932), J. Math. Pures Appl. 11, 67-107 (the Bessel series below).

With xi = r/R, lambda_n the positive zeros of J0 and v0 = F R^2 / (4 nu):

    u(r, t) = v0 [ (1 - xi^2) - sum_n 8 / (lambda_n^3 J1(lambda_n)) J0(lambda_n xi)
                                      exp(-lambda_n^2 nu t / R^2) ]

It satisfies u_t = nu (u_rr + u_r / r) + F, u(R, t) = 0 and u(r, 0) = 0 (the series is the
Fourier-Bessel expansion of 1 - xi^2). Steady limit: the Hagen-Poiseuille profile v0 (1 - xi^2).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.special import j0, j1, jn_zeros

from ._series import truncated_sum

# |8 / (lambda_n^3 J1(lambda_n))| ~ 10 lambda_n^-2.5 is below 1e-12 at n = 50 000, so with this
# cap the stopping rule is reached at any t > 0 (the exponential only helps).
MAX_TERMS = 50_000


@lru_cache(maxsize=1)
def _modes():
    """The first MAX_TERMS zeros of J0 and the coefficients 8 / (lambda^3 J1(lambda)).

    Computed once (~0.1 s).
    """
    lam = jn_zeros(0, MAX_TERMS)
    return lam, 8.0 / (lam**3 * j1(lam))


def steady_centreline_velocity(radius, nu, body_force):
    """v0 = F R^2 / (4 nu), the Hagen-Poiseuille centre-line velocity."""
    return body_force * radius * radius / (4.0 * nu)


def steady_velocity(r, radius, v0):
    """Hagen-Poiseuille profile v0 (1 - r^2/R^2)."""
    r = np.asarray(r, dtype=float)
    return v0 * (1.0 - (r / radius) ** 2)


def velocity(r, t, radius, nu, body_force):
    """Axial velocity u(r, t) (numpy broadcasting over r; t a scalar >= 0)."""
    if t < 0:
        raise ValueError(f"t = {t} < 0: the flow starts from rest at t = 0")
    r = np.asarray(r, dtype=float)
    v0 = steady_centreline_velocity(radius, nu, body_force)
    if t == 0 or v0 == 0:
        return np.zeros_like(r)  # at rest (the series converges only algebraically at t = 0)
    decay = nu * t / radius**2
    xi = r / radius

    def coefficients(k):
        lam, a = _modes()
        return lam[k], a[k] * np.exp(-lam[k] ** 2 * decay)

    def term(k):
        lam, a = coefficients(k)
        return np.tensordot(j0(np.multiply.outer(xi, lam)), a, axes=([-1], [0]))

    transient = truncated_sum(r.shape, term, lambda k: np.abs(coefficients(k)[1]), 1.0,
                              MAX_TERMS, "pipe.velocity")
    return v0 * ((1.0 - xi**2) - transient)


def centreline_velocity(t, radius, nu, body_force):
    """u(0, t) (t a scalar or an array of times)."""
    t = np.asarray(t, dtype=float)
    values = [float(velocity(0.0, ti, radius, nu, body_force)) for ti in t.ravel()]
    return np.array(values).reshape(t.shape)[()]


def flux_ratio(t, radius, nu):
    """Q(t) / Q_steady = 1 - sum_n 32 / lambda_n^4 exp(-lambda_n^2 nu t / R^2).

    (Integrate 2 pi r u over the section with int_0^1 J0(lambda xi) xi dxi = J1(lambda)/lambda;
    Q_steady = pi R^2 v0 / 2.) t a scalar or an array of times >= 0; exactly 0 at t = 0.
    """
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("t < 0: the flow starts from rest at t = 0")

    def one(ti):
        if ti == 0:
            return 0.0
        decay = nu * ti / radius**2

        def coefficients(k):
            lam = _modes()[0][k]
            return 32.0 / lam**4 * np.exp(-lam**2 * decay)

        return 1.0 - float(truncated_sum((), lambda k: coefficients(k).sum(), coefficients, 1.0,
                                         MAX_TERMS, "pipe.flux_ratio"))

    return np.array([one(ti) for ti in t.ravel()]).reshape(t.shape)[()]
