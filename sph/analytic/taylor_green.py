"""The decaying two-dimensional Taylor-Green vortex in a periodic square box of side L.

Source: Taylor & Green (1937), Proc. R. Soc. Lond. A 158, 499-521 (the exact 2D decaying solution).

With k = 2 pi / L and F(t) = exp(-8 pi^2 nu t / L^2) = exp(-2 nu k^2 t):

    u = -v0 cos(k x) sin(k y) F(t),   v = v0 sin(k x) cos(k y) F(t),
    p = -(rho v0^2 / 4) (cos(2 k x) + cos(2 k y)) F(t)^2

an exact solution of the incompressible Navier-Stokes equations (div u = 0; the nonlinear
term is balanced by the pressure gradient, the viscous term by the decay). The kinetic energy
decays as E(t) / E(0) = F(t)^2.
"""
from __future__ import annotations

import numpy as np


def decay_factor(t, side, nu):
    """F(t) = exp(-8 pi^2 nu t / L^2)."""
    return np.exp(-8.0 * np.pi**2 * nu * np.asarray(t, dtype=float) / side**2)


def kinetic_energy_ratio(t, side, nu):
    """E(t) / E(0) = F(t)^2."""
    return decay_factor(t, side, nu) ** 2


def velocity(x, y, t, side, nu, v0):
    """(u, v) at (x, y, t) (numpy broadcasting over x, y and t)."""
    k = 2.0 * np.pi / side
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    f = v0 * decay_factor(t, side, nu)
    return -f * np.cos(k * x) * np.sin(k * y), f * np.sin(k * x) * np.cos(k * y)


def pressure(x, y, t, side, nu, v0, density):
    """p at (x, y, t), relative to its (zero) box average."""
    k = 2.0 * np.pi / side
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return (-0.25 * density * v0**2 * (np.cos(2 * k * x) + np.cos(2 * k * y))
            * decay_factor(t, side, nu) ** 2)
