"""The consistent scheme (sph.scheme, sph.integrator, sph.solver): the trajectory is a
function of the physics and the resolution alone, and second order in time wherever the
particles move."""
import numpy as np
import pytest

import sph
from sph import solver

CHANNEL_RE100 = dict(particles_across=12, length_ratio=0, v0=0.1)
COUETTE_RE100 = dict(scene="couette", particles_across=12, length_ratio=0, v0=0.1)
VORTEX_RE100 = dict(scene="taylor_green", particles_across=16, v0=1e-3, diameter=0.1)
SERIES = ("error_l2", "error_max", "mean_velocity_x", "max_density_deviation",
          "simulated_time")


def common_outputs(short, long):
    """The output records of ``short`` and ``long`` at the times both have."""
    times = np.intersect1d(short.time.values, long.time.values)
    assert len(times) >= 2
    return short.sel(time=times), long.sel(time=times)


@pytest.mark.parametrize("case,t1,t2,interval", [
    (CHANNEL_RE100, 0.006, 0.01, 0.002),
    (COUETTE_RE100, 0.006, 0.01, 0.002),
    (VORTEX_RE100, 30.0, 50.0, 10.0)], ids=["channel Re 100", "Couette Re 100", "vortex"])
def test_a_run_to_t1_is_bit_for_bit_the_start_of_a_run_to_t2(case, t1, t2, interval):
    short = sph.run(dict(case, t_end=t1, output_interval=interval))
    long = sph.run(dict(case, t_end=t2, output_interval=interval))
    a, b = common_outputs(short, long)
    names = list(SERIES) + [n for n in ("velocity_profile", "error_decay") if n in a]
    for name in names:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    assert short.attrs["dt"] == long.attrs["dt"]


@pytest.mark.parametrize("case,t_end,coarse,fine", [
    (CHANNEL_RE100, 0.01, 0.005, 0.001),
    (COUETTE_RE100, 0.01, 0.005, 0.001),
    (VORTEX_RE100, 40.0, 20.0, 4.0)], ids=["channel Re 100", "Couette Re 100", "vortex"])
def test_writing_more_often_changes_what_is_written_not_the_trajectory(case, t_end, coarse,
                                                                       fine):
    sparse = sph.run(dict(case, t_end=t_end, output_interval=coarse))
    dense = sph.run(dict(case, t_end=t_end, output_interval=fine))
    assert dense.sizes["time"] == round(t_end / fine) > sparse.sizes["time"]
    a, b = common_outputs(sparse, dense)
    for name in SERIES:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in ("position_x", "velocity_x", "density"):  # the last snapshot
        np.testing.assert_array_equal(sparse[name].values[-1], dense[name].values[-1])


def test_outputs_record_the_exact_time_of_their_step():
    ds = sph.run(dict(CHANNEL_RE100, t_end=0.01, output_interval=0.002))
    dt = ds.attrs["dt"]
    simulated = ds.simulated_time.values
    assert np.all(simulated >= ds.time.values * (1 - 1e-12))
    assert np.all(simulated - ds.time.values < dt)
    np.testing.assert_allclose(simulated / dt, np.round(simulated / dt), atol=1e-9)
    assert ds.attrs["steps"] == round(simulated[-1] / dt)


def velocity_change_ratio(case, steps):
    """|u(f) - u(f/2)| / |u(f/2) - u(f/4)| at a common final time (steps of the largest
    dt), f the kernel's default dt_factor applied to every limit of the step."""
    plan = solver.plan(dict(case, t_end=1.0, output_interval=1.0))
    factor = plan["dt_factor"]
    dt = solver.plan(dict(case, t_end=1.0, output_interval=1.0, dt_factor=factor))["dt"]
    t_end = steps * dt
    fields = []
    for k in range(3):
        ds = sph.run(dict(case, dt_factor=factor / 2**k, t_end=t_end, output_interval=t_end))
        assert ds.attrs["status"] == "completed"
        assert ds.simulated_time.values[-1] == pytest.approx(t_end, rel=1e-9)
        fields.append(np.stack([ds[f"velocity_{c}"].values[-1] for c in "xyz"
                                if f"velocity_{c}" in ds]))
    return (np.linalg.norm(fields[0] - fields[1]) / np.linalg.norm(fields[1] - fields[2]))


@pytest.mark.parametrize("case,steps", [
    # the explicit integrator where the viscous step binds (auto takes rkl2 there, whose
    # step is set by accuracy, not by dt_factor: tests/test_viscous.py)
    (dict(particles_across=16, length_ratio=0, v0=1e-3, viscous_integrator="explicit"), 150),  # Re 1
    (dict(particles_across=16, length_ratio=0, v0=0.1), 1500),  # Re 100: sound-speed step
    (dict(COUETTE_RE100, particles_across=16), 1500),
    # the vortex with its default remedies: continuity density, delta-SPH, smoothing
    # correction and the shift at the drift's midpoint (3.86 measured; 1.66 with the shift
    # after the whole drift: sph.integrator.System.drift_and_shift)
    (dict(VORTEX_RE100, particles_across=25), 50),
    (dict(scene="pipe", particles_across=8, length_ratio=0, v0=0.01,
          viscous_integrator="explicit"), 150),  # Re 10
], ids=["channel Re 1", "channel Re 100", "Couette Re 100", "vortex Re 100", "pipe Re 10"])
def test_time_integration_is_second_order_where_particles_move(case, steps):
    """Second order: halving dt_factor shrinks the change of the velocity field ~4x (the
    issue's bar is 3.4; a first-order step gives 2)."""
    assert velocity_change_ratio(case, steps) > 3.4


@pytest.mark.parametrize("across,steps", [(16, 50), (25, 100)])
def test_the_vortex_shift_by_heuns_rule_stays_second_order_in_dt(across, steps):
    """shift_integrator = heun integrates the shift velocity by Heun's rule, the velocity
    and density with it (sph.integrator.System.heun_shift), from the drift's midpoint:
    the vortex with every remedy on stays second order where the stagnation points squeeze
    its rows and its shift reaches the cap, which forward Euler's does not (measured 3.92
    and 3.72; forward Euler 2.1 and 1.2; Heun from the step's start 3.35 and 3.64)."""
    assert velocity_change_ratio(dict(VORTEX_RE100, particles_across=across,
                                      shift_integrator="heun"), steps) > 3.4


def test_a_walled_shifted_flow_with_heuns_shift_is_second_order_in_dt():
    """The walled channel at Re 100 from a random layout (continuity density, whose mean
    follows the kernel sums with the offset of t = 0: System.start_kernel_sum_offset),
    Heun's shift from the drift's midpoint: 4.20 measured over 1500 steps (2.64 with
    Heun's first stage at the step's start; forward Euler 2.44 over 300 steps, its shift
    at the cap next to the walls)."""
    case = dict(particles_across=16, length_ratio=0, v0=0.1, layout="random",
                shift_integrator="heun")
    assert velocity_change_ratio(case, 1500) > 3.4


def test_heuns_shift_takes_a_second_shift_pass_and_leaves_an_unshifted_run_alone():
    euler = sph.run(dict(VORTEX_RE100, t_end=20.0, output_interval=10.0))
    heun = sph.run(dict(VORTEX_RE100, t_end=20.0, output_interval=10.0,
                        shift_integrator="heun"))
    assert heun.attrs["shifting_applied"].endswith("Heun's rule")
    assert euler.attrs["shifting_applied"].endswith("forward Euler at the drift's midpoint")
    assert not np.array_equal(euler.velocity_x.values[-1], heun.velocity_x.values[-1])
    assert euler.attrs["shift_passes"] == euler.attrs["steps"] > 0
    assert heun.attrs["shift_passes"] == 2 * heun.attrs["steps"]
    lattice = [sph.run(dict(CHANNEL_RE100, t_end=0.004, output_interval=0.002,
                            shift_integrator=rule)) for rule in ("euler", "heun")]
    assert lattice[0].attrs["shifting_applied"] == "none"
    for name in SERIES:
        np.testing.assert_array_equal(lattice[0][name].values, lattice[1][name].values)


def test_the_shift_limits_are_speeds_that_do_not_grow_as_the_step_shrinks():
    """The shift's cap (0.05 dx a step) and its wall limit hold per step of the case's
    reference step (the explicit step at the kernel's default dt_factor), so a shift that
    reaches them is the same velocity at dt and at dt / 2 (per dt, the cap would double at
    dt / 2: the capped vortex's change per halving of dt_factor over 100 steps then grew
    instead of shrinking). A diffusivity 100x the default puts most particles at the cap."""
    info = solver.plan(dict(VORTEX_RE100, t_end=1.0, output_interval=1.0))
    system, _ = solver.build_system(info)
    solver.start(system)
    for _ in range(5):
        system.step(info["dt"])
    system.shift_diffusivity *= 100
    velocities = []
    for dt in (info["dt"], 0.5 * info["dt"]):
        dv, du, drho = (np.zeros_like(x) for x in (system.shift_velocity, system.shift_du,
                                                    system.shift_drho))
        system.shift_rates(dt, system.shift_sums, dv, du, drho)
        velocities.append(dv)
    speed = np.linalg.norm(velocities[0], axis=1)
    cap = 0.05 * system.dx / info["reference_dt"]
    assert np.mean(speed > 0.999 * cap) > 0.5
    assert speed.max() <= cap * (1 + 1e-12)
    np.testing.assert_array_equal(velocities[0], velocities[1])


def test_vortex_decay_is_measured_from_the_energy_the_run_starts_with():
    """After a relaxation (a jittered start) and with consistent masses, the kinetic
    energy ratio is exactly 1 at t = 0: the decay error starts from zero."""
    params = dict(VORTEX_RE100, jitter=0.2, t_end=10.0, output_interval=10.0)
    info = solver.plan(params)
    assert info["relaxation_on"]
    system, scene = solver.build_system(info)
    solver.relax(system, scene, info["params"], info)
    solver.start(system, scene_density=True, consistent_mass=True)
    n = system.n_fluid
    scene.started(system.pos[:n], system.vel[:n], system.mass[:n])
    at_start = scene.extra_measures(system.pos[:n], system.vel[:n], system.mass[:n], 0.0)
    assert at_start["kinetic_energy_ratio"] == pytest.approx(1.0, rel=1e-14)
    assert at_start["error_decay"] < 1e-12


def test_no_choice_of_the_scheme_depends_on_the_run_length():
    keys = ("dt", "tensor_correction_on", "background_pressure_pa", "shifting_on",
            "shift_diffusivity", "density_method", "h", "smoothing_correction_on")
    for case in (dict(particles_across=10, length_ratio=0), CHANNEL_RE100, VORTEX_RE100,
                 dict(particles_across=10, length_ratio=0, jitter=0.1)):
        plans = [solver.plan(dict(case, t_end=t, output_interval=t / k))
                 for t, k in ((0.6, 60), (0.8, 4), (100.0, 1))]
        for key in keys:
            assert len({repr(plan[key]) for plan in plans}) == 1, (case, key)


@pytest.mark.parametrize("scene", ["poiseuille", "pipe"])
def test_a_shifted_lattice_takes_the_continuity_density(scene):
    """shifting = on on a lattice (a combination no auto rule makes) once ran with the
    summation density, whose kernel sum turns each shift into pressure: error_l2 18.8 % in
    the channel and 7.8 % in the pipe at Re 10, 10 across, t = 0.1 s. With the continuity
    density the shifted run stays accurate (measured 0.39 % and 0.53 %; 1 % is the
    stability map's accuracy bound); forcing summation is still allowed, and warned of."""
    case = dict(scene=scene, particles_across=10, length_ratio=0, v0=0.01, t_end=0.1,
                output_interval=0.05, shifting="on")
    info = solver.plan(case)
    assert info["shifting_on"] and info["density_method"] == "continuity"
    assert not info["warnings"]
    ds = sph.run(case)
    assert ds.attrs["density_method"] == "continuity"
    assert float(ds.error_l2.values[-1]) < 0.01
    forced = solver.plan(dict(case, density_method="summation"))
    assert any("shifting with density_method = summation" in w for w in forced["warnings"])
