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
