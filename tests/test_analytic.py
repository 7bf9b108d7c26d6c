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
