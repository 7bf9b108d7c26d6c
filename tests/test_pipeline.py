"""The Snakemake pipeline: planning, lint, an end-to-end run of a tiny config
with the real solver (completed, diverged and failed cases), incremental
reruns and refusal of bad configs before any job runs."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"particles_across": 8, "length_ratio": 0, "t_end": 0.03, "output_interval": 0.01}
TINY = {
    "studies": {
        # two short completed cases
        "tiny": {"grid": {"kernel": ["quintic", "cubic"]}, "fixed": dict(SHORT)},
        # one 3D pipe case: case page with r profile and cross-section snapshots
        "pipe": {"grid": {"scene": ["pipe"]}, "fixed": dict(SHORT)},
        # a time step 20 x the stable one: the solver reports "diverged" (exit 0)
        "unstable": {"grid": {"dt_factor": [20.0]},
                     "fixed": dict(SHORT, t_end=0.3, output_interval=0.05,
                                   viscous_integrator="explicit")},
        # 1e11 particles (~2e8 MB): accepted at planning because the config plans
        # for jobs of 1e9 MB (max_memory_mb below, as for a big cluster), refused by the
        # solver's own guard on this machine (exit 2, nothing allocated): a failed case
        "broken": {"grid": {"particles_across": [10000]},
                   "fixed": {"length_ratio": 1000, "t_end": 0.03, "output_interval": 0.01,
                             "max_cpu_hours": 1e9}},
    },
    "max_memory_mb": 1e9,
}


def snakemake(workdir: Path, *args: str, config: dict | None = None, timeout: float = 300,
              root: Path = ROOT) -> subprocess.CompletedProcess:
    """Run snakemake on ``root``'s Snakefile (and its sph package) in ``workdir``."""
    command = [sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"),
               "--directory", str(workdir), *args]
    if config is not None:
        configfile = workdir / f"config-{abs(hash(repr(config)))}.yaml"
        configfile.write_text(yaml.safe_dump(config))
        command += ["--configfile", str(configfile)]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(root), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=timeout,
                          cwd=workdir)  # not the repo: python -m puts the cwd on sys.path


def job_counts(result: subprocess.CompletedProcess) -> dict[str, int]:
    """Job stats table of a (dry) run: rule -> count, without the total."""
    text = result.stdout + result.stderr
    assert "Job stats:" in text, text[-3000:]
    block = text.split("Job stats:", 1)[1].splitlines()[3:]
    counts = {}
    for line in block:
        match = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not match:
            break
        counts[match.group(1)] = int(match.group(2))
    counts.pop("total", None)
    return counts


def test_dry_run_of_the_default_config_plans_the_thesis_study(tmp_path):
    result = snakemake(tmp_path, "-n")
    assert result.returncode == 0, result.stderr[-3000:]
    assert job_counts(result) == {"simulate_case": 12, "aggregate_study": 1, "case_notebook": 12,
                                  "study_notebook": 1, "landing_page": 1, "all": 1}
    assert "results/thesis/cases/kernel=gaussian_particles=6400_diameter=0.001.nc" in result.stdout


def test_a_study_without_its_notebooks_plans_its_cases_and_table_only(tmp_path):
    """case_notebooks and study_notebook off: the study's simulations and table run, its
    pages do not (the landing page links what exists)."""
    config = {"studies": {
        "shown": {"grid": {"kernel": ["quintic"]}, "fixed": dict(SHORT)},
        "quiet": {"grid": {"kernel": ["quintic", "cubic"]}, "fixed": dict(SHORT),
                  "case_notebooks": False, "study_notebook": False}}}
    result = snakemake(tmp_path, "-n", config=config)
    assert result.returncode == 0, result.stderr[-3000:]
    assert job_counts(result) == {"simulate_case": 3, "aggregate_study": 2, "case_notebook": 1,
                                  "study_notebook": 1, "landing_page": 1, "all": 1}
    assert "results/report/quiet/study.html" not in result.stdout
    assert "results/quiet/tables/cases.csv" in result.stdout


def test_lint_is_clean(tmp_path):
    result = snakemake(tmp_path, "--lint")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Congratulations, your workflow is in a good condition!" in result.stdout + result.stderr


def copy_workflow(target: Path, source: Path = ROOT) -> Path:
    """Snakefile, workflow/, notebooks/, config/ and the sph package, copied."""
    import shutil

    ignore = shutil.ignore_patterns("__pycache__", "profiles")
    shutil.copy2(source / "Snakefile", target / "Snakefile")
    for folder in ("workflow", "notebooks", "config", "sph"):
        shutil.copytree(source / folder, target / folder, ignore=ignore)
    return target


@pytest.fixture(scope="module")
def frozen_package(tmp_path_factory):
    """A copy of the workflow and the sph package for the end-to-end tests, so
    that edits to the working tree while they run change nothing under them."""
    return copy_workflow(tmp_path_factory.mktemp("workflow"))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, frozen_package):
    workdir = tmp_path_factory.mktemp("pipeline")
    result = snakemake(workdir, "--cores", "2", config=TINY, root=frozen_package)
    assert result.returncode == 0, result.stderr[-5000:]
    return workdir


def _tree(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_end_to_end_writes_cases_tables_notebooks_and_report(tiny_run):
    results = tiny_run / "results"
    for study, cases in [("tiny", ["kernel=quintic", "kernel=cubic"]), ("pipe", ["scene=pipe"]),
                         ("unstable", ["dt_factor=20"]), ("broken", ["particles_across=10000"])]:
        for case in cases:
            assert (results / study / "cases" / f"{case}.nc").is_file()
            assert (results / study / "logs" / "simulate" / f"{case}.log").is_file()
            assert (results / study / "benchmarks" / "simulate" / f"{case}.tsv").is_file()
            assert (results / study / "notebooks" / "cases" / f"{case}.ipynb").is_file()
            page = results / "report" / study / "cases" / f"{case}.html"
            assert "data:image/png;base64," in page.read_text() or study == "broken"
        for name in ("cases.csv", "timeseries.csv", "study.nc", "thesis_comparison.csv"):
            assert (results / study / "tables" / name).is_file()
        study_page = (results / "report" / study / "study.html").read_text()
        assert "data:image/png;base64," in study_page
        assert "def " not in study_page and "import " not in study_page  # inputs hidden
    index = (results / "report" / "index.html").read_text()
    links = re.findall(r"href='([^']+)'", index)
    assert len([link for link in links if link.endswith(".html")]) == 5 + 4
    for link in links:
        if not link.startswith("#"):
            assert (results / "report" / link).is_file(), link
    assert "Config digest" in index and "snakemake" in index and "Total compute time" in index
    assert "data:image/png;base64," in index
    assert "http://" not in index.replace("http://json-schema", "")  # readable offline


@pytest.mark.slow
def test_diverged_and_failed_cases_are_reported_not_fatal(tiny_run):
    results = tiny_run / "results"
    unstable = pd.read_csv(results / "unstable" / "tables" / "cases.csv").iloc[0]
    assert unstable["status"] == "diverged" and unstable["divergence_reason"]
    broken = pd.read_csv(results / "broken" / "tables" / "cases.csv").iloc[0]
    assert broken["status"] == "failed" and "exited with code 2" in broken["divergence_reason"]
    assert "particles fit in" in broken["divergence_reason"]
    tiny = pd.read_csv(results / "tiny" / "tables" / "cases.csv")
    assert list(tiny["status"]) == ["completed", "completed"]
    pipe = pd.read_csv(results / "pipe" / "tables" / "cases.csv").iloc[0]
    assert pipe["status"] == "completed" and pipe["scene"] == "pipe"
    pipe_page = (results / "report" / "pipe" / "cases" / "scene=pipe.html").read_text()
    channel_page = (results / "report" / "tiny" / "cases" / "kernel=quintic.html").read_text()
    # profile over r, cross-section and side view, errors, and the flux figure the channel lacks
    assert pipe_page.count("data:image/png;base64,") == channel_page.count(
        "data:image/png;base64,") + 1
    index = (results / "report" / "index.html").read_text()
    assert "<td class='text status-diverged'>diverged</td>" in index
    assert "<td class='text status-failed'>failed</td>" in index
    assert "Status: <strong>diverged</strong>" in (
        results / "report" / "unstable" / "cases" / "dt_factor=20.html").read_text()


@pytest.mark.slow
def test_rerun_plans_nothing_then_only_what_changed(tiny_run, frozen_package):
    def plan(config):
        return snakemake(tiny_run, "-n", config=config, root=frozen_package)

    assert "Nothing to be done" in plan(TINY).stdout
    added = yaml.safe_load(yaml.safe_dump(TINY))
    added["studies"]["tiny"]["grid"]["kernel"].append("wendland")
    assert job_counts(plan(added)) == {
        "simulate_case": 1, "aggregate_study": 1, "case_notebook": 1, "study_notebook": 1,
        "landing_page": 1, "all": 1}
    changed = yaml.safe_load(yaml.safe_dump(TINY))
    changed["studies"]["tiny"]["fixed"]["t_end"] = 0.02
    counts = job_counts(plan(changed))
    assert counts["simulate_case"] == 2 and counts["aggregate_study"] == 1


@pytest.mark.slow
def test_editing_the_solver_reruns_the_simulations(tiny_run, frozen_package):
    solver = frozen_package / "sph" / "solver.py"
    plotting = frozen_package / "sph" / "study" / "plotting.py"
    originals = {path: path.read_text() for path in (solver, plotting)}
    try:
        solver.write_text(originals[solver] + "\n# an edit\n")
        edited = snakemake(tiny_run, "-n", config=TINY, root=frozen_package)
        assert job_counts(edited)["simulate_case"] == 5
        solver.write_text(originals[solver])
        plotting.write_text(originals[plotting] + "\n# not part of the solver\n")
        unchanged = snakemake(tiny_run, "-n", config=TINY, root=frozen_package)
        assert "Nothing to be done" in unchanged.stdout, unchanged.stdout[-2000:]
    finally:
        for path, text in originals.items():
            path.write_text(text)


@pytest.mark.slow
def test_snakemake_report_zip(tiny_run, frozen_package):
    result = snakemake(tiny_run, "--report", "results/report.zip", config=TINY,
                       root=frozen_package)
    assert result.returncode == 0, result.stderr[-3000:]
    assert (tiny_run / "results" / "report.zip").stat().st_size > 10_000


def _mutated(change):
    config = yaml.safe_load(yaml.safe_dump(TINY))
    change(config, config["studies"]["tiny"])
    return config


# Kinds of bad config run through snakemake itself (more kinds, checked
# in-process, in tests/test_study.py).
BAD_CONFIGS = {
    "misspelt top-level key": (lambda c, s: c.update(studys=c.pop("studies")), ["studys"]),
    "misspelt fixed parameter": (lambda c, s: s["fixed"].update(t_edn=0.03),
                                 ["tiny", "fixed.t_edn", "t_end"]),
    "misspelt grid parameter": (lambda c, s: s["grid"].update(kernal=["cubic"]),
                                ["tiny", "grid.kernal"]),
    "unknown kernel": (lambda c, s: s["grid"].update(kernel=["quintic", "gausian"]),
                       ["tiny", "grid.kernel[1]", "gausian"]),
    "wrong type": (lambda c, s: s["fixed"].update(particles_across="eight"),
                   ["tiny", "fixed.particles_across", "eight"]),
    "out of range": (lambda c, s: s["fixed"].update(diameter=-1.0),
                     ["tiny", "fixed.diameter", "-1.0"]),
    "float written as YAML text": (lambda c, s: s["fixed"].update(diameter="1e-3"),
                                   ["tiny", "fixed.diameter", "1e-3"]),
    "grid value not a list": (lambda c, s: s["grid"].update(kernel="cubic"),
                              ["tiny", "grid.kernel", "cubic"]),
    "empty grid list": (lambda c, s: s["grid"].update(kernel=[]), ["tiny", "grid.kernel"]),
    "zero threads": (lambda c, s: s.update(threads=0), ["tiny", "threads", "0"]),
    "bad study name": (lambda c, s: c["studies"].update({"my study": s}), ["my study"]),
    "output interval past t_end": (lambda c, s: s["fixed"].update(output_interval=1.0),
                                   ["tiny", "fixed.output_interval", "1.0"]),
    # planned for this machine (no max_memory_mb): 1e11 particles are refused by
    # the memory guard, before any job and without allocating anything
    "case too big for this machine": (
        lambda c, s: (c.pop("max_memory_mb"),
                      s["fixed"].update(particles_across=10000, length_ratio=1000)),
        ["tiny", "fixed.particles_across", "10000", "particles fit in"]),
    "segment too short for the kernel": (
        lambda c, s: s["fixed"].update(particles_across=2, h_over_dx=4.0, length_ratio=1.0),
        ["tiny", "fixed.length_ratio", "1.0"]),
}


@pytest.mark.slow
def test_bad_configs_are_refused_before_any_job_runs(tiny_run, frozen_package):
    before = _tree(tiny_run / "results")

    def attempt(item):
        name, (change, needles) = item
        return name, needles, snakemake(tiny_run, "--cores", "1", config=_mutated(change),
                                        timeout=120, root=frozen_package)

    with ThreadPoolExecutor(2) as pool:
        outcomes = list(pool.map(attempt, BAD_CONFIGS.items()))
    assert len(outcomes) >= 10
    for name, needles, result in outcomes:
        text = result.stdout + result.stderr
        assert result.returncode != 0, f"{name}: accepted"
        assert "invalid pipeline config" in text, f"{name}: {text[-2000:]}"
        assert "rule simulate_case" not in text and "Job stats" not in text, name
        for needle in needles:
            assert needle in text, f"{name}: {needle!r} not in {text[-2000:]}"
    assert _tree(tiny_run / "results") == before
