"""Smoothing kernels W(r, h) = sigma_dim / h^dim * f(q), q = r / h.

Each kernel is a small object: ``w(q)`` and ``dw(q)`` (= df/dq) act on the
dimensionless shape f, ``support`` is the cut-off radius in units of h and
``sigma[dim]`` the exact normalisation in 1, 2 and 3 dimensions, stated once
here. The numba loops call ``shape`` and ``shape_derivative`` with the kernel's
integer ``code`` so one compiled loop serves every kernel.

Each kernel also carries its defaults per dimension, each field with the reason
beside it: h/dx (in 2D every kernel reaches about 20 neighbours, the smallest
support that keeps the count robust, since with the Laplacian correction the error
comes from the wall extrapolation across the support; in 3D a wider support removes
the quadrature bias the pipe's rings leave), dt_factor (the largest stable factor,
with a margin) and the background pressure of walled flows, whose rows slide (enough
to keep them a lattice, not so much that its drag shows); the wider h/dx of disordered
particles (DISORDERED_SUPPORT). How accurate and stable these defaults
are now is measured by the studies ``tradeoff*`` (accuracy, order, cost per kernel)
and ``extremes_dt``, ``extremes_h``, ``extremes_re`` of ``config/extended.yaml``
(pages ``tradeoff/analysis.html`` and ``extremes/analysis.html``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

_E9 = math.exp(-9.0)

# The quintic spline evaluated without branches on q (code 5, same values to the bit):
# where particles are disordered the branches of code 3 mispredict so often that the
# vortex ran 1.4x slower (8.3 s against 6.0 s at 50 across); on a lattice, where they are
# predictable, the three terms everywhere cost the channel 20 % (2.74 against 2.17 ms
# a step). Kernel.loop_code picks one.
QUINTIC_BRANCH_FREE = 5

# Where the sound speed limits the step (Taylor-Green at Re 100, 50 across, t v0/L = 2,
# every kernel at its h there), twice the default dt_factor is stable with errors within
# 15 % of the default's (quintic 0.177 / 0.143 / 0.250 % l2 / l1 / decay against 0.140 /
# 0.112 / 0.192 %); quintic at 2.7x the default (dt_factor 4) is 30x less accurate and at
# 3.3x diverges. Not measured in 3D (the pipe's step is viscous-limited): 1 there.
ACOUSTIC_MARGIN = 2.0

# Support radius / dx of every kernel where particles are off a lattice (2D): the kernel's
# zeroth-order gradient error grows with the disorder and falls with the neighbour count.
# 3.9 dx (quintic h = 1.3 dx): the Taylor-Green vortex turned unstable within t v0/L = 0.1
# at the lattice default (quintic 0.8 dx) and stays accurate at 3.9 dx; on the random
# layout of the channel at low Re (20 across, not tuned on) the steady error is 0.29 % at
# 0.8 dx and 0.033 % at 1.3 dx.
DISORDERED_SUPPORT = 3.9


@dataclass(frozen=True)
class Kernel:
    name: str
    code: int
    support: float  # cut-off radius / h
    sigma: dict  # dimension -> normalisation constant
    # Default h/dx in 2D: every kernel reaches 2.4 dx (about 20 neighbours). With the
    # Laplacian correction the error is set by the wall extrapolation across the support,
    # so the smallest support that keeps a robust neighbour count is the most accurate
    # (measured by the tradeoff studies).
    h_over_dx: float
    source: str
    # Default dt_factor, per dimension. The step (sph.integrator) reuses the previous force
    # pass's acceleration, a_{n+1} = f(v_n + dt a_n), v_{n+1} = v_n + dt (a_n + a_{n+1}) / 2,
    # whose amplification for dv/dt = lambda v has a root -1 at lambda dt = -1: stable only
    # for |lambda_max| dt <= 1. 2D (``dt_factor``): largest stable at 20 across 2 for
    # gaussian and quintic (default 1.5), 1.5 for quadratic (default 1), 1 for cubic and
    # Wendland (1.5 diverges; default 1). 3D (``dt_factor_3d``): the viscous lambda_max is
    # about 1.5x larger, so each keeps |lambda_max| dt <= 0.93 at the kernel's 3D h/dx in the
    # pipe (eigenvalue of the assembled viscous operator).
    dt_factor: float = 1.0
    dt_factor_3d: float = 1.0
    # Default h/dx in 3D. On the pipe's ring layout (x-planes dx apart, rings dx apart) part
    # of the viscous operator's quadrature error does not fall with resolution at fixed h/dx;
    # the scalar trace correction removes its trace only. For cubic and Wendland it is the
    # axial/transverse split of the second moment, e = 1/2 - 3/2 T_xx / tr T (T = sum_b V_b
    # (-W'/r) r_ab r_ab), the transverse Laplacian's relative error: cubic at 1.5 dx -0.18 %
    # (the pipe stalls at 0.18 %), at 2.0 dx -0.01 %; Wendland at 1.3 dx +0.17 %, at 1.5 dx
    # -0.03 % (bulk means, 20 across). The gaussian stalls at 1.0 dx (steady pipe error 0.09,
    # 0.05, 0.06 % at 10, 20, 40 across) and converges at 1.1 dx (0.06, 0.009 %). Measured
    # with the assembled viscous operator and confirmed by runs. None = 3 dx / support.
    h_over_dx_3d: float | None = None
    # Default background pressure / (rho0 U^2) in scenes with walls (the ``background_pressure``
    # parameter). Without one, rows sliding past each other in the channel at Re 100 turn
    # unstable near the walls after ~0.17 s (a within-row perturbation growing from
    # round-off at about the wall shear rate) and the flow ends up 3-5 % slow; too much adds
    # a drag (the zeroth-order error). Channel at Re 100, 20 across, L2 at t = 1 s (tensor
    # Laplacian correction): quintic 3.7 % without, unstable at 0.1, 0.029 % at 0.2, 0.051 %
    # at 0.3, 0.16 % at 1; gaussian 4.8 % without, 0.89 % at 0.2, 0.35 % at 0.3, 2.0 % at 1;
    # cubic 18 % without, 25 % at 0.2, 0.52 % at 0.3, 0.23 % at 0.5, 0.26 % at 1; Wendland
    # 18.6 % without, 6.9 % at 0.3, 0.80 % at 0.5, 2.5 % at 1; quadratic 2.4 % without and
    # worse with any (4.5 % at 0.1, 8.4 % at 0.3). Each default sits above the smallest
    # stable value, not at the most accurate.
    background_pressure: float = 0.3
    # The same in 3D (the pipe at Re 100, 10 across, L2 at t = 0.6 s): quintic 25 % without,
    # unstable after 0.3 s at 0.3, 0.16 % at 1, 0.54 % at 3. The others are not cured:
    # gaussian 15 % at 1, 5.3 % at 3; cubic 16 % at 1, diverged at 3; quadratic and
    # Wendland not measured (quadratic keeps 0, as in 2D). At 1 (the default) to t = 1 s,
    # the quintic's and the gaussian's lattices clump between 0.6 and 0.7 s (quintic 0.15 %
    # at 0.5 s, 23 % at 1 s; 20 across 0.10 % to 0.6 s, 2.5 % at 1 s), Wendland holds
    # (0.30 %, 0.27 %): the pairing instability (Dehnen & Aly 2012), which no background
    # pressure cures; the run records it (clumping_time, sph.solver).
    background_pressure_3d: float = 1.0

    def loop_code(self, disordered: bool) -> int:
        """The code the particle loops use: the branch-free variant, if any, for disordered
        particles (see QUINTIC_BRANCH_FREE)."""
        return QUINTIC_BRANCH_FREE if disordered and self.code == 3 else self.code

    def default_dt_factor(self, dim: int) -> float:
        return self.dt_factor if dim < 3 else self.dt_factor_3d

    def default_acoustic_dt_factor(self, dim: int) -> float:
        """Factor of the sound-speed limit 0.25 h / (c0 + v): ACOUSTIC_MARGIN x the
        default dt_factor in 2D (that factor was measured where the viscous limit binds)."""
        return self.dt_factor * ACOUSTIC_MARGIN if dim < 3 else self.dt_factor_3d

    def default_background_pressure(self, dim: int) -> float:
        return self.background_pressure if dim < 3 else self.background_pressure_3d

    def default_h_over_dx(self, dim: int, disordered: bool = False) -> float:
        """h/dx for particles on a lattice, or off one (``disordered``, 2D: a support of
        DISORDERED_SUPPORT spacings, the lattice value if that is wider; in 3D the
        lattice value, disordered 3D flows not having been measured)."""
        if dim < 3:
            if disordered:
                return max(self.h_over_dx, DISORDERED_SUPPORT / self.support)
            return self.h_over_dx
        return self.h_over_dx_3d if self.h_over_dx_3d is not None else 3.0 / self.support

    def w(self, q):
        return _vectorised(shape, self.code, q)

    def dw(self, q):
        return _vectorised(shape_derivative, self.code, q)

    def value(self, r, h, dim=2):
        """W(r, h) in 1 / m^dim."""
        return self.sigma[dim] / h**dim * self.w(np.asarray(r) / h)

    def gradient_magnitude(self, r, h, dim=2):
        """dW/dr in 1 / m^(dim+1)."""
        return self.sigma[dim] / h ** (dim + 1) * self.dw(np.asarray(r) / h)

    def lattice_gradient_moment(self, h_over_dx: float, dim: int) -> float:
        """M = -sum_b V_b x_ab dW_ab/dx over the square (cubic) lattice, V_b = 1 / sum_b W_ab
        (the volume of lattice masses, sph.scenes.layout.lattice_mass): the SPH gradient of
        a linear field there is M times the exact one (0.987 for quintic at h = 0.8 dx in
        2D, 0.947 for Wendland at 1.2 dx)."""
        reach = math.ceil(self.support * h_over_dx)
        offsets = np.arange(-reach, reach + 1, dtype=float)
        grids = np.meshgrid(*([offsets] * dim), indexing="ij")
        r = np.sqrt(sum(g * g for g in grids))
        x = grids[0]
        slope = self.gradient_magnitude(r, h_over_dx, dim) * np.divide(
            x, r, out=np.zeros_like(r), where=r > 0)
        return float(-(x * slope).sum() / self.value(r, h_over_dx, dim).sum())


def _vectorised(fn, code, q):
    q = np.asarray(q, dtype=np.float64)
    out = np.empty(q.shape)
    flat_q, flat_out = q.reshape(-1), out.reshape(-1)
    for i in range(flat_q.size):
        flat_out[i] = fn(code, flat_q[i])
    return out


KERNELS = {k.name: k for k in [
    # exp(-q^2) truncated at q = 3; sigma integrates the truncated shape exactly.
    Kernel("gaussian", 0, 3.0, {1: 1 / (math.sqrt(math.pi) * math.erf(3.0)),
                                2: 1 / (math.pi * (1 - _E9)),
                                3: 1 / (math.pi**1.5 * (math.erf(3.0) - 6 * _E9 / math.sqrt(math.pi)))},
           0.8, "Monaghan 1992; thesis eq. 1.37 (with support 3h)",
           dt_factor=1.5, dt_factor_3d=1.4, h_over_dx_3d=1.1),
    Kernel("quadratic", 1, 2.0, {1: 1.0, 2: 2 / math.pi, 3: 5 / (4 * math.pi)},
           1.2, "Johnson, Stryk & Beissel 1996; thesis eq. 1.38",
           dt_factor=1.0, dt_factor_3d=1.0, h_over_dx_3d=1.5, background_pressure=0.0,
           background_pressure_3d=0.0),
    Kernel("cubic", 2, 2.0, {1: 2 / 3, 2: 10 / (7 * math.pi), 3: 1 / math.pi},
           1.2, "Monaghan & Lattanzio 1985; thesis eq. 1.39",
           dt_factor=1.0, dt_factor_3d=0.75, h_over_dx_3d=2.0, background_pressure=0.5),
    Kernel("quintic", 3, 3.0, {1: 1 / 120, 2: 7 / (478 * math.pi), 3: 1 / (120 * math.pi)},
           0.8, "Morris, Fox & Zhu 1997 quintic spline",
           dt_factor=1.5, dt_factor_3d=1.5, h_over_dx_3d=1.0),
    Kernel("wendland", 4, 2.0, {1: 3 / 4, 2: 7 / (4 * math.pi), 3: 21 / (16 * math.pi)},
           1.2, "Wendland 1995 C2; thesis eq. 1.40 ('quintic')",
           dt_factor=1.0, dt_factor_3d=0.8, h_over_dx_3d=1.5, background_pressure=0.5),
]}


def get(name: str) -> Kernel:
    return KERNELS[name]


@njit(cache=True, inline="always")
def shape(code, q):
    if code == 0:
        return math.exp(-q * q) if q < 3.0 else 0.0
    if code == 1:
        return (0.1875 * q - 0.75) * q + 0.75 if q < 2.0 else 0.0
    if code == 2:
        if q < 1.0:
            return 1.0 - 1.5 * q * q + 0.75 * q * q * q
        if q < 2.0:
            t = 2.0 - q
            return 0.25 * t * t * t
        return 0.0
    if code == 3:
        if q >= 3.0:
            return 0.0
        t3 = 3.0 - q
        value = t3 * t3 * t3 * t3 * t3
        if q < 2.0:
            t2 = 2.0 - q
            value -= 6.0 * t2 * t2 * t2 * t2 * t2
            if q < 1.0:
                t1 = 1.0 - q
                value += 15.0 * t1 * t1 * t1 * t1 * t1
        return value
    if code == QUINTIC_BRANCH_FREE:
        # the same sums as code 3 (adding 15 * 0.0 changes no bit), without branches on q
        t3 = max(3.0 - q, 0.0)
        t2 = max(2.0 - q, 0.0)
        t1 = max(1.0 - q, 0.0)
        value = t3 * t3 * t3 * t3 * t3
        value -= 6.0 * t2 * t2 * t2 * t2 * t2
        value += 15.0 * t1 * t1 * t1 * t1 * t1
        return value
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def shape_derivative(code, q):
    """df/dq; every kernel is zero and flat beyond its support."""
    if code == 0:
        return -2.0 * q * math.exp(-q * q) if q < 3.0 else 0.0
    if code == 1:
        return 0.375 * q - 0.75 if q < 2.0 else 0.0
    if code == 2:
        if q < 1.0:
            return -3.0 * q + 2.25 * q * q
        if q < 2.0:
            t = 2.0 - q
            return -0.75 * t * t
        return 0.0
    if code == 3:
        if q >= 3.0:
            return 0.0
        t3 = 3.0 - q
        value = -5.0 * t3 * t3 * t3 * t3
        if q < 2.0:
            t2 = 2.0 - q
            value += 30.0 * t2 * t2 * t2 * t2
            if q < 1.0:
                t1 = 1.0 - q
                value -= 75.0 * t1 * t1 * t1 * t1
        return value
    if code == QUINTIC_BRANCH_FREE:
        t3 = max(3.0 - q, 0.0)
        t2 = max(2.0 - q, 0.0)
        t1 = max(1.0 - q, 0.0)
        value = -5.0 * t3 * t3 * t3 * t3
        value += 30.0 * t2 * t2 * t2 * t2
        value -= 75.0 * t1 * t1 * t1 * t1
        return value
    if q >= 2.0:
        return 0.0
    # d/dq (1 - q/2)^4 (2q + 1) = -5 q (1 - q/2)^3
    t = 1.0 - 0.5 * q
    return -5.0 * q * t * t * t


def smoothing_coefficient(kcode: int, h: float, support: float, dim: int) -> float:
    """c of the kernel Laplacian's leading error, symbol -k^2 (1 - c k^2): for the pair
    operator sum_b V_b G(r) (u_a - u_b) with G ~ W'(r)/r, the Taylor expansion of
    1 - cos(k.x) gives c = <cos^4>/(12 <cos^2>) I_4 / I_2, I_n = int W'(r) r^(n-1) dV
    (<cos^4>/<cos^2> = 3/4 in 2D, 3/5 in 3D), in m^2."""
    return float(_smoothing_coefficient_per_h2(kcode, support, dim) * h * h)


@lru_cache(maxsize=None)
def _smoothing_coefficient_per_h2(kcode: int, support: float, dim: int) -> float:
    # the shape's Python function: 4000 calls into the compiled one from Python took
    # 0.2 s, paid by every run (several times)
    q = (np.arange(4000) + 0.5) / 4000 * support
    dw = np.array([float(shape_derivative.py_func(kcode, x)) for x in q])
    measure = q ** (dim - 1)  # dV ~ r^(dim-1) dr; the constants cancel in the ratio
    i4 = np.sum(dw * q**3 * measure)
    i2 = np.sum(dw * q * measure)
    ratio = 0.75 if dim == 2 else 0.6
    return float(ratio / 12.0 * i4 / i2)
