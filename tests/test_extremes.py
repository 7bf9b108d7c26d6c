"""Behaviour at the edges of the stable range, as found by the extremes
studies (config/extended.yaml): what must blow up ends `diverged` promptly
with its reason recorded; what is just inside stays stable and accurate.

Boundaries measured with the defaults (shortest segment, t_end 0.5 s =
steady state): with the second-order step dt_factor 2 is the largest stable
one for quintic and gaussian (2.5 diverges), 1.5 for quadratic, 1 for cubic
and wendland; dt_factor 4 and 8 diverge promptly. With masses from the
ideal lattice (particle_mass=lattice) the random layout exceeds the density
tolerance at the first step, and jitter 0.3 too, unless relaxed; consistent masses start
both at rest density. With the defaults (relaxation and shifting on for disordered
layouts) both run and stay accurate (20 across: random 0.39 %, jitter 0.2 0.50 %;
40 across: 0.25 % and 0.31 %). A tiny sound speed (c0 = 0.1 v0) neither blows up nor
loses accuracy: the channel's flow is uniform along x and divergence-free, so nothing
compresses it (it was 14.5 % off while the wall pressure took Adami's head term along
the body force, see sph.equations.extrapolate_walls). Quintic needs 12 particles across
for < 1 % (1.4 % at 10). At Re 100 the rows sliding past each other need the background
pressure (sph.kernels) to stay a lattice."""
from __future__ import annotations

import math

import pytest

import sph

# the explicit step's boundaries (viscous_integrator rkl2 is not bound by them: test_viscous)
BASE = dict(kernel="quintic", particles_across=12, length_ratio=0, t_end=0.5,
            output_interval=0.05, viscous_integrator="explicit")


def run(**overrides):
    return sph.run({**BASE, **overrides})


def final_error(ds):
    return float(ds["error_l2"].values[-1])


def assert_diverged(ds, reason_word, before):
    assert ds.attrs["status"] == "diverged"
    assert reason_word in ds.attrs["divergence_reason"]
    assert 0 <= float(ds.attrs["divergence_time"]) <= before
    assert int(ds.attrs["divergence_step"]) >= 0
    # the outputs stop at (or before) the divergence: nothing after it is reported
    if ds.sizes["time"]:
        assert float(ds["time"].values[-1]) <= float(ds.attrs["divergence_time"]) + 1e-12


@pytest.mark.parametrize("kernel,across", [("quintic", 12), ("quintic", 16), ("gaussian", 12)])
def test_dt_factor_8_diverges_promptly(kernel, across):
    ds = run(kernel=kernel, particles_across=across, dt_factor=8.0)
    assert_diverged(ds, "speed", before=0.3)


@pytest.mark.parametrize("kernel", ["cubic", "wendland"])
def test_dt_factor_4_diverges_for_the_compact_low_order_kernels(kernel):
    ds = run(kernel=kernel, particles_across=20, dt_factor=4.0)
    assert_diverged(ds, "speed", before=0.5)


@pytest.mark.parametrize("layout,jitter", [("random", 0.0), ("lattice", 0.3)])
def test_disordered_start_with_lattice_masses_exceeds_the_density_tolerance_at_once(
        layout, jitter):
    ds = run(layout=layout, jitter=jitter, particle_mass="lattice", relaxation="none")
    assert_diverged(ds, "density", before=float(ds.attrs["dt"]))
    assert int(ds.attrs["divergence_step"]) == 1
    assert ds.sizes["time"] == 0  # not one output interval reached


@pytest.mark.parametrize("across,dt_factor", [(12, 1.0), (12, 2.0), (16, 1.0), (16, 2.0)])
def test_just_inside_the_stable_range_is_stable_and_accurate(across, dt_factor):
    ds = run(particles_across=across, dt_factor=dt_factor)
    assert ds.attrs["status"] == "completed"
    assert math.isnan(float(ds.attrs["divergence_time"]))
    assert final_error(ds) < 0.01


@pytest.mark.parametrize("layout,jitter", [("random", 0.0), ("lattice", 0.3)])
def test_disordered_start_with_the_defaults_is_stable_and_accurate(layout, jitter):
    """The relaxation and shifting that auto turns on make the strongest disorder run,
    even with lattice masses (the relaxation settles the packing first)."""
    for mass in ("consistent", "lattice"):
        ds = run(layout=layout, jitter=jitter, particle_mass=mass)
        assert ds.attrs["status"] == "completed"
        assert ds.attrs["relaxation_applied"] != "none" and ds.attrs["shifting_applied"] != "none"
        assert final_error(ds) < 0.02


def test_consistent_masses_bring_a_jittered_lattice_close_to_rest_density():
    """With the disordered scheme's wider kernel the exact masses would differ from the
    lattice's by up to 40 % (12 across, jitter 0.1); the fixed point stops short of them,
    with masses within 10 % and the deviation of lattice masses cut at least 20-fold
    (measured 6.3e-3 -> 9.6e-5 after relaxation)."""
    lattice = run(jitter=0.1, t_end=0.01, output_interval=0.01, particle_mass="lattice")
    ds = run(jitter=0.1, t_end=0.01, output_interval=0.01)
    assert ds.attrs["mass_iterations"] > 1
    assert ds.attrs["largest_mass_correction"] < 0.1
    assert (ds.attrs["initial_density_deviation"]
            < 0.05 * lattice.attrs["initial_density_deviation"])
    assert ds.attrs["status"] == "completed"


@pytest.mark.parametrize("dt_factor,status", [(2.5, "completed"), (3.0, "diverged")])
def test_largest_stable_dt_factor_for_quintic_is_2_5(dt_factor, status):
    """Explicit, viscous step: stable to 2.5 and diverging at 3 (without the smoothing
    correction and its shorter step, sph.integrator.viscous_stiffening: 2 and 2.5; in dt,
    4.75e-4 s stable now against 6.25e-4 s then: the correction stiffens the operator)."""
    ds = run(particles_across=16, dt_factor=dt_factor)
    assert ds.attrs["status"] == status
    if status == "completed":
        assert final_error(ds) < 0.01


def test_dt_factor_1_is_still_stable_for_cubic():
    ds = run(kernel="cubic", particles_across=16, dt_factor=1.0)
    assert ds.attrs["status"] == "completed" and final_error(ds) < 0.01


def test_small_jitter_stays_stable():
    ds = run(kernel="cubic", particles_across=20, jitter=0.05)
    assert ds.attrs["status"] == "completed" and final_error(ds) < 0.05


def test_tiny_sound_speed_is_harmless_in_the_channel():
    """c0 = 0.1 v0 (Mach 10) against the default c0 = 10 v0, 16 across: the same error
    (0.0112 % both) since the flow never compresses; with the head term along the body
    force the wall pressure was a sawtooth that so soft a fluid could not resist (14.5 %)."""
    reference = final_error(run(particles_across=16))
    tiny = run(particles_across=16, sound_speed_factor=0.1)
    assert tiny.attrs["status"] == "completed"
    assert final_error(tiny) < 1.1 * reference


@pytest.mark.parametrize("kernel,h_over_dx", [("quintic", 2.5), ("cubic", 2.5)])
def test_wide_support_is_stable_with_the_default_time_step(kernel, h_over_dx):
    """More wall layers stiffen the wall term; the step shrinks with them (sph.integrator):
    before that, quintic at h = 1.5 dx and dt_factor 1.5 diverged within 0.1 s."""
    ds = run(kernel=kernel, h_over_dx=h_over_dx, particles_across=12)
    assert ds.attrs["status"] == "completed" and final_error(ds) < 0.01


@pytest.mark.parametrize("kernel", ["quintic", "gaussian", "cubic", "wendland"])
def test_channel_at_re_100_is_accurate_with_the_defaults_and_not_without_the_background(kernel):
    """Re 100 (v0 = 0.1 m/s), 12 across, t = 0.5 s: the kernel's background pressure keeps
    the sliding rows a lattice (measured 0.047 / 0.32 / 0.33 / 0.63 %); without it they turn
    unstable and the flow ends slow (4.8 / 4.9 / 33 / 26 %). The quadratic kernel has none
    (worse with any) and stays at 3.5 %."""
    ds = run(kernel=kernel, v0=0.1)
    assert ds.attrs["status"] == "completed" and final_error(ds) < 0.01
    assert final_error(run(kernel=kernel, v0=0.1, background_pressure=0.0)) > 0.02


@pytest.mark.parametrize("layout,jitter", [("random", 0.0), ("lattice", 0.2)])
def test_channel_at_re_100_from_disorder_is_accurate_at_40_across_with_the_defaults(
        layout, jitter):
    """Issue 15's disorder target: Re 100, 40 across, to t = 0.5 s, default settings, within
    1 % at every output. Measured 0.24 % (random, largest at the first output) and 0.21 %
    (jitter 0.2). Before the shifted continuity density's mean followed the kernel sum's
    (sph.integrator.System.keep_continuity_mean) the random start drifted to a density
    deviation of 0.1 and was stopped as diverged at t = 0.40 s."""
    ds = sph.run(dict(kernel="quintic", particles_across=40, length_ratio=0, v0=0.1,
                      t_end=0.5, output_interval=0.05, layout=layout, jitter=jitter,
                      threads=2))
    assert ds.attrs["status"] == "completed"
    assert float(ds["error_l2"].max()) < 0.01
