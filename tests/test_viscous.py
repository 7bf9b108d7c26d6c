"""viscous_integrator rkl2 (sph.viscous): the assembled operator is the explicit loop's
viscous term, the super-step is second order and stable far beyond the explicit limit,
the split step agrees with the explicit scheme, and auto keeps the explicit scheme (bit for
bit) where the sound speed limits the step."""
import math

import numpy as np
import pytest

import sph
from sph import budget, solver, viscous
from sph.params import ParameterError, defaults

SHORT = dict(kernel="quintic", length_ratio=0, output_interval=0.05)


def test_rkl2_stability_polynomial_is_second_order_and_bounded():
    """R(z) of s stages: 1 + z + z^2/2 + z^3/9 + ... (Meyer et al. 2014), |R| <= 1 on
    [-(s^2 + s - 2)/2, 0]."""
    def amplification(z, s):
        mu, nu, mut, gt = viscous.rkl2_coefficients(s)
        y0, rate0 = 1.0, z
        prev2, prev1 = y0, y0 + mut[1] * rate0
        for j in range(2, s + 1):
            prev2, prev1 = prev1, (mu[j] * prev1 + nu[j] * prev2 + (1 - mu[j] - nu[j]) * y0
                                   + mut[j] * z * prev1 + gt[j] * rate0)
        return prev1

    for s in (2, 3, 7, 16, 40):
        edge = (s * s + s - 2) / 2
        values = [amplification(z, s) for z in np.linspace(-edge, 0.0, 4001)]
        assert max(abs(v) for v in values) <= 1 + 1e-12
        z = 1e-3
        assert abs(amplification(z, s) - (1 + z + z * z / 2)) < 0.2 * z**3
        assert viscous.stages_for(viscous.STAGE_MARGIN * edge) <= s
    assert viscous.stages_for(0.0) == 2


def _operator_and_explicit(params):
    """The kick's rate (V(v) with the pressure force held) of the split system against
    the explicit loop's acceleration, at one configuration and a random velocity."""
    explicit, _ = solver.build_system(solver.plan(dict(params, viscous_integrator="explicit")))
    split, _ = solver.build_system(solver.plan(dict(params, viscous_integrator="rkl2")))
    solver.start(explicit)
    solver.start(split)
    n = explicit.n_fluid
    velocity = np.random.default_rng(1).normal(size=(n, explicit.dim)) * 1e-5
    for system in (explicit, split):
        system.vel[:n] = system.vforce[:n] = velocity
    for _ in range(3):  # the lagged quantities (smoothing correction) of this velocity
        explicit.compute_forces()
    split.compute_forces()
    y0, rate0, f, base, ring = split._buffers
    smooth = split.smoothing_c / split.nu if split.smoothing_c > 0 else 0.0
    viscous.rkl2_superstep(split.vel.copy(), n, split.nlist.offsets, split.operator,
                           np.asarray(split.force), split.acc, 0.0,
                           *viscous.rkl2_coefficients(2), smooth, y0, rate0, ring, f, base)
    # the whole acceleration the measurements see is the super-step's first rate
    np.testing.assert_allclose(split.acceleration(), rate0, rtol=0, atol=1e-14 * np.abs(rate0).max())
    return rate0, explicit.acc[:n]


@pytest.mark.parametrize("params", [
    dict(particles_across=12),  # tensor correction, quadratic walls
    dict(particles_across=12, wall_velocity="morris"),
    dict(scene="couette", particles_across=12),  # moving walls
    dict(scene="pipe", particles_across=8),  # 3D, trace correction, curved walls
    dict(scene="taylor_green", particles_across=16, length_ratio=3.0),  # smoothing correction
], ids=["channel", "morris", "couette", "pipe", "taylor_green"])
def test_assembled_operator_is_the_explicit_viscous_term(params):
    """With the positions fixed the viscous term (Laplacian correction, wall model with its
    body-force source, smoothing correction) is affine in v; its assembled form is the
    explicit loop's to round-off."""
    split, explicit = _operator_and_explicit(dict(SHORT, t_end=0.1, **params))
    scale = np.abs(explicit).max()
    assert np.abs(split - explicit).max() <= 1e-13 * scale


def _velocities(step, steps, across=12):
    """Fluid velocities after ``steps`` split steps of ``step`` from rest (channel)."""
    info = solver.plan(dict(SHORT, particles_across=across, t_end=1.0,
                            viscous_integrator="rkl2"))
    system, _ = solver.build_system(info)
    solver.start(system)
    for _ in range(steps):
        system.step(step)
    return system.vel[: system.n_fluid].copy(), info


def test_split_step_is_second_order_in_time():
    """Halving dt (24, 12, 6 x the explicit step) shrinks the change of the velocity by
    ~4; the first step's explicit limit is far exceeded."""
    dt = 0.02
    coarse, info = _velocities(dt, 8)
    middle, _ = _velocities(dt / 2, 16)
    fine, _ = _velocities(dt / 4, 32)
    assert dt / info["explicit_dt"] > 20
    first = np.abs(coarse - middle).max()
    second = np.abs(middle - fine).max()
    assert 3.4 <= first / second <= 4.6, (first, second)


def test_stable_far_beyond_the_explicit_limit():
    """At the acoustic limit, ~700 explicit viscous steps in one, the channel settles on
    its steady profile (a fixed point of the split step: the kicks hold the pressure
    force) and stays there: its error, which grows as the rows slide along the walls, is
    the explicit scheme's at the same simulated time, and nothing moves across."""
    case = dict(SHORT, particles_across=20, t_end=3.0, output_interval=0.25)
    ds = sph.run(dict(case, viscous_integrator="rkl2", dt_accuracy=100.0))
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["dt"] / ds.attrs["explicit_dt"] > 500
    assert ds.attrs["viscous_stages_per_half_step"] > 15
    explicit = sph.run(dict(case, t_end=3.5, viscous_integrator="explicit"))
    late = ds.simulated_time.values > 2.0  # steady: the start-up has decayed to < 1e-7
    expected = np.interp(ds.simulated_time.values[late], explicit.simulated_time.values,
                         explicit.error_l2.values)
    np.testing.assert_allclose(ds.error_l2.values[late], expected, rtol=0.05)
    assert np.all(np.abs(ds.velocity_y.values[-1]) < 1e-3 * ds.attrs["reference_speed"])


def test_default_agrees_with_the_explicit_scheme():
    """A short start-up run: auto (rkl2 here) within 25 % of the explicit scheme's error,
    final and time-averaged, in far fewer force passes, and the difference is rkl2's time
    error: it falls more than 2.5x when dt_accuracy halves. Measured: 2.2e-5 of error_l2
    (21 % of the explicit 1.05e-4; 1.8e-5 of 1.9e-4 before the smoothing correction's
    wall taper lowered the space error), then 7.1e-6, then 4.8e-7 at a quarter."""
    case = dict(SHORT, particles_across=16, t_end=0.25, output_interval=0.01)
    auto, explicit = sph.run(case), sph.run(dict(case, viscous_integrator="explicit"))
    finer = sph.run(dict(case, dt_accuracy=defaults()["dt_accuracy"] / 2))
    assert auto.attrs["viscous_integrator_applied"] == "rkl2"
    for values in (lambda ds: ds.error_l2.values[-1], lambda ds: ds.error_l2.values.mean()):
        assert abs(values(auto) - values(explicit)) <= 0.25 * values(explicit)
    final = {name: abs(ds.error_l2.values[-1] - explicit.error_l2.values[-1])
             for name, ds in (("auto", auto), ("finer", finer))}
    assert final["finer"] < final["auto"] / 2.5, final
    assert auto.attrs["pair_passes"] < 0.25 * explicit.attrs["pair_passes"]


def test_auto_keeps_the_explicit_scheme_where_the_sound_speed_binds():
    """Re 100 (v0 = 0.1): the acoustic limit is below the viscous one, auto is explicit,
    bit for bit; at the thesis's Re 0.0125 auto is rkl2."""
    case = dict(SHORT, particles_across=12, v0=0.1, t_end=0.002, output_interval=0.001)
    info = sph.plan(case)
    assert info["viscous_integrator_applied"] == "explicit"
    assert info["dt"] == info["explicit_dt"] < 0.125 * info["h"] ** 2 / 1e-6
    auto, explicit = sph.run(case), sph.run(dict(case, viscous_integrator="explicit"))
    for name in auto.data_vars:
        np.testing.assert_array_equal(auto[name].values, explicit[name].values, err_msg=name)
    assert sph.plan(dict(case, v0=1.25e-5))["viscous_integrator_applied"] == "rkl2"


def test_rkl2_needs_a_wall_model_affine_in_the_own_velocity():
    with pytest.raises(ParameterError, match="viscous_integrator"):
        sph.plan(dict(SHORT, particles_across=12, t_end=0.1, wall_velocity="adami",
                      viscous_integrator="rkl2"))
    info = sph.plan(dict(SHORT, particles_across=12, t_end=0.1, wall_velocity="adami"))
    assert info["viscous_integrator_applied"] == "explicit"


def test_schedule_ramps_from_the_explicit_step_and_counts_its_steps():
    schedule = viscous.Schedule(1e-5, 1e-2, 0.1)
    assert schedule.step(0.0) == 1e-5 and schedule.step(0.05) == pytest.approx(5e-3)
    assert schedule.step(1.0) == 1e-2
    exact = schedule.steps_to(5.0)
    closed = schedule.steps_to(5.0, exact_below=3)
    assert abs(closed - exact) <= 2
    info = sph.plan(dict(SHORT, particles_across=40, t_end=0.5))
    assert info["steps"] == info["schedule"].steps_to(0.5)


def test_plan_counts_the_stages_as_passes():
    """The work guard and the Slurm requests see rkl2's passes (force pass + stages)."""
    case = dict(SHORT, particles_across=40, t_end=0.5)
    rkl2, explicit = sph.plan(case), sph.plan(dict(case, viscous_integrator="explicit"))
    assert rkl2["stages_estimate"] >= 2 and explicit["stages_estimate"] == 0
    assert rkl2["pair_passes_per_step"] == pytest.approx(
        1 + 2 * rkl2["stages_estimate"] * viscous.STAGE_PASS_COST)
    assert budget.pair_passes(explicit) == explicit["steps"]
    assert math.isclose(budget.cpu_hours(rkl2) / budget.cpu_hours(explicit),
                        budget.pair_passes(rkl2) / budget.pair_passes(explicit))
    assert budget.pair_passes(rkl2) < 0.1 * budget.pair_passes(explicit)
