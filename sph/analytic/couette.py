"""Impulsively started plane Couette flow between walls at y = -d (at rest) and y = +d.

Source: Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214-226, eq. 22, shifted to a centred gap.

The fluid is at rest until t = 0, when the wall at y = +d starts moving at speed U along x.
With the gap D = 2d and s = (y + d) / D in [0, 1]:

    u(y, t) = U s + sum_{n>=1} (2U / (n pi)) (-1)^n sin(n pi s) exp(-nu n^2 pi^2 t / D^2)

It satisfies u_t = nu u_yy, u(-d, t) = 0, u(+d, t) = U for t > 0 and u(y, 0) = 0 inside the gap
(the series is the sine expansion of -s). Steady limit: the linear profile U s.
"""
from __future__ import annotations

import numpy as np

from ._series import truncated_sum

# Terms decay only like 1/n, so small t needs n ~ sqrt(28 / tau) / pi terms, tau = nu t / D^2:
# this cap covers tau >= ~4e-11 (beyond it the sum warns).
MAX_TERMS = 200_000


def steady_velocity(y, half_gap, wall_speed):
    """Linear profile U (y + d) / (2d)."""
    y = np.asarray(y, dtype=float)
    return wall_speed * (y + half_gap) / (2.0 * half_gap)


def velocity(y, t, half_gap, nu, wall_speed):
    """u_x(y, t) (numpy broadcasting over y in [-d, d]; t a scalar >= 0).

    At t = 0 it is the initial condition: 0 inside the gap, U at the moving wall y >= d.
    """
    if t < 0:
        raise ValueError(f"t = {t} < 0: the wall starts moving at t = 0")
    y = np.asarray(y, dtype=float)
    if t == 0:
        return np.where(y >= half_gap, float(wall_speed), 0.0)
    s = (y + half_gap) / (2.0 * half_gap)
    if wall_speed == 0:
        return np.zeros_like(s)
    decay = nu * t * np.pi**2 / (2.0 * half_gap) ** 2

    def coefficients(k):
        n = k + 1.0
        return 2.0 / (n * np.pi) * np.exp(-n**2 * decay)

    def term(k):
        n = k + 1.0
        sign = np.where(k % 2 == 0, -1.0, 1.0)  # (-1)^n with n = k + 1
        return np.tensordot(np.sin(np.multiply.outer(s, n) * np.pi), sign * coefficients(k),
                            axes=([-1], [0]))

    return wall_speed * (s + truncated_sum(s.shape, term, coefficients, 1.0, MAX_TERMS,
                                           "couette.velocity"))
