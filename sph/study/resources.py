"""Cluster resource requests (memory, wall time) for one case, from its size.

The Snakemake ``simulate_case`` rule asks for these per case (through
``case_resource`` in workflow/rules/common.smk), so that a batch scheduler
(Slurm through ``snakemake --workflow-profile workflow/profiles/slurm``) gets a
request that fits the case instead of one blanket value::

    resources:
        mem_mb=lambda wc, attempt: estimate_resources(params_of(wc), attempt)["mem_mb"],
        runtime=lambda wc, attempt: estimate_resources(params_of(wc), attempt)["runtime"],

``python -m sph.study.resources particles=40000 t_end=0.6`` prints one estimate and
what it was computed from.

Model (all numbers are module constants below, so they are easy to recalibrate):

* size: ``sph.plan(params)`` gives fluid_particles, wall_particles, steps and
  estimated_pair_interactions (per step), without simulating.
* run time: pair_interactions_per_step x steps / (PAIRS_PER_SECOND x effective
  threads), where effective threads = 1 + 0.7 (threads - 1); plus a fixed start-up
  (imports, numba compilation, output) of STARTUP_SECONDS; times RUNTIME_SAFETY;
  in whole minutes, at least MIN_RUNTIME_MIN.
* memory: BASE_MB + BYTES_PER_PARTICLE x (fluid + wall particles), times
  MEM_SAFETY, at least MIN_MEM_MB.
* retries: both values are multiplied by ``attempt`` (Snakemake passes 1, 2, ...
  when ``--retries`` resubmits a job that hit its memory or time limit).

PAIRS_PER_SECOND can be set per machine with the environment variable
``SPH_PAIRS_PER_SECOND`` (measure it with ``python -m sph bench``: its
pair_interactions_per_second_per_thread).

Checked on a 2-core Debian 12 VM shared with other jobs: a 40,000-particle
case ran 3.1e7 pair interactions per second on one thread (the model assumes
2e7) and peaked at 265 MB resident (the model: 300 MB + 84 MB, times 1.5); a
2,500-particle case peaked at 234 MB.  Both requests are therefore on the
safe side, and the 1000 MB floor covers every case up to about 180,000 particles.
"""
from __future__ import annotations

import math
import os
from typing import Any

from sph.params import validate
from sph.solver import plan

PAIRS_PER_SECOND = 2e7  # pair interactions per second per thread (a conservative core)
STARTUP_SECONDS = 60.0  # interpreter, numba JIT, writing the netCDF file
RUNTIME_SAFETY = 2.0  # a job past its limit is killed, so ask generously
BASE_MB = 300.0  # python + numpy + numba + xarray
BYTES_PER_PARTICLE = 2000.0  # state, neighbour lists, snapshots, per particle
MEM_SAFETY = 1.5
MIN_MEM_MB = 1000
MIN_RUNTIME_MIN = 5
PARALLEL_EFFICIENCY = 0.7  # each extra thread adds this fraction of one


def case_size(params: dict[str, Any]) -> dict[str, Any]:
    """fluid_particles, wall_particles, steps, estimated_pair_interactions (per step)."""
    planned = plan(params)
    return {key: planned[key] for key in
            ("fluid_particles", "wall_particles", "steps", "estimated_pair_interactions")}


def estimate_resources(params: dict[str, Any], attempt: int = 1, *,
                       pairs_per_second: float | None = None) -> dict[str, int]:
    """Slurm/Snakemake resources for one case: {"mem_mb": int, "runtime": int (minutes)}.

    ``attempt`` (1, 2, ...) scales both, for Snakemake's ``--retries``.
    Raises sph.params.ParameterError for invalid parameters.
    """
    details = explain_resources(params, attempt, pairs_per_second=pairs_per_second)
    return {"mem_mb": details["mem_mb"], "runtime": details["runtime"]}


def explain_resources(params: dict[str, Any], attempt: int = 1, *,
                      pairs_per_second: float | None = None) -> dict[str, Any]:
    """estimate_resources plus the quantities it was computed from."""
    attempt = max(1, int(attempt))
    threads = validate(params)["threads"]
    size = case_size(params)
    rate = pairs_per_second or float(os.environ.get("SPH_PAIRS_PER_SECOND", PAIRS_PER_SECOND))
    if not rate > 0:
        raise ValueError(f"pairs per second must be > 0, got {rate!r}")
    threads = 1 + PARALLEL_EFFICIENCY * (threads - 1)
    pairs = float(size["estimated_pair_interactions"]) * float(size["steps"])
    seconds = pairs / (rate * threads) + STARTUP_SECONDS
    runtime = max(MIN_RUNTIME_MIN, math.ceil(RUNTIME_SAFETY * seconds / 60.0)) * attempt
    particles = float(size["fluid_particles"]) + float(size["wall_particles"])
    mem_mb = max(MIN_MEM_MB, math.ceil(MEM_SAFETY * (BASE_MB + BYTES_PER_PARTICLE * particles
                                                    / 1e6))) * attempt
    return {**size, "pair_interactions": pairs, "estimated_seconds": seconds,
            "pairs_per_second": rate, "mem_mb": int(mem_mb), "runtime": int(runtime)}


if __name__ == "__main__":  # python -m sph.study.resources key=value ...
    import sys

    from sph.cli import parse_assignments
    from sph.params import ParameterError

    try:  # the same parsing as `python -m sph run --set`
        estimate = explain_resources(parse_assignments(sys.argv[1:]))
    except ParameterError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)
    print("\n".join(f"{key}: {value:.4g}" if isinstance(value, float) else f"{key}: {value}"
                     for key, value in estimate.items()))
