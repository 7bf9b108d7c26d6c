"""Short physics runs against the analytic solution and conservation laws."""
import numpy as np
import pytest

import sph

SHORT = dict(length_ratio=0, output_interval=0.125, t_end=0.5)  # D = 1 mm: nu t/d^2 = 0.5 and 2


def errors(kernel, across, **extra):
    ds = sph.run(dict(SHORT, kernel=kernel, particles_across=across, **extra))
    assert ds.attrs["status"] == "completed"
    return ds.error_l2.sel(time=[0.125, 0.5]).values


@pytest.mark.parametrize("kernel", ["gaussian", "quadratic", "cubic", "quintic", "wendland"])
def test_error_falls_with_resolution(kernel):
    coarse, fine = errors(kernel, 10), errors(kernel, 20)
    # second order expected; demanding a factor 2.5 leaves room for the coarse-grid pre-asymptotics
    assert np.all(fine < coarse / 2.5), (coarse, fine)
    assert np.all(fine < 0.01)


def test_best_kernel_accuracy_and_order():
    e20, e40 = errors("quintic", 20), errors("quintic", 40)
    assert np.all(e40 <= 1e-3), e40  # the bound: 0.1 % at 40 across, both times
    order = np.log2(e20 / e40)
    assert np.all(order >= 1.8), order


@pytest.mark.slow
def test_best_kernel_at_80_across():
    e40, e80 = errors("quintic", 40), errors("quintic", 80)
    assert np.all(e80 <= 3e-4), e80
    # start-up (nu t/d^2 = 0.5): second order. At steady state the quadratic wall model is
    # exact for the parabola, so the error is at its floor (~1e-5) and has no order to show.
    assert np.log2(e40[0] / e80[0]) >= 1.8
    assert e80[1] <= 3e-5


def test_fluid_at_rest_stays_at_rest():
    ds = sph.run(dict(kernel="quintic", particles_across=12, length_ratio=0, body_force=0.0,
                      t_end=0.1, output_interval=0.05))
    assert ds.attrs["status"] == "completed"
    speeds = np.hypot(ds.velocity_x, ds.velocity_y)
    assert float(speeds.max()) < 1e-12 * 1.25e-5
    assert float(ds.max_density_deviation.max()) < 1e-9


@pytest.mark.parametrize("kernel", ["quintic", "cubic"])
def test_momentum_without_walls_grows_as_force_times_time(kernel):
    """Periodic in x and y: internal forces cancel pairwise, so d<u>/dt = F exactly."""
    ds = sph.run(dict(kernel=kernel, particles_across=12, length_ratio=0, walls=False,
                      jitter=0.1, seed=3, t_end=0.2, output_interval=0.05))
    assert ds.attrs["status"] == "completed"
    force = ds.attrs["body_force"]
    np.testing.assert_allclose(ds.mean_velocity_x.values, force * ds.simulated_time.values,
                               rtol=1e-10)


def test_large_time_step_diverges_cleanly():
    ds = sph.run(dict(kernel="quintic", particles_across=10, length_ratio=0, dt_factor=8,
                      t_end=0.5, output_interval=0.01, viscous_integrator="explicit"))
    assert ds.attrs["status"] == "diverged"
    assert ds.attrs["divergence_reason"]
    assert 0 < ds.attrs["divergence_step"] < ds.attrs["steps"] + 1
    assert 0 < ds.attrs["divergence_time"] < 0.5
    # what was computed before the blow-up is kept and is finite
    assert ds.sizes["time"] < 50
    assert np.all(np.isfinite(ds.error_l2.values))


def test_runs_are_bitwise_reproducible():
    params = dict(kernel="cubic", particles_across=10, length_ratio=0, jitter=0.1, seed=7,
                  t_end=0.05, output_interval=0.01, threads=2)
    a, b = sph.run(params), sph.run(params)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    assert a.attrs["params_hash"] == b.attrs["params_hash"]


def test_thread_count_does_not_change_results():
    params = dict(kernel="quintic", particles_across=10, length_ratio=0, t_end=0.05,
                  output_interval=0.01)
    one, two = sph.run(dict(params, threads=1)), sph.run(dict(params, threads=2))
    np.testing.assert_array_equal(one.velocity_x.values, two.velocity_x.values)


def test_continuity_density_agrees_with_summation():
    base = dict(kernel="quintic", particles_across=16, length_ratio=0, t_end=0.25,
                output_interval=0.125)
    summed = sph.run(base)
    continuity = sph.run(dict(base, density_method="continuity"))
    assert continuity.attrs["status"] == "completed"
    assert float(continuity.error_l2[-1]) < 1.05 * float(summed.error_l2[-1])


def thesis_cells():
    import yaml
    from pathlib import Path

    reference = yaml.safe_load((Path(__file__).parents[1] / "config/thesis_reference.yaml").read_text())
    for table in reference["tables"]:
        for row in table["rows"]:
            for kernel in reference["kernels"]:
                yield kernel, row["particles"], table["diameter"], row[kernel]


CHEAP_THESIS_CELLS = [c for c in thesis_cells() if c[1] <= 2500 and c[2] == 2e-3]


@pytest.mark.parametrize("kernel,particles,diameter,published", CHEAP_THESIS_CELLS)
def test_thesis_cells_are_beaten(kernel, particles, diameter, published):
    """The cheap cells of Tables 5/6, in the thesis's own metric, final and time-averaged."""
    ds = sph.run(dict(kernel=kernel, particles=particles, diameter=diameter, t_end=0.6,
                      output_interval=0.01, length_ratio=3))
    assert ds.attrs["status"] == "completed"
    ours = 100 * ds.error_thesis.values
    assert ours[-1] < published and ours.mean() < published, (ours[-1], ours.mean(), published)


def test_time_integration_is_second_order():
    """Halving dt_factor (1 -> 0.5 -> 0.25) shrinks the change of the velocity profile by
    ~4 (second order); the issue's bound is 3.4 (a first-order step gives 2). The explicit
    step (rkl2's order: test_viscous)."""
    profiles = [sph.run(dict(SHORT, kernel="quintic", particles_across=12, dt_factor=f,
                             viscous_integrator="explicit",
                             t_end=0.25, output_interval=0.25)).velocity_profile.values
                for f in (1.0, 0.5, 0.25)]
    first = np.abs(profiles[0] - profiles[1]).max()
    second = np.abs(profiles[1] - profiles[2]).max()
    assert first / second >= 3.4, (first, second)


def wall_pressure(body_force):
    """Positions and pressures of the wall particles that fluid reaches, for a channel at
    rest under ``body_force`` (fx, fy), after one force pass with a uniform fluid
    pressure of 100 Pa."""
    from sph import solver

    info = solver.plan(dict(particles_across=12, length_ratio=1, t_end=0.01,
                            output_interval=0.01, body_force=1.0))
    system, _ = solver.build_system(info)
    n = system.n_fluid
    # the fluid rows 0.3 dx along x off the wall particles' columns, as when they slide
    system.pos[:n, 0] = (system.pos[:n, 0] + 0.3 * info["dx"]) % system.periods[0]
    solver.start(system)
    system.force = body_force
    system.summation = False
    system.rho[:n] = sph.equations.density_from_pressure(100.0, system.rho0, system.c0,
                                                         system.gamma, system.tait)
    system.compute_forces()
    # wall particles with fluid within the kernel support (deeper ones are never used)
    depth = np.abs(system.pos[n:, 1]) - 0.5e-3
    reached = depth + 0.5 * info["dx"] < info["support_radius"]
    return system.pos[n:][reached], system.p[n:][reached]


def test_wall_pressure_has_a_head_along_the_normal_only():
    """Adami et al. 2012's wall pressure p_w = <p_f> + rho g . <r_wf>: a force along the
    walls (the channel's driving) is carried by wall shear and must add no pressure; its
    head made a sawtooth along x that pushed the rows sliding past the walls (14.5 % error
    at c0 = 0.1 v0). A force along the normal adds the hydrostatic head, rho g_y times the
    wall particle's depth below the fluid's weighted mean position."""
    _, along = wall_pressure((5.0, 0.0))
    assert len(along) > 0 and np.allclose(along, 100.0, rtol=1e-12)
    position, normal = wall_pressure((0.0, -5.0))
    depth = np.abs(position[:, 1]) - 0.5e-3  # behind the wall surface
    top = position[:, 1] > 0
    # below the bottom wall the head adds (gravity towards -y), above the top one it subtracts
    assert np.all(normal[~top] > 100.0) and np.all(normal[top] < 100.0)
    head = np.abs(normal - 100.0)
    layers = np.unique(np.round(depth / depth.min()))  # 1, 3, 5 half spacings deep
    by_layer = [head[np.round(depth / depth.min()) == k] for k in layers]
    assert len(layers) >= 2 and all(np.ptp(x) < 1e-9 for x in by_layer)  # uniform along x
    assert np.all(np.diff([x[0] for x in by_layer]) > 0)  # deeper, larger head
    assert head.max() < 1000.0 * 5.0 * 2e-3 * 1.01  # at most rho g (support + depth)
