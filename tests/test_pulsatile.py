"""Pulsatile driving (womersley, pulse_*; sph.scenes.pulsation): refused input, the reference
speed and the time step, the steady path untouched, the trapezoidal integration of the driving,
and short runs from rest against the exact series (sph.analytic.pulsatile_*): convergence, the
phase of the flux, the wall shear stress, pure oscillation (the flow reverses), the oscillating
wall. D = 1 mm, nu = 1e-6: at alpha = 4 the period is T = 2 pi R^2 / (nu alpha^2) = 0.098 s,
so t_end = 0.3 s is 3.05 periods from rest."""
import math

import numpy as np
import pytest

import sph
from sph import scenes
from sph.analytic import pulsatile_channel, pulsatile_pipe
from sph.analytic.pulsatile import Waveform, harmonic_fit, peak_rms
from sph.params import ParameterError
from sph.scenes import pulsation
from sph.solver import build_system, plan

R, NU = 5e-4, 1e-6
ALPHA4 = dict(womersley=4.0, length_ratio=0, t_end=0.3, output_interval=0.005)
OSCILLATION = dict(ALPHA4, pulse_mean=0.0)  # F = F_v0 cos(omega t): the flow reverses


def run(**params):
    ds = sph.run(params)
    assert ds.attrs["status"] == "completed", ds.attrs["divergence_reason"]
    return ds


def last_period(ds):
    return ds.simulated_time.values >= ds.attrs["last_period_start"] - 1e-12


@pytest.mark.parametrize("bad, name", [
    (dict(womersley=-4.0), "womersley"),
    (dict(womersley=0.0), "womersley"),
    (dict(pulse_amplitude=0.5), "pulse_amplitude"),  # a pulsation without its frequency
    (dict(pulse_mean=0.0), "pulse_mean"),
    (dict(pulse_harmonics="0.5:30"), "pulse_harmonics"),
    (dict(womersley=4.0, pulse_harmonics="0.5"), "pulse_harmonics"),
    (dict(womersley=4.0, pulse_harmonics="0.5:30,x:1"), "pulse_harmonics"),
    (dict(womersley=4.0, pulse_harmonics="-0.5:30"), "pulse_harmonics"),
    (dict(womersley=4.0, pulse_harmonics="0.5:nan"), "pulse_harmonics"),
    (dict(womersley=4.0, pulse_mean=0.0, pulse_amplitude=0.0), "pulse_amplitude"),
    (dict(womersley=4.0, body_force=0.0), "body_force"),
    (dict(womersley=4.0, scene="taylor_green", diameter=0.1, v0=1e-3, length_ratio=3.0,
          particles_across=None, particles=400), "womersley"),
])
def test_bad_pulsation_is_refused_before_any_work(bad, name):
    params = dict(dict(particles_across=10, length_ratio=0), **bad)
    with pytest.raises(ParameterError) as refused:
        plan({k: v for k, v in params.items() if v is not None})
    assert refused.value.name == name


def test_harmonics_enter_the_waveform_in_order():
    p = sph.params.validate(dict(womersley=4.0, pulse_mean=0.5, pulse_amplitude=2.0,
                                 pulse_harmonics="0.5:30, 0.25:-60"))
    shape = pulsation.pulse(p)
    assert shape.omega == pytest.approx(NU * 16 / R**2)
    np.testing.assert_allclose(shape.harmonics, [(2.0, 0.0), (0.5, math.pi / 6),
                                                 (0.25, -math.pi / 3)], rtol=1e-15)
    t = 0.0123
    w = shape.omega
    expected = 0.5 + 2 * np.cos(w * t) + 0.5 * np.cos(2 * w * t + np.pi / 6) \
        + 0.25 * np.cos(3 * w * t - np.pi / 3)
    assert shape.factor(t) == pytest.approx(expected, rel=1e-14)
    assert shape.waveform(3.0)(t) == pytest.approx(3 * expected, rel=1e-14)
    h = 1e-7  # the rate and the integral against finite differences / quadrature
    assert shape.rate(t) == pytest.approx((shape.factor(t + h) - shape.factor(t - h)) / (2 * h),
                                          rel=1e-6)
    s = np.linspace(0, t, 2001)
    samples = np.array([shape.factor(x) for x in s])
    quadrature = float(np.sum(0.5 * (samples[1:] + samples[:-1]) * np.diff(s)))
    assert shape.integral(t) == pytest.approx(quadrature, rel=1e-6)


@pytest.mark.parametrize("alpha", [0.5, 4.0, 20.0, 60.0])
@pytest.mark.parametrize("scene", ["poiseuille", "pipe"])
def test_reference_speed_is_the_periodic_centreline_peak(scene, alpha):
    """One harmonic: the closed-form peak equals the largest centre-line speed of the exact
    periodic state (sampled finely); with harmonics it bounds it."""
    for harmonics, mean in (("", 1.0), ("", 0.0), ("0.5:30,0.3:100", 0.4)):
        info = plan(dict(scene=scene, particles_across=10, length_ratio=0, womersley=alpha,
                         pulse_mean=mean, pulse_harmonics=harmonics))
        shape = pulsation.pulse(info["params"])
        waveform = shape.waveform(info["body_force"][0])
        module = pulsatile_pipe if scene == "pipe" else pulsatile_channel
        t = np.linspace(0, shape.period, 4001)
        peak = np.abs(module.centreline_velocity(t, R, NU, waveform, periodic=True)).max()
        if harmonics:
            assert info["reference_speed"] >= peak * (1 - 1e-9)
        else:
            assert info["reference_speed"] == pytest.approx(peak, rel=1e-6)


def test_time_step_resolves_the_driving_period():
    """At alpha = 20 the viscous limit alone gives 8 steps a period at 20 across (pipe)."""
    steady = plan(dict(scene="pipe", particles_across=20, length_ratio=0))
    info = plan(dict(scene="pipe", particles_across=20, length_ratio=0, womersley=20.0))
    period = info["driving_period"]
    assert period / steady["dt"] < 10
    assert info["dt"] == pytest.approx(info["dt_factor"] * period / 64)
    slow = plan(dict(scene="pipe", particles_across=20, length_ratio=0, womersley=1.0))
    assert slow["dt"] == steady["dt"]  # where the period is long the viscous limit binds
    # harmonics: the highest one's period (k = 3 here; the zero amplitude of k = 4 is none)
    harmonic = plan(dict(scene="poiseuille", particles_across=20, length_ratio=0,
                         womersley=10.0, pulse_harmonics="0.5:30,0.2:-60,0:0"))
    assert harmonic["dt"] == pytest.approx(harmonic["dt_factor"] * harmonic["driving_period"]
                                           / 3 / 64)
    # a period too short for max_steps is refused naming womersley
    with pytest.raises(ParameterError) as refused:
        plan(dict(particles_across=20, length_ratio=0, womersley=1e4))
    assert refused.value.name == "womersley"


def test_steady_cases_take_the_steady_path(monkeypatch):
    """No driving: the core keeps its constant force and no wall acceleration. A driving that
    returns the steady values gives the steady run (to round-off: the wall model then reads
    F - 0 through another compiled branch)."""
    params = dict(particles_across=10, length_ratio=0, t_end=0.05, output_interval=0.025)
    system, scene = build_system(plan(params))
    assert scene.driving is None and system.wall_acceleration is None
    steady = run(**params)
    original = scenes.build

    def constant(p):
        built = original(p)
        built.driving = lambda t: (built.body_force, 1.0, 0.0)
        return built

    monkeypatch.setattr(scenes, "build", constant)
    driven = run(**params)
    np.testing.assert_allclose(driven.velocity_x.values, steady.velocity_x.values,
                               rtol=1e-12, atol=1e-12 * steady.attrs["reference_speed"])


@pytest.mark.parametrize("mean", [1.0, 0.0])
def test_periodic_box_integrates_the_driving_trapezoidally(mean):
    """walls: false: no force but the driving acts on the mean velocity, so it is the step's
    trapezoidal sum of F, whose error against int F dt is exactly
    S (1 - (omega dt / 2) cot(omega dt / 2)) |sin(omega t)| / omega ~ S omega dt^2 / 12:
    second order, and a force taken half a step off (first order) fails this by far."""
    params = dict(particles_across=12, walls=False, womersley=4.0, pulse_mean=mean,
                  length_ratio=0, t_end=0.1, output_interval=0.005,
                  viscous_integrator="explicit")  # the step's rule, not rkl2's stages
    errors = {}
    for factor in (1.0, 0.5):
        ds = run(**params, dt_factor=factor)
        dt, omega, scale = ds.attrs["dt"], ds.attrs["driving_angular_frequency"], ds.attrs["body_force"]
        t = ds.simulated_time.values
        exact = scale * (mean * t + np.sin(omega * t) / omega)
        error = np.abs(ds.mean_velocity_x.values - exact)
        x = omega * dt / 2
        predicted = scale * (1 - x / np.tan(x)) * np.abs(np.sin(omega * t)) / omega
        np.testing.assert_allclose(error, predicted, rtol=1e-3, atol=1e-9 * scale / omega)
        errors[factor] = error.max()
    assert errors[1.0] / errors[0.5] == pytest.approx(4.0, rel=0.01)


@pytest.fixture(scope="module")
def oscillating_channel():
    """Pure oscillation (F_s = 0), alpha = 4, 10 and 20 across: about 1 and 3 s."""
    return {n: run(particles_across=n, **OSCILLATION) for n in (10, 20)}


def test_pure_oscillation_reverses_and_converges_at_second_order(oscillating_channel):
    errors = {}
    for n, ds in oscillating_channel.items():
        last = last_period(ds)
        flux, exact = ds.flux.values[last], ds.flux_exact.values[last]
        assert flux.min() < -0.9 * exact.max() and flux.max() > 0.9 * exact.max()  # reverses
        assert np.all(np.isfinite(ds.error_l2.values))
        errors[n] = ds.error_l2.values[last].max()
        assert errors[n] == pytest.approx(ds.attrs["error_l2_last_period"])
    # measured 0.98 % and 0.23 % (order 2.1); 1.8 leaves room for the coarse grid, not for
    # first order
    assert errors[20] <= errors[10] / 2**1.8, errors
    assert errors[20] < 3e-3, errors


def test_flux_phase_within_the_bound_the_velocity_error_sets(oscillating_channel):
    """At coarse resolution (10 across) the phase of the flux can be off only as far as the
    velocity error allows: the flux error per unit width e(t) is the mean of the particles'
    velocity errors (equal masses), so |e| <= their RMS = error_l2 x N / sqrt(n) (Cauchy-
    Schwarz; N the exact field's peak norm over the period), the first harmonic of e is at
    most 2 max |e|, and a phasor error |e^| turns the exact flux phasor |Q^| by at most
    asin(|e^| / |Q^|). With the measured error_l2 (about 1 %) the bound is about 1.2 degrees;
    the driving taken half a step late would lag by omega dt / 2 = 2.2 degrees."""
    ds = oscillating_channel[10]
    shape = pulsation.pulse(sph.params.validate(dict(womersley=4.0, pulse_mean=0.0)))
    waveform = shape.waveform(ds.attrs["body_force"])
    y = ds.position_y.values[-1]
    start = ds.attrs["last_period_start"]
    norm = max(peak_rms(lambda s: pulsatile_channel.velocity(y, s, R, NU, waveform),
                        np.ones_like(y), k * shape.period, shape.period)
               for k in (math.floor(start / shape.period), math.ceil(start / shape.period)))
    largest = 2 * R * ds.attrs["error_l2_last_period"] * norm / math.sqrt(len(y))
    bound = math.degrees(math.asin(2 * largest / ds.attrs["flux_amplitude_exact"]))
    assert 0.5 < bound < 2.0, bound  # meaningful: below the half-step lag
    assert abs(ds.attrs["flux_phase_error"]) <= bound
    assert abs(ds.attrs["flux_amplitude_error"]) < 0.01


def test_wall_shear_stress_from_the_momentum_balance(oscillating_channel):
    """The mean wall stress from the force pass (A/P)(F - <a_x>) against the exact -nu du/dn:
    measured +0.075 % / -0.48 degrees at 20 across (the Stokes layer delta = 3.5 dx), and
    -0.98 % / -1.03 degrees at 10 (delta = 1.8 dx). At 10 across the smoothing correction
    costs amplitude (-0.035 % without it) and its wall taper phase (-0.47 degrees
    untapered: the tapered pair sum is a small net force, which this balance reads as
    wall stress), while both lower error_l2 1.5x each; the phase settles at about -0.5
    degrees from 20 across on, tapered or not (-0.51 / -0.53 at 40, rkl2). Bounds:
    amplitude 0.5 % at 20 across and 1.5 % at 10, falling with resolution; phase 0.6
    degrees at 20 across and 1.5 at 10; every output of the last period within 2 % of the
    exact amplitude at 20 across and 3 % at 10 (measured 2.04 %: a 1-degree lag alone is
    1.75 %)."""
    bounds = {10: (1.5e-2, 1.5, 0.03), 20: (5e-3, 0.6, 0.02)}
    for n, ds in oscillating_channel.items():
        amplitude, phase, each = bounds[n]
        assert abs(ds.attrs["wall_shear_stress_amplitude_error"]) < amplitude, n
        assert abs(ds.attrs["wall_shear_stress_phase_error"]) < phase, n
        last = last_period(ds)
        deviation = np.abs(ds.wall_shear_stress - ds.wall_shear_stress_exact).values[last]
        assert deviation.max() < each * ds.attrs["wall_shear_stress_amplitude_exact"], n
    coarse, fine = (abs(oscillating_channel[n].attrs["wall_shear_stress_amplitude_error"])
                    for n in (10, 20))
    assert fine < coarse / 4


def test_flux_against_the_exact_flow_through_the_same_quadrature(oscillating_channel):
    """The flux is a mass-weighted mean over the particle rows, a midpoint quadrature whose
    own error for the exact flow (flux_quadrature_bias) is O(dx^2): about 4x smaller at 20
    than at 10 across. Against the exact flow through that quadrature, the flux amplitude
    is within 0.5 % at 10 and 0.1 % at 20 across (measured -0.31 % and -0.03 %)."""
    bias = {n: ds.attrs["flux_quadrature_bias"] for n, ds in oscillating_channel.items()}
    assert bias[10] > 0 and 3.0 < bias[10] / bias[20] < 5.0, bias
    for n, bound in ((10, 5e-3), (20, 1e-3)):
        assert abs(oscillating_channel[n].attrs["flux_amplitude_error_sampled"]) < bound, n


def test_womersley_pipe_converges():
    """3D pipe, alpha = 4, default driving F_o / F_s = 1, 8 and 12 across (about 2 and 5 s):
    second order, and the flux follows the exact amplitude and phase. The amplitude
    against the exact flow through the particles' own quadrature (measured -1.06 % and
    -0.18 %): against the analytic flux it carries that quadrature's O(dx^2) bias, +2.9 %
    at 8 across, which the physics error offset (+0.93 % before the smoothing
    correction's wall taper, +1.88 % after)."""
    errors = {}
    for n in (8, 12):
        ds = run(scene="pipe", particles_across=n, **ALPHA4)
        errors[n] = ds.attrs["error_l2_last_period"]
        assert abs(ds.attrs["flux_amplitude_error_sampled"]) < 0.015, n
        assert abs(ds.attrs["flux_phase_error"]) < 1.0, n
    assert errors[12] <= errors[8] / 1.5**1.8, errors


def test_oscillating_wall_converges_with_its_acceleration_in_the_wall_model():
    """Stokes' second problem in a gap (couette, the upper wall at v0 cos(omega t)). The
    quadratic wall model takes F - a_w at an accelerating wall: without it the error at
    20 across is 1.75 % (measured), with it 0.65 %; second order from 10 to 20 across."""
    errors = {n: run(scene="couette", particles_across=n, **OSCILLATION).attrs[
        "error_l2_last_period"] for n in (10, 20)}
    assert errors[20] <= errors[10] / 2**1.8, errors
    assert errors[20] < 1e-2, errors
