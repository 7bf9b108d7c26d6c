"""The Slurm profile, and (opt-in) the pipeline on a real single-node Slurm.

The end-to-end test needs root and apt (it installs and starts munge,
slurmctld and slurmd on localhost) and takes one to two minutes, so it only
runs with SPH_SLURM_TEST=1; `.ci/slurm.sh` runs the same script directly.
"""
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PROFILE = REPO / "workflow" / "profiles" / "slurm" / "config.yaml"
TINY = REPO / "tests" / "slurm" / "tiny_config.yaml"
SCRIPT = REPO / "tests" / "slurm" / "run_slurm_test.sh"
SKIPPED = 77  # run_slurm_test.sh: the machine does not allow the test


def _profile():
    return yaml.safe_load(PROFILE.read_text())


def _workflow_rules():
    names = set()
    for path in [REPO / "Snakefile", *sorted((REPO / "workflow" / "rules").glob("*.smk"))]:
        if path.exists():
            names.update(re.findall(r"^\s*rule\s+(\w+)\s*:", path.read_text(), re.M))
    return names


def test_profile_selects_the_slurm_executor():
    profile = _profile()
    assert profile["executor"] == "slurm"
    assert profile["jobs"] >= 1
    assert profile["latency-wait"] >= 5
    # site-specific default-resources (partition, account) must pass through
    assert "default-resources" not in profile


def test_profile_resources_name_existing_rules():
    rules = _workflow_rules()
    if not rules:
        pytest.skip("no Snakefile / workflow rules yet")
    for rule, resources in _profile().get("set-resources", {}).items():
        assert rule in rules, f"set-resources names unknown rule {rule!r}"
        assert resources["mem_mb"] >= 1000 and resources["runtime"] >= 5


def test_tiny_config_is_a_valid_two_case_study():
    study = pytest.importorskip("sph.study")
    config = yaml.safe_load(TINY.read_text())
    study.check_config(config)
    cases = study.expand_config(config)
    assert sum(len(c) for c in cases.values()) == 2


@pytest.mark.skipif(importlib.util.find_spec("snakemake_executor_plugin_slurm") is None,
                    reason="snakemake-executor-plugin-slurm not installed (pip install -e '.[slurm]')")
def test_dry_run_with_the_slurm_profile(tmp_path):
    """Snakemake accepts the profile and every case gets its own requests."""
    if not (REPO / "Snakefile").exists():
        pytest.skip("no Snakefile yet")
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--nolock", "-s", str(REPO / "Snakefile"),
         "--directory", str(tmp_path), "--workflow-profile", str(PROFILE),
         "--configfile", str(TINY), "--replace-workflow-config"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    text = run.stdout + run.stderr
    blocks = re.findall(r"rule simulate_case:.*?resources: ([^\n]*)", text, re.S)
    assert len(blocks) == 2, text[-3000:]
    for resources in blocks:
        assert re.search(r"\bmem_mb=\d+", resources) and re.search(r"\bruntime=\d+", resources)


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("SPH_SLURM_TEST") != "1",
                    reason="real-Slurm test: set SPH_SLURM_TEST=1 (needs root and apt; "
                           ".ci/slurm.sh runs it)")
def test_pipeline_on_a_single_node_slurm_cluster():
    run = subprocess.run(["bash", str(SCRIPT)], capture_output=True, text=True, timeout=900)
    output = run.stdout + run.stderr
    if run.returncode == SKIPPED:
        pytest.skip(output.strip().splitlines()[-1] if output.strip() else "skipped")
    assert run.returncode == 0, output[-5000:]
    assert "PASSED" in output
