"""The start-up Poiseuille series (thesis eq. 1.47, corrected) and its steady limit (eq. 1.50)."""
import numpy as np
import pytest

from sph.analytic import poiseuille_velocity, steady_velocity

D, NU, V0 = 5e-4, 1e-6, 1.25e-5
F = 2 * NU * V0 / D**2
Y = np.linspace(-D, D, 41)


def test_zero_at_start():
    assert np.max(np.abs(poiseuille_velocity(Y, 0.0, D, NU, F))) < 1e-10 * V0


def test_steady_limit():
    np.testing.assert_allclose(poiseuille_velocity(Y, 50 * D**2 / NU, D, NU, F),
                               steady_velocity(Y, D, V0), atol=1e-12 * V0)
    assert steady_velocity(0.0, D, V0) == pytest.approx(V0)


def test_no_slip_at_walls():
    for t in (0.01, 0.1, 1.0):
        u = poiseuille_velocity(np.array([-D, D]), t, D, NU, F)
        assert np.max(np.abs(u)) < 1e-10 * V0


@pytest.mark.parametrize("t", [0.02, 0.1, 0.4])
def test_pde_residual(t):
    """u_t = nu u_yy + F, checked by central differences (truncation ~1e-7 relative)."""
    y = np.linspace(-0.9 * D, 0.9 * D, 19)
    dt, dy = 1e-4 * t, 1e-3 * D
    u_t = (poiseuille_velocity(y, t + dt, D, NU, F) - poiseuille_velocity(y, t - dt, D, NU, F)) / (2 * dt)
    u_yy = (poiseuille_velocity(y + dy, t, D, NU, F) - 2 * poiseuille_velocity(y, t, D, NU, F)
            + poiseuille_velocity(y - dy, t, D, NU, F)) / dy**2
    np.testing.assert_allclose(u_t, NU * u_yy + F, atol=1e-5 * F)


def test_early_time_is_plug_flow():
    # far from the walls the fluid first accelerates uniformly: u = F t
    t = 1e-3 * D**2 / NU
    assert poiseuille_velocity(0.0, t, D, NU, F) == pytest.approx(F * t, rel=1e-9)


# --- start-up pipe flow (Szymanski 1932 Bessel series) ------------------------------------
from sph.analytic import pipe  # noqa: E402

R = 5e-4
F_PIPE = 4 * NU * V0 / R**2  # so that the steady centre-line velocity is V0
T_PIPE = R**2 / NU  # viscous time of the pipe
RADII = np.linspace(0.0, R, 41)


def test_pipe_zero_at_start_and_small_times_accurate():
    assert np.all(pipe.velocity(RADII, 0.0, R, NU, F_PIPE) == 0.0)
    assert pipe.flux_ratio(0.0, R, NU) == 0.0
    # before the wall's influence reaches the core it accelerates uniformly: u = F t (the
    # boundary layer is ~sqrt(nu t) thick). tau = 1e-6 needs ~700 terms; each dropped term is
    # below 1e-12 V0, so the absolute error stays ~1e-12 V0 (measured 6e-13 V0)
    for tau in (1e-6, 1e-3):
        t = tau * T_PIPE
        assert pipe.centreline_velocity(t, R, NU, F_PIPE) == pytest.approx(F_PIPE * t,
                                                                            abs=1e-11 * V0)
        np.testing.assert_allclose(pipe.velocity(RADII[:20], t, R, NU, F_PIPE), F_PIPE * t,
                                   rtol=0, atol=1e-11 * V0)


def test_pipe_steady_limit():
    t = 10 * T_PIPE  # slowest mode exp(-lambda_1^2 10) ~ 1e-25
    np.testing.assert_allclose(pipe.velocity(RADII, t, R, NU, F_PIPE),
                               pipe.steady_velocity(RADII, R, V0), atol=1e-12 * V0)
    assert pipe.centreline_velocity(t, R, NU, F_PIPE) == pytest.approx(V0, rel=1e-12)
    assert pipe.flux_ratio(t, R, NU) == pytest.approx(1.0, abs=1e-12)
    assert pipe.steady_centreline_velocity(R, NU, F_PIPE) == pytest.approx(V0)


def test_pipe_no_slip():
    for tau in (1e-4, 0.01, 0.1, 1.0):
        assert abs(pipe.velocity(R, tau * T_PIPE, R, NU, F_PIPE)) < 1e-10 * V0


@pytest.mark.parametrize("tau", [0.02, 0.1, 0.4])
def test_pipe_pde_residual(tau):
    """u_t = nu (u_rr + u_r / r) + F by central differences (away from the axis, where u_r / r
    is 0/0). Taylor error (h^2/12 u'''' with h = 1e-3 R, the same in t) and the 1e-12 V0
    series truncation amplified by 1/h^2 are each below ~1e-6 F, so 1e-5 F has margin."""
    t, r = tau * T_PIPE, np.linspace(0.1 * R, 0.9 * R, 17)
    dt, dr = 1e-4 * t, 1e-3 * R

    def u(r_, t_):
        return pipe.velocity(r_, t_, R, NU, F_PIPE)

    u_t = (u(r, t + dt) - u(r, t - dt)) / (2 * dt)
    u_r = (u(r + dr, t) - u(r - dr, t)) / (2 * dr)
    u_rr = (u(r + dr, t) - 2 * u(r, t) + u(r - dr, t)) / dr**2
    np.testing.assert_allclose(u_t, NU * (u_rr + u_r / r) + F_PIPE, atol=1e-5 * F_PIPE)


@pytest.mark.parametrize("tau", [0.005, 0.05, 0.3])
def test_pipe_flux_ratio_is_the_integrated_profile(tau):
    # 2 pi int_0^R u r dr by 200-point Gauss-Legendre (exact to ~1e-15 for modes up to
    # lambda ~ 100, more than exp(-lambda^2 tau) leaves) against Q_steady = pi R^2 V0 / 2
    t = tau * T_PIPE
    nodes, weights = np.polynomial.legendre.leggauss(200)
    r = 0.5 * R * (nodes + 1.0)
    flux = 2 * np.pi * 0.5 * R * np.sum(weights * pipe.velocity(r, t, R, NU, F_PIPE) * r)
    assert pipe.flux_ratio(t, R, NU) == pytest.approx(flux / (np.pi * R**2 * V0 / 2), abs=1e-11)
    np.testing.assert_allclose(pipe.flux_ratio(np.array([t, 2 * t]), R, NU),
                               [pipe.flux_ratio(t, R, NU), pipe.flux_ratio(2 * t, R, NU)])


def test_pipe_rejects_negative_time():
    with pytest.raises(ValueError):
        pipe.velocity(RADII, -1.0, R, NU, F_PIPE)


# --- impulsively started plane Couette flow (Morris, Fox & Zhu 1997, eq. 22) --------------
from scipy.special import erfc  # noqa: E402

from sph.analytic import couette  # noqa: E402

U = 2.5e-5
T_GAP = (2 * D) ** 2 / NU  # viscous time of the gap


def test_couette_zero_at_start_inside_the_gap():
    u = couette.velocity(Y, 0.0, D, NU, U)
    assert np.all(u[:-1] == 0.0) and u[-1] == U


def test_couette_steady_limit():
    t = 5 * T_GAP  # slowest mode exp(-pi^2 5) ~ 4e-22
    np.testing.assert_allclose(couette.velocity(Y, t, D, NU, U),
                               couette.steady_velocity(Y, D, U), atol=1e-12 * U)
    assert couette.steady_velocity(0.0, D, U) == pytest.approx(U / 2)


def test_couette_no_slip_at_both_walls():
    for tau in (1e-6, 1e-3, 0.05, 1.0):
        u = couette.velocity(np.array([-D, D]), tau * T_GAP, D, NU, U)
        assert abs(u[0]) < 1e-10 * U and u[1] == pytest.approx(U, abs=1e-10 * U)


@pytest.mark.parametrize("tau", [0.005, 0.05, 0.3])
def test_couette_pde_residual(tau):
    """u_t = nu u_yy by central differences, h = 1e-3 D in y and 1e-4 t in t. The shear layer
    is ~sqrt(nu t) thick, so both sides scale as U / t and the Taylor error h^2 u_yyyy / 12 is
    ~h^2 / (12 nu t) ~ 4e-6 of that at tau = 0.005 (measured 1e-6); rounding and the 1e-12 U
    truncation amplified by 1/h^2 are smaller: 1e-5 U / t has margin."""
    t, y = tau * T_GAP, np.linspace(-0.9 * D, 0.9 * D, 19)
    dt, dy = 1e-4 * t, 1e-3 * D

    def u(y_, t_):
        return couette.velocity(y_, t_, D, NU, U)

    u_t = (u(y, t + dt) - u(y, t - dt)) / (2 * dt)
    u_yy = (u(y + dy, t) - 2 * u(y, t) + u(y - dy, t)) / dy**2
    np.testing.assert_allclose(u_t, NU * u_yy, atol=1e-5 * U / t)


def test_couette_early_time_is_stokes_first_problem():
    # near the moving wall and before the shear layer (~sqrt(nu t)) reaches the far wall the
    # gap is a half space: u = U erfc((d - y) / (2 sqrt(nu t))) (Stokes 1851; Batchelor 1967,
    # section 4.3); the reflection from y = -d is erfc(>= 9) < 1e-36 here. tau = 1e-4 needs
    # ~170 terms of a 1/n series: this checks the small-t truncation.
    t = 1e-4 * T_GAP
    y = D - np.linspace(0.0, 0.1, 11) * 2 * D
    np.testing.assert_allclose(couette.velocity(y, t, D, NU, U),
                               U * erfc((D - y) / (2 * np.sqrt(NU * t))), rtol=0, atol=1e-11 * U)


def test_couette_warns_when_the_term_cap_is_too_small():
    with pytest.warns(RuntimeWarning, match="truncated"):
        couette.velocity(Y, 1e-14 * T_GAP, D, NU, U)


# --- decaying Taylor-Green vortex (Taylor & Green 1937) -----------------------------------
from sph.analytic import taylor_green as tg  # noqa: E402

L, RHO = 1e-3, 1000.0
T_TG = L**2 / NU


@pytest.mark.parametrize("tau", [0.0, 0.003, 0.02])
def test_taylor_green_navier_stokes_residual(tau):
    """u_t + (u.grad) u = -grad p / rho + nu lap u and div u = 0 by central differences
    (h = 1e-3 L; dt = 1e-3 of the decay time; the formula holds for t < 0 too). V_TG gives
    Re = V L / nu = 10, so advection/pressure (~k V^2) and viscous (~nu k^2 V) terms are of the
    same order; the Taylor errors are ~(k h)^2 / 6 ~ 7e-6 of a term: 1e-4 of the largest."""
    V_TG = 10 * NU / L
    t = tau * T_TG
    x, y = np.meshgrid(np.linspace(0.03, 0.97, 9) * L, np.linspace(0.05, 0.95, 7) * L)
    h, dt = 1e-3 * L, 1e-3 / (8 * np.pi**2) * T_TG

    def vel(x_, y_, t_):
        return np.array(tg.velocity(x_, y_, t_, L, NU, V_TG))

    def p(x_, y_):
        return tg.pressure(x_, y_, t, L, NU, V_TG, RHO)

    w = vel(x, y, t)
    w_t = (vel(x, y, t + dt) - vel(x, y, t - dt)) / (2 * dt)
    w_x = (vel(x + h, y, t) - vel(x - h, y, t)) / (2 * h)
    w_y = (vel(x, y + h, t) - vel(x, y - h, t)) / (2 * h)
    lap = (vel(x + h, y, t) + vel(x - h, y, t) + vel(x, y + h, t) + vel(x, y - h, t)
           - 4 * w) / h**2
    grad_p = np.array([(p(x + h, y) - p(x - h, y)) / (2 * h),
                       (p(x, y + h) - p(x, y - h)) / (2 * h)])
    advection = w[0] * w_x + w[1] * w_y
    residual = w_t + advection + grad_p / RHO - NU * lap
    scale = max(np.max(np.abs(advection)), np.max(np.abs(NU * lap)))
    assert scale > 0.1 * 2 * np.pi * V_TG**2 / L * tg.decay_factor(t, L, NU) ** 2
    assert np.max(np.abs(residual)) < 1e-4 * scale
    assert np.max(np.abs(w_x[0] + w_y[1])) < 1e-9 * V_TG / L  # divergence: exact up to rounding


def test_taylor_green_energy_ratio_is_the_box_integral():
    # the mean of |u|^2 on a uniform periodic grid is exact for these few Fourier modes
    x, y = np.meshgrid(np.arange(32) * L / 32, np.arange(32) * L / 32)

    def energy(t):
        u, v = tg.velocity(x, y, t, L, NU, V0)
        return np.mean(u**2 + v**2)

    assert energy(0.0) == pytest.approx(V0**2 / 2, rel=1e-12)
    for tau in (0.0, 0.01, 0.05):
        t = tau * T_TG
        assert tg.kinetic_energy_ratio(t, L, NU) == pytest.approx(energy(t) / energy(0.0),
                                                                   rel=1e-12)
        assert tg.kinetic_energy_ratio(t, L, NU) == pytest.approx(tg.decay_factor(t, L, NU) ** 2)
    assert tg.decay_factor(1.0 / (8 * np.pi**2) * T_TG, L, NU) == pytest.approx(np.exp(-1.0))


def test_taylor_green_is_periodic_and_has_zero_mean_pressure():
    x, y = np.meshgrid(np.arange(16) * L / 16, np.arange(16) * L / 16)
    t = 0.01 * T_TG
    np.testing.assert_allclose(tg.velocity(x + L, y - L, t, L, NU, V0),
                               tg.velocity(x, y, t, L, NU, V0), atol=1e-12 * V0)
    assert abs(np.mean(tg.pressure(x, y, t, L, NU, V0, RHO))) < 1e-12 * RHO * V0**2
