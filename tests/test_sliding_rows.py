"""Rows of particles sliding past each other (a lattice in shear, the channel at Re 100):
the tensor form of the Laplacian correction and the background pressure
(sph.equations.accelerations, tensor_correction; sph.kernels background_pressure)."""
import numpy as np
import pytest

import sph
from sph import equations, kernels, solver
from sph.integrator import System
from sph.params import ParameterError


def sheared_patch(offset, field, tensor, kernel="quintic", half=10):
    """Viscous acceleration (nu = 1) at the centre of a square lattice (spacing 1) whose
    row j is shifted by j * offset along x, for the velocity u = (field(x, y), 0)."""
    k = kernels.get(kernel)
    h = k.h_over_dx
    rows = np.arange(-half, half + 1)
    pos = np.array([(i + j * offset, float(j)) for j in rows for i in rows])
    n = len(pos)
    vel = np.zeros((n, 2))
    vel[:, 0] = field(pos[:, 0], pos[:, 1])
    empty = np.zeros((0, 2))
    system = System(pos=pos, vel=vel, rho=np.ones(n), mass=np.ones(n), wall_normal=empty,
                    wall_distance=np.zeros(0), wall_velocity=empty,
                    wall_curvature=np.zeros(0), wall_axis=empty, n_fluid=n,
                    periods=(0.0, 0.0), kcode=k.code, h=h, sigma=k.sigma[2],
                    support=k.support, nu=1.0, eta2=1e-4 * h * h, force=(0.0, 0.0),
                    rho0=1.0, c0=1.0, gamma=7.0, tait=True, alpha=0.0, summation=False,
                    wall_model=equations.MIRROR, skin=0.5, corrected=True,
                    tensor_corrected=tensor, dx=1.0)
    system.update_neighbours()
    system.compute_forces()  # the moments of this configuration
    system.compute_forces()  # the correction they give
    centre = n // 2
    assert np.allclose(pos[centre], 0.0)
    return system.acc[centre, 0]


FIELDS = {"y^2": (lambda x, y: y * y, 2.0), "x^2": (lambda x, y: x * x, 2.0),
          "xy": (lambda x, y: x * y, 0.0), "x^2+3y^2": (lambda x, y: x * x + 3 * y * y, 8.0)}


@pytest.mark.parametrize("kernel", ["quintic", "wendland"])
@pytest.mark.parametrize("offset", [0.0, 0.25, 0.5])
@pytest.mark.parametrize("name", sorted(FIELDS))
def test_tensor_correction_is_exact_for_every_quadratic_field_on_a_sheared_lattice(
        name, offset, kernel):
    field, laplacian = FIELDS[name]
    assert sheared_patch(offset, field, True, kernel) == pytest.approx(laplacian, abs=1e-9)


def test_trace_correction_weakens_d2u_dy2_where_rows_have_slid():
    """What the tensor form is for: on the aligned lattice the trace is enough; with rows
    slid by half a spacing each, d2u/dy2 (the channel's shear) comes out 0.55 % weak."""
    field, laplacian = FIELDS["y^2"]
    assert sheared_patch(0.0, field, False) == pytest.approx(laplacian, rel=1e-12)
    weak = sheared_patch(0.5, field, False) / laplacian - 1
    assert -0.007 < weak < -0.004


def periodic_box(params):
    info = solver.plan(dict(dict(particles_across=12, length_ratio=0, t_end=0.01,
                                 output_interval=0.01, v0=0.1, walls=False), **params))
    system, _ = solver.build_system(info)
    solver.start(system)
    return system, info


def test_background_pressure_exerts_no_force_on_a_uniform_lattice():
    system, info = periodic_box(dict(background_pressure=10.0))
    assert info["background_pressure_pa"] == pytest.approx(10.0 * 1000 * 0.1**2)
    system.compute_forces()
    # one pair force of the background alone is p_b V |grad W| / rho ~ 1e2-1e3 m/s^2 here
    assert np.abs(system.acc[: system.n_fluid, 1]).max() < 1e-9
    assert np.abs(system.acc[: system.n_fluid, 0] - system.force[0]).max() < 1e-9


def test_background_pressure_conserves_momentum_in_disorder():
    system, _ = periodic_box(dict(background_pressure=10.0, jitter=0.3, relaxation="none"))
    plain, _ = periodic_box(dict(background_pressure=0.0, jitter=0.3, relaxation="none"))
    for s in (system, plain):
        s.compute_forces()
    n = system.n_fluid
    push = system.acc[:n] - plain.acc[:n]  # the background's part, m/s^2
    assert np.abs(push).max() > 1.0  # it pushes the jittered particles (p_b/(rho dx) ~ 1e3)...
    momentum = push * system.mass[:n, None]
    assert np.abs(momentum.sum(axis=0)).max() < 1e-12 * np.abs(momentum).sum()  # ...in pairs


def test_auto_resolves_both_from_the_declared_walls_alone():
    """Walls (rows slide along them in every walled flow) give the tensor form (2D) and the
    kernel's background pressure, whatever t_end, the Reynolds number or the scene."""
    for t_end in (0.01, 0.6):  # the thesis's strain and 100 times it: the same scheme
        for v0 in (1.25e-5, 0.1):
            channel = solver.plan(dict(particles_across=10, length_ratio=0, v0=v0,
                                       t_end=t_end, output_interval=0.01))
            assert channel["tensor_correction_on"]
            assert channel["background_pressure_factor"] == 0.3
            assert channel["background_pressure_pa"] == pytest.approx(0.3 * 1000 * v0**2)
    couette = solver.plan(dict(scene="couette", particles_across=10, length_ratio=0,
                               t_end=0.01, output_interval=0.01))
    assert couette["tensor_correction_on"] and couette["background_pressure_factor"] == 0.3
    quadratic = solver.plan(dict(particles_across=10, length_ratio=0, kernel="quadratic",
                                 v0=0.1, t_end=0.01, output_interval=0.01))
    assert quadratic["background_pressure_pa"] == 0.0  # measured worse with any
    periodic = solver.plan(dict(particles_across=12, length_ratio=0, walls=False,
                                t_end=0.01, output_interval=0.01))
    assert not periodic["tensor_correction_on"] and periodic["background_pressure_pa"] == 0.0
    vortex = solver.plan(dict(scene="taylor_green", particles_across=10, v0=1e-3,
                              diameter=0.1, t_end=1.0, output_interval=1.0))
    assert not vortex["tensor_correction_on"] and vortex["background_pressure_pa"] == 0.0
    pipe = solver.plan(dict(scene="pipe", particles_across=6, length_ratio=0, v0=0.1,
                            t_end=0.01, output_interval=0.01))
    assert not pipe["tensor_correction_on"]  # 2D only
    assert pipe["background_pressure_pa"] == pytest.approx(1.0 * 1000 * 0.1**2)  # 3D's
    with pytest.raises(ParameterError, match="laplacian_correction_form"):
        solver.plan(dict(scene="pipe", particles_across=6, length_ratio=0, t_end=0.01,
                         output_interval=0.01, laplacian_correction_form="tensor"))
    off = solver.plan(dict(particles_across=10, length_ratio=0, t_end=0.01,
                           output_interval=0.01, laplacian_correction=False))
    assert not off["tensor_correction_on"]


def test_a_periodic_box_runs_without_either_bit_for_bit():
    case = dict(particles_across=12, length_ratio=0, walls=False, t_end=0.02,
                output_interval=0.01)
    default = sph.run(case)
    assert default.attrs["background_pressure_applied"] == 0.0
    assert default.attrs["laplacian_correction_applied"] == "trace"
    explicit = sph.run(dict(case, background_pressure=0.0, laplacian_correction_form="trace"))
    assert np.array_equal(default["velocity_x"].values, explicit["velocity_x"].values)
    forced = sph.run(dict(case, jitter=0.1, background_pressure=0.3,
                          laplacian_correction_form="tensor"))
    assert forced.attrs["laplacian_correction_applied"] == "tensor"


def test_channel_at_re_100_stays_a_lattice_and_accurate_with_the_defaults():
    """Without the background pressure the rows near the walls turn unstable from
    round-off at ~0.17 s (20 across) and the flow ends up slow; with the defaults it stays
    within 0.1 % (measured 0.069 % at 0.25 s, 0.051 % at 1 s)."""
    case = dict(particles_across=20, length_ratio=0, v0=0.1, t_end=0.3, output_interval=0.3)
    default = sph.run(case)
    assert default.attrs["background_pressure_applied"] == pytest.approx(3.0)
    assert default.attrs["laplacian_correction_applied"] == "tensor"
    assert float(default["error_l2"][-1]) < 1e-3
    without = sph.run(dict(case, background_pressure=0.0))
    assert float(without["error_l2"][-1]) > 5e-3
