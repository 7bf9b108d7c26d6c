"""sph.budget: infeasible cases are refused before anything is allocated, by the CLI
(exit 2, no file) and by the pipeline's config check, naming what drives the size."""
import math
import subprocess
import sys

import pytest

import sph
from sph import budget, kernels, study
from sph.params import ParameterError

# (--set assignments, parameter the message must name, text it must contain)
INFEASIBLE = [
    (["particles_across=10000", "length_ratio=1000", "viscous_integrator=explicit"],
     "particles_across", "max_steps"),
    (["particles_across=10000", "length_ratio=1000", "t_end=0.03"], "particles_across",
     "particles fit in"),
    # 1e7 particles need ~20 GB by the model: refused wherever less is available; the
    # limit is set so that the test does not depend on this machine's memory
    (["particles=10000000", "max_memory_mb=8000"], "particles", "particles fit in 8000 MB"),
    # where the memory is there (24 GB here), ~28,000 CPU hours with the explicit step:
    # refused as never finishing (rkl2's ~50 CPU hours would run)
    (["particles=10000000", "max_memory_mb=1e9", "viscous_integrator=explicit"], "particles",
     "max_cpu_hours = 1000"),
    (["particles=10000000"], "particles", ""),  # by memory or by work, whichever comes first
    (["dt_factor=1e-300"], "dt_factor", "max_steps"),
    (["output_interval=1e-300"], "output_interval", "output_interval >="),
    (["diameter=1e-300"], "diameter", ">= 1e-100 m"),
    (["smoothing_length=1e-300"], "smoothing_length", ">= 1e-100 m"),
    (["diameter=1e-100"], "diameter", "max_steps"),
    (["smoothing_length=1e-100"], "smoothing_length", "max_steps"),
    (["max_steps=1000", "viscous_integrator=explicit"], "dt_factor", "t_end <="),
    (["max_steps=100", "output_interval=0.1"], "dt_factor", "t_end <="),  # rkl2: ~150 steps
    (["max_memory_mb=1"], "particles", "max_memory_mb = 1"),
    # h 0.3 of D (a wider kernel than the fluid is refused before: sph.scenes.layout)
    # at 10000 across: ~2.5e8 neighbours a particle
    (["smoothing_length=3e-4", "particles_across=10000", "length_ratio=0"], "smoothing_length",
     "no useful case fits"),
]


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sph", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=60)


@pytest.mark.parametrize("assignments,name,hint", INFEASIBLE,
                         ids=[" ".join(a) for a, _, _ in INFEASIBLE])
def test_cli_refuses_infeasible_cases_with_exit_2_and_no_file(tmp_path, assignments, name, hint):
    out = tmp_path / "sub" / "case.nc"
    result = run_cli("run", "--out", str(out), *[f"--set={a}" for a in assignments])
    assert result.returncode == 2, result.stderr[-2000:]
    message = result.stderr
    assert f"parameter '{name}'" in message and hint in message, message
    assert "Traceback" not in message
    assert list(tmp_path.iterdir()) == []  # no file, not even the output's folder


def test_memory_refusal_names_the_size_parameters_and_what_fits():
    info = sph.plan({"particles_across": 10000, "length_ratio": 1000, "t_end": 0.03})
    with pytest.raises(ParameterError) as caught:
        budget.check_memory(info, max_memory_mb=16000)
    message = str(caught.value)
    for needle in ("particles / particles_across / length_ratio", "h_over_dx / smoothing_length",
                   "particles fit in 16000 MB", "max_memory_mb"):
        assert needle in message


def test_plan_estimates_memory_and_steps_and_the_defaults_fit():
    info = sph.plan({"viscous_integrator": "explicit"})
    assert 250e6 < info["memory_bytes"] < 400e6  # measured peak: 289 MB
    # the step is the viscous limit at quintic's default dt_factor 1.5, shortened for the
    # smoothing correction (sph.integrator.viscous_stiffening), whatever the output
    # interval; the run takes the steps that reach t_end = 0.6 s
    h = info["h"]
    c = kernels.smoothing_coefficient(kernels.KERNELS["quintic"].code, h, 3.0, 2)
    explicit = 1.5 * 0.125 * h**2 / 1e-6
    assert info["dt"] == pytest.approx(explicit / (1 + c / (1.5 * 0.125 * h**2)), rel=1e-12)
    assert info["steps"] == math.ceil(0.6 / info["dt"]) == 6914
    # the default (rkl2 here, sph.viscous): the accuracy step, ramped from the explicit one
    default = sph.plan({})
    assert default["viscous_integrator_applied"] == "rkl2" and default["steps"] < 200
    assert budget.check_memory(info, max_memory_mb=1000) is info
    bigger = sph.plan({"particles": 40000})
    assert bigger["memory_bytes"] > info["memory_bytes"]
    wider = sph.plan({"smoothing_length": 1.73e-4})  # more neighbours per particle
    assert wider["memory_bytes"] > info["memory_bytes"]


def test_the_limit_comes_from_the_argument_the_parameter_or_this_machine(monkeypatch):
    assert budget.memory_limit_bytes({"max_memory_mb": None}, 500)[0] == 500e6
    assert budget.memory_limit_bytes({"max_memory_mb": 700.0})[0] == 700e6
    here, source = budget.memory_limit_bytes({"max_memory_mb": None})
    assert 0 < here < float("inf") and "available here" in source
    monkeypatch.setenv("SPH_MAX_MEMORY_MB", "64000")
    assert budget.pipeline_limit_mb({}) == 64000
    assert budget.pipeline_limit_mb({"max_memory_mb": 1000}) == 1000
    monkeypatch.delenv("SPH_MAX_MEMORY_MB")
    assert budget.pipeline_limit_mb({}) is None


def test_budget_parameters_do_not_change_the_parameter_hash():
    from sph.params import parameter_hash, validate

    assert parameter_hash(validate({})) == parameter_hash(
        validate({"max_memory_mb": 123.0, "max_steps": 10**9}))


def _config(**top):
    return {"studies": {"big": {"grid": {"particles_across": [10000]},
                                "fixed": {"length_ratio": 1000, "t_end": 0.03,
                                          "output_interval": 0.01,
                                          "max_cpu_hours": 1e9}}}, **top}


def test_pipeline_refuses_a_case_too_big_for_this_machine_before_any_job():
    with pytest.raises(study.ConfigError) as caught:
        study.check_config(_config())
    message = str(caught.value)
    assert "study 'big'" in message and "grid.particles_across" in message
    assert "particles fit in" in message


def test_pipeline_plans_with_a_configured_per_job_limit():
    study.check_config(_config(max_memory_mb=1e9))  # a cluster with 1 PB per job: accepted
    small = {"studies": {"tiny": {"grid": {"kernel": ["quintic"]}}}, "max_memory_mb": 1}
    with pytest.raises(study.ConfigError, match="max_memory_mb = 1"):
        study.check_config(small)


@pytest.mark.parametrize("rule, passes", [("euler", 1), ("heun", 2)])
def test_work_estimate_counts_the_shift_passes_a_run_takes(rule, passes):
    """A shifted step costs about two unshifted ones (sph.budget.SHIFT_PASS_COST): the plan
    counts the shift passes, and the run's recorded passes count the same ones."""
    case = dict(scene="taylor_green", particles_across=12, v0=1e-3, diameter=0.1, t_end=2.0,
                output_interval=1.0, shift_integrator=rule)
    info = sph.plan(case)
    assert info["shifting_on"]
    assert info["pair_passes_per_step"] == pytest.approx(1 + passes * budget.SHIFT_PASS_COST)
    unshifted = sph.plan(dict(case, shifting="none"))
    assert unshifted["pair_passes_per_step"] == 1.0
    assert budget.cpu_hours(info) > 1.5 * budget.cpu_hours(unshifted)
    short, long = sph.run(case), sph.run(dict(case, t_end=10.0))
    assert long.attrs["steps"] == sph.plan(dict(case, t_end=10.0))["steps"]
    assert long.attrs["shift_passes"] == passes * long.attrs["steps"]
    # per step, beside the start's few passes that the plan leaves out
    added = long.attrs["pair_passes"] - short.attrs["pair_passes"]
    assert added / (long.attrs["steps"] - short.attrs["steps"]) == pytest.approx(
        info["pair_passes_per_step"])


def test_work_estimate_bounds_the_relaxation_and_the_file_counts_its_iterations():
    """A disordered start relaxes for at most relaxation_iterations passes before t = 0:
    the plan counts that bound, the file the iterations used."""
    case = dict(particles_across=10, length_ratio=0, t_end=0.002, output_interval=0.002,
                jitter=0.2, relaxation_iterations=40)
    info = sph.plan(case)
    assert info["relaxation_on"]
    steps_only = info["steps"] * info["pair_passes_per_step"]
    assert budget.pair_passes(info) == pytest.approx(steps_only + 40 * budget.RELAXATION_PASS_COST)
    unrelaxed = sph.plan(dict(case, relaxation="none"))
    assert budget.pair_passes(unrelaxed) == pytest.approx(steps_only)
    ran, plain = sph.run(case), sph.run(dict(case, relaxation="none"))
    used = ran.attrs["relaxation_iterations"]
    assert 0 < used <= 40 and plain.attrs["relaxation_iterations"] == 0
    assert ran.attrs["steps"] == plain.attrs["steps"]
    assert ran.attrs["pair_passes"] - plain.attrs["pair_passes"] == pytest.approx(
        used * budget.RELAXATION_PASS_COST)
