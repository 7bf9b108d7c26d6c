"""Per-case cluster requests from sph.study.resources (no cluster needed)."""
import pytest

from sph import kernels
from sph.study import resources
from sph.params import ParameterError, validate
from sph.study.resources import estimate_resources, explain_resources

SMALL = {"particles": 100, "t_end": 0.05, "output_interval": 0.01}
LARGE = {"particles": 1_000_000, "t_end": 0.6}


def test_returns_integer_memory_and_minutes():
    r = estimate_resources(SMALL)
    assert set(r) == {"mem_mb", "runtime"}
    assert all(isinstance(v, int) for v in r.values())


def test_floors_hold_for_tiny_cases():
    r = estimate_resources(SMALL)
    assert r["mem_mb"] == resources.MIN_MEM_MB >= 1000
    assert r["runtime"] == resources.MIN_RUNTIME_MIN >= 5


def test_large_cases_ask_for_more():
    small, large = estimate_resources(SMALL), estimate_resources(LARGE)
    assert large["mem_mb"] > small["mem_mb"]
    assert large["runtime"] > small["runtime"]


@pytest.mark.parametrize("key, low, high", [
    ("particles", 40_000, 400_000),  # more particles: more memory and time
    ("t_end", 0.6, 6.0),  # longer simulated time: more steps
])
def test_monotone_in_case_size(key, low, high):
    base = {"particles": 40_000, "t_end": 0.6}
    a = explain_resources({**base, key: low})
    b = explain_resources({**base, key: high})
    assert b["estimated_seconds"] > a["estimated_seconds"]
    assert b["runtime"] >= a["runtime"]
    assert b["mem_mb"] >= a["mem_mb"]


def test_threads_shorten_the_runtime():
    one = explain_resources({**LARGE, "threads": 1})
    eight = explain_resources({**LARGE, "threads": 8})
    assert eight["runtime"] < one["runtime"]
    assert eight["mem_mb"] == one["mem_mb"]


def test_retries_ask_for_more():
    first, second = estimate_resources(SMALL, 1), estimate_resources(SMALL, 2)
    assert second["mem_mb"] == 2 * first["mem_mb"]
    assert second["runtime"] == 2 * first["runtime"]


def test_throughput_can_be_calibrated(monkeypatch):
    slow = explain_resources(LARGE, pairs_per_second=1e6)
    fast = explain_resources(LARGE, pairs_per_second=1e9)
    assert slow["runtime"] > fast["runtime"]
    monkeypatch.setenv("SPH_PAIRS_PER_SECOND", "1e6")
    assert explain_resources(LARGE)["runtime"] == slow["runtime"]


def test_case_size_follows_the_time_step_formula():
    """steps = t_end / dt with dt = dt_factor min(0.25 h/(c0+v0), 0.125 h^2/nu / s,
    0.25 sqrt(h/F)), the quintic default dt_factor 1.5 and s the smoothing correction's
    stiffening 1 + c / (1.5 x 0.125 h^2) (the explicit step; rkl2's: test_viscous)."""
    size = resources.case_size({"particles": 10_000, "length_ratio": 4.0,
                                "viscous_integrator": "explicit"})
    across = (10_000 / 4.0) ** 0.5  # 50
    h = 0.8 * 1e-3 / across  # the quintic default h/dx
    nu, v0 = 1e-6, 1.25e-5
    stiffening = 1 + kernels.smoothing_coefficient(kernels.KERNELS["quintic"].code, h, 3.0, 2) / (
        1.5 * 0.125 * h * h)
    dt = 1.5 * min(0.25 * h / (11 * v0), 0.125 * h * h / nu / stiffening,
             0.25 * (h / (2 * nu * v0 / 0.5e-3 ** 2)) ** 0.5)
    assert size["fluid_particles"] == 10_000
    assert size["steps"] == pytest.approx(0.6 / dt, rel=1e-3, abs=60)  # rounded per output
    assert 15 * 10_000 < size["estimated_pair_interactions"] < 30 * 10_000


def test_particles_across_cases_work():
    r = estimate_resources({"particles_across": 20, "length_ratio": 0})
    assert r["mem_mb"] >= 1000 and r["runtime"] >= 5


def test_invalid_parameters_are_reported():
    with pytest.raises(ParameterError):
        estimate_resources({"particles": -1})
