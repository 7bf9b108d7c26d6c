"""Analytic start-up Poiseuille flow between walls at y = +-d, from rest, body force F.

u(y, t) = F/(2 nu) (d^2 - y^2)
          - sum_n 16 (-1)^n F d^2 / (nu pi^3 (2n+1)^3) cos((2n+1) pi y / 2d) exp(-(2n+1)^2 pi^2 nu t / 4d^2)

(thesis eq. 1.47, Morris et al. 1997 eq. 23 shifted to a centred channel; the
thesis prints the series without the (2n+1)^3 of the Fourier coefficients and
with the opposite sign convention for F; this form satisfies u(y, 0) = 0 and
u_t = nu u_yy + F, u(+-d, t) = 0.) Steady limit: v0 (1 - y^2/d^2) (thesis eq. 1.50).
"""
from __future__ import annotations

import numpy as np

TERM_TOLERANCE = 1e-12  # stop when the next term bound falls below this x the centre-line velocity


def steady_velocity(y, d, v0):
    y = np.asarray(y, dtype=float)
    return v0 * (1.0 - (y / d) ** 2)


def poiseuille_velocity(y, t, d, nu, body_force):
    """u_x(y, t) of start-up Poiseuille flow (numpy broadcasting over y; t scalar)."""
    y = np.asarray(y, dtype=float)
    scale = body_force * d * d / (2.0 * nu)  # steady centre-line velocity
    u = scale * (1.0 - (y / d) ** 2)
    if scale == 0.0:
        return u
    amplitude = 32.0 * scale / np.pi**3
    decay = np.pi**2 * nu * t / (4.0 * d * d)
    n, chunk = 0, 64
    while True:
        odd = 2.0 * np.arange(n, n + chunk) + 1.0
        bound = np.abs(amplitude) / odd**3 * np.exp(-odd**2 * decay)
        keep = bound >= TERM_TOLERANCE * abs(scale)
        odd, sign = odd[keep], np.where(np.arange(n, n + chunk)[keep] % 2 == 0, 1.0, -1.0)
        if odd.size:
            coefficient = amplitude * sign / odd**3 * np.exp(-odd**2 * decay)
            u = u - np.tensordot(np.cos(np.multiply.outer(y, odd) * np.pi / (2.0 * d)),
                                 coefficient, axes=([-1], [0]))
        if not keep[-1]:
            return u
        n += chunk
        chunk = min(2 * chunk, 4096)
