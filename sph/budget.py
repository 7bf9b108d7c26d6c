"""Is this case feasible here? Memory and step count, judged before anything is allocated.

``sph.plan`` calls :func:`check_lengths` (before the geometry), :func:`check_steps`
(once the stable time step is known), :func:`memory_bytes` and :func:`cpu_hours`;
``python -m sph run`` and the pipeline's config check call :func:`check_feasible`
(memory, then work) on the plan. Every refusal
is a :class:`sph.params.ParameterError` (exit 2 in the CLI, "invalid pipeline
config" in Snakemake) that names the parameters driving the size and what would fit.

Memory model, calibrated with the peak resident set (``/usr/bin/time -v`` of
``python -m sph run`` with t_end = 2e-4 s, or ``ru_maxrss`` after the first neighbour
build and force pass for the two largest) on a 2-core Debian 12 VM, quintic kernel;
N = fluid + wall particles, E = fluid particles x pi (search radius / dx)^2, the
neighbour-list entries; MB = 1e6 bytes::

    case                                     N       E        peak       model
    particles=2500                           3.0e3   6.6e4      289 MB     305 MB
    particles=40000                          4.2e4   1.1e6      280 MB     380 MB
    particles=160000                         1.6e5   4.2e6      446 MB     619 MB
    particles=640000                         6.5e5   1.7e7     1062 MB    1574 MB
    particles=2560000                        2.6e6   6.8e7     3515 MB    5390 MB
    particles=2500  smoothing_length=1.73e-4 5.2e3   1.9e6      347 MB     416 MB
    particles=6400  smoothing_length=1.73e-4 1.3e4   1.2e7      952 MB    1021 MB
    particles=25600 smoothing_length=1.73e-4 5.2e4   1.9e8    11207 MB   11543 MB

The peak is the neighbour-list build: the k-d tree's pair list (2 x int64 per pair),
its filtered copy, the doubled source/target arrays, the lexsort order and the
reordered copies come to ~50-58 bytes per entry (measured: 47-58), against the
4 bytes per entry (int32) + 8 per particle (int64 row offsets) of the CSR list that
stays. The model is above every measured peak (by 3-55 %), never below one.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable

from .params import PARAMETERS, ParameterError

BASE_BYTES = 300e6  # interpreter, numpy, scipy, numba (compiled kernels), xarray, netCDF4
#: per particle (fluid and wall): ~15 float64 state arrays, the rebuild reference,
#: the k-d tree, 8-byte CSR offsets; per fluid particle the two snapshots and
#: their copy into the Dataset are in here too.
BYTES_PER_PARTICLE = 400.0
BYTES_PER_ENTRY = 60.0  # neighbour-list build transient per (directed) neighbour entry
#: rkl2's assembled operator (sph.viscous.Operator), kept beside the list: per entry an
#: int32 index and three float64 (coefficient, wall alpha and gamma), per fluid particle
#: its counts, wall terms, bound and the super-step's seven scratch rows (3D)
RKL2_BYTES_PER_ENTRY = 28.0
RKL2_BYTES_PER_FLUID = 360.0
BYTES_PER_OUTPUT = 2000.0  # one measurement record (a dict of floats) ...
BYTES_PER_OUTPUT_BIN = 32.0  # ... and its two profiles, kept and copied into the Dataset
#: Lengths are squared (h^2/nu in the time step, 2 nu v0/d^2 in the body force); below
#: this their squares leave the normal double range and the plan is meaningless.
MIN_LENGTH = 1e-100  # m

SIZE_PARAMETERS = "particles / particles_across / length_ratio"
NEIGHBOUR_PARAMETERS = "h_over_dx / smoothing_length"
STEP_PARAMETERS = (
    "dt_factor / output_interval / t_end / diameter / smoothing_length (and particles / "
    "particles_across through the spacing)")


def check_lengths(p: dict[str, Any]) -> None:
    """Refuse lengths whose squares underflow (before the geometry divides by them)."""
    for name in ("diameter", "smoothing_length"):
        value = p.get(name)
        if value is not None and value < MIN_LENGTH:
            raise ParameterError(name, value, f">= {MIN_LENGTH:g} m (below it h^2/nu and "
                                 "2 nu v0/d^2 are not representable; the step count would "
                                 "be beyond any max_steps)")


def step_count(p: dict[str, Any], dt_max: float) -> float:
    """Steps of dt_max to reach t_end, in floating point (inf if the step underflows)."""
    if not (dt_max > 0 and math.isfinite(p["t_end"] / dt_max)):
        return math.inf
    return float(math.ceil(p["t_end"] / dt_max * (1 - 1e-12)))


#: given parameters that can drive the step count (a tie names the first)
STEP_DRIVERS = ("dt_factor", "body_force", "v0", "sound_speed_factor", "viscosity", "diameter",
                "smoothing_length", "h_over_dx", "particles_across", "particles", "wall_layers",
                "t_end", "output_interval", "womersley", "pulse_harmonics")


def check_steps(params: dict[str, Any], p: dict[str, Any], dt_max: float,
                steps_of: Callable[[dict], float] | None = None,
                steps: float | None = None) -> float:
    """The step count in floating point (inf if the step underflows); refuse it if it
    exceeds ``max_steps``. ``params`` are the given ones; the refusal names the one
    whose default would cut the count most (``steps_of(params)``: the count of other
    parameters), else the first given of the spacing's and the step's parameters.
    ``steps``: the count where the step varies (rkl2's schedule, sph.viscous), else
    t_end / dt_max."""
    t_end, limit = p["t_end"], p["max_steps"]
    if steps is None:
        steps = step_count(p, dt_max)
    outputs = math.floor(t_end / p["output_interval"] * (1 + 1e-12))
    if outputs > limit:
        raise ParameterError("output_interval", p["output_interval"],
                             f"output_interval >= {t_end / limit:.3g} s: at most max_steps = "
                             f"{limit:.3g} outputs (this asks for {outputs:.3g})")
    if steps <= limit:
        return steps
    driver = _step_driver(params, steps, steps_of)
    name = driver[0] if driver else _first_given(
        params, ("dt_factor", "smoothing_length", "diameter", "particles_across",
                 "particles", "h_over_dx", "t_end"), "dt_factor")
    fits = (f"t_end <= {limit * dt_max:.3g} s at this step, or a time step "
            f"{steps / limit:.3g} x larger" if math.isfinite(steps) else
            "a time step that does not underflow")
    cause = (f"{name} (at its default, {json.dumps(PARAMETERS[name].default)}, the case "
             f"needs {driver[1]:.3g} steps)" if driver else
             f"{STEP_PARAMETERS} (the stable step shrinks with the spacing and h)")
    raise ParameterError(name, params.get(name, p.get(name)),
                         f"a case of at most max_steps = {limit:.3g} steps; this one needs "
                         f"{steps:.3g} steps of dt = {dt_max:.3g} s to t_end = {t_end:g} s. "
                         f"The count is driven by {cause}; what fits: "
                         f"{fits} (or raise max_steps, at most 1e9)")


def _step_driver(params, steps, steps_of) -> tuple[str, float] | None:
    """(name, steps at its default) of the given parameter whose default cuts the step
    count most, or None."""
    if steps_of is None:
        return None
    found = None
    for name in STEP_DRIVERS:
        if params.get(name, PARAMETERS[name].default) == PARAMETERS[name].default:
            continue
        try:
            fewer = steps_of({k: v for k, v in params.items() if k != name})
        except ParameterError:  # its default does not combine with the others
            continue
        if fewer < steps and (found is None or fewer < found[1]):
            found = (name, fewer)
    return found


def memory_bytes(info: dict[str, Any]) -> float:
    """Estimated peak resident memory of the run (bytes), from ``sph.plan``'s numbers."""
    p = info["params"]
    # open ends: the count may grow to the capacity (sph.open_ends), every array with it
    fluid = float(info.get("open_capacity", info["fluid_particles"]))
    particles = fluid + float(info["wall_particles"])
    entries = fluid * neighbours_per_particle(info)
    bins = p["profile_bins"] or info["particles_across"]
    outputs = float(info["output_times"])
    operator = 0.0
    if info.get("viscous_integrator_applied") == "rkl2":
        operator = (RKL2_BYTES_PER_ENTRY * entries + RKL2_BYTES_PER_FLUID * fluid)
    return (BASE_BYTES + BYTES_PER_PARTICLE * particles + BYTES_PER_ENTRY * entries + operator
            + outputs * (BYTES_PER_OUTPUT + BYTES_PER_OUTPUT_BIN * bins))


def neighbours_per_particle(info: dict[str, Any]) -> float:
    """Neighbours within the search radius (support + Verlet skin) of a fluid particle."""
    radius = info["support_radius"] / info["dx"] + info["neighbour_skin"]
    return 4.0 / 3.0 * math.pi * radius**3 if info.get("dim", 2) == 3 else math.pi * radius**2


#: pair interactions per second and thread assumed for the work guard: this machine's
#: measured 4-6e7 (README "Speed"), rounded up so the guard errs towards running
PAIRS_PER_SECOND = 1e8


#: one shift pass (sph.regularisation.shift_sums and the shift velocity, with the step's
#: upkeep of the shifted positions) in force passes of the unshifted explicit step:
#: measured 0.86-0.99 for forward Euler's pass and 0.73-0.84 for Heun's second (the
#: Taylor-Green reference and the jittered channel and pipe references of sph.bench, one
#: thread; README "Cost and speed")
SHIFT_PASS_COST = 0.9


def passes_per_step(info: dict[str, Any]) -> float:
    """Force passes per step, in units of the explicit step's (summation density, walls
    and the acceleration pass): 1 for the explicit step; for rkl2 (sph.viscous) its force
    pass, a second one for a continuity density, and two half super-steps of
    ``stages_estimate`` stages at STAGE_PASS_COST each (a sparse product over the pairs
    inside the support, not a force pass); plus, where the particles are shifted, one shift
    pass per step at SHIFT_PASS_COST (forward Euler) or two (Heun's rule)."""
    shift = 0.0
    if info.get("shifting_on") and info.get("shift_diffusivity", 0.0) > 0.0:
        heun = info["params"].get("shift_integrator") == "heun"
        shift = (2.0 if heun else 1.0) * SHIFT_PASS_COST
    if info.get("viscous_integrator_applied", "explicit") != "rkl2":
        return 1.0 + shift
    from .viscous import STAGE_PASS_COST

    extra = 1.0 if info.get("density_method") == "continuity" else 0.0
    return 1.0 + extra + 2.0 * info["stages_estimate"] * STAGE_PASS_COST + shift


#: one relaxation iteration before t = 0 (sph.regularisation.shift_displacement) in force
#: passes: measured 0.49-0.64 (the references of sph.bench with a jitter, one thread)
RELAXATION_PASS_COST = 0.6


def relaxation_passes(info: dict[str, Any]) -> float:
    """The most force passes the relaxation before t = 0 may take (it stops once settled)."""
    if not info.get("relaxation_on"):
        return 0.0
    return float(info["params"]["relaxation_iterations"]) * RELAXATION_PASS_COST


def pair_passes(info: dict[str, Any]) -> float:
    """Estimated force passes of the run (steps x passes_per_step, and the relaxation's)."""
    return (float(info["steps"]) * float(info.get("pair_passes_per_step", 1.0))
            + relaxation_passes(info))


def passes_taken(system, relaxation_iterations: int = 0) -> float:
    """The force passes a finished run took, counted as pair_passes counts them."""
    from .viscous import STAGE_PASS_COST

    calls = system.calls
    return float(calls["accelerations"] + calls["pressure_pass"]
                 + STAGE_PASS_COST * calls["viscous_stages"]
                 + SHIFT_PASS_COST * calls["shift_pass"]
                 + RELAXATION_PASS_COST * relaxation_iterations)


def cpu_hours(info: dict[str, Any]) -> float:
    """Estimated single-thread time of the run, hours."""
    return float(info["estimated_pair_interactions"]) * pair_passes(info) / PAIRS_PER_SECOND / 3600


def check_work(info: dict[str, Any]) -> dict[str, Any]:
    """Refuse a case whose estimated single-thread time exceeds ``max_cpu_hours`` (a case
    that would never finish). Returns ``info`` unchanged."""
    p = info["params"]
    hours = cpu_hours(info)
    if hours <= p["max_cpu_hours"]:
        return info
    params = {k: v for k, v in p.items() if v is not None}
    name = _first_given(params, ("particles_across", "particles", "length_ratio", "t_end",
                                 "dt_factor", "h_over_dx", "smoothing_length"), "particles")
    raise ParameterError(name, params.get(name, p.get(name)),
                         f"a case that finishes within max_cpu_hours = {p['max_cpu_hours']:g} "
                         f"CPU hours: this one needs ~{hours:.3g} ({info['fluid_particles']:.3g} "
                         f"fluid particles x {info['estimated_pair_interactions'] / max(info['fluid_particles'], 1):.0f} "
                         f"neighbours x {info['steps']:.3g} steps x "
                         f"{info.get('pair_passes_per_step', 1.0):.3g} passes"
                         f"{_relaxation_words(info)} at "
                         f"{PAIRS_PER_SECOND:.0e} pair "
                         f"interactions per second). The work is driven by {SIZE_PARAMETERS} "
                         f"and {STEP_PARAMETERS}; divide the particle count or the steps by "
                         f"{hours / p['max_cpu_hours']:.3g}, or raise max_cpu_hours")


def _relaxation_words(info: dict[str, Any]) -> str:
    passes = relaxation_passes(info)
    return f", + up to {passes:.3g} of the relaxation before t = 0," if passes else ""


def available_bytes() -> float:
    """Memory this process may still use: MemAvailable from /proc/meminfo (fallback:
    free pages from os.sysconf), capped by a cgroup v2 memory limit (a Slurm job's
    or a container's) when there is one."""
    available = math.inf
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                available = float(line.split()[1]) * 1024
    except OSError:
        pass
    if not math.isfinite(available):
        try:
            available = float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError, AttributeError):
            pass
    return min(available, _cgroup_room())


def _cgroup_room() -> float:
    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
        relative = next(line.split("::", 1)[1] for line in lines if line.startswith("0::"))
        folder = Path("/sys/fs/cgroup") / relative.lstrip("/")
        limit = (folder / "memory.max").read_text().strip()
        if limit == "max":
            return math.inf
        return float(limit) - float((folder / "memory.current").read_text())
    except (OSError, StopIteration, ValueError):
        return math.inf


def memory_limit_bytes(p: dict[str, Any], max_memory_mb: float | None = None) -> tuple[float, str]:
    """(limit, where it comes from): ``max_memory_mb`` if given, else the case's
    ``max_memory_mb`` parameter, else the memory available on this machine."""
    if max_memory_mb is not None:
        return float(max_memory_mb) * 1e6, f"the pipeline's max_memory_mb = {max_memory_mb:g}"
    if p.get("max_memory_mb") is not None:
        return float(p["max_memory_mb"]) * 1e6, f"max_memory_mb = {p['max_memory_mb']:g}"
    available = available_bytes()
    return available, f"the memory available here ({available / 1e6:.0f} MB; max_memory_mb null)"


def check_feasible(info: dict[str, Any], max_memory_mb: float | None = None) -> dict[str, Any]:
    """check_memory, then check_work: the case fits here and finishes. Returns ``info``."""
    return check_work(check_memory(info, max_memory_mb))


def check_memory(info: dict[str, Any], max_memory_mb: float | None = None) -> dict[str, Any]:
    """Refuse the plan if its memory estimate exceeds the limit (see memory_limit_bytes).
    Returns ``info`` unchanged."""
    p = info["params"]
    need = info["memory_bytes"]
    limit, source = memory_limit_bytes(p, max_memory_mb)
    if need <= limit:
        return info
    k = neighbours_per_particle(info)
    per_particle = BYTES_PER_PARTICLE + BYTES_PER_ENTRY * k
    if info.get("viscous_integrator_applied") == "rkl2":
        per_particle += RKL2_BYTES_PER_ENTRY * k + RKL2_BYTES_PER_FLUID
    fit = max(0.0, (limit - BASE_BYTES) / per_particle)
    fits = (f"at most ~{fit:.3g} particles fit in {limit / 1e6:.0f} MB at ~{k:.0f} neighbours "
            "each" if fit >= 100 else f"at ~{k:.3g} neighbours per particle no useful case fits "
            f"in {limit / 1e6:.0f} MB (reduce {NEIGHBOUR_PARAMETERS})")
    name = "particles_across" if p["particles_across"] is not None else "particles"
    if k > 1000:  # a smoothing length of many spacings, rather than the count, is the cause
        name = _first_given(p, ("smoothing_length", "h_over_dx"), name)
    raise ParameterError(name, p[name],
                         f"a case that fits in {source}: this one needs ~{need / 1e6:.3g} MB "
                         f"({info['fluid_particles']:.3g} fluid + {info['wall_particles']:.3g} "
                         f"wall particles, ~{k:.0f} neighbours each). The size is driven by "
                         f"{SIZE_PARAMETERS} (particle count) and {NEIGHBOUR_PARAMETERS} "
                         f"(neighbours per particle): {fits} (or raise max_memory_mb where "
                         "more memory is there)")


def pipeline_limit_mb(config: dict[str, Any]) -> float | None:
    """The per-job memory limit the pipeline plans with: the config's top-level
    ``max_memory_mb``, else the environment variable SPH_MAX_MEMORY_MB, else None
    (= the memory available on the machine that checks the config)."""
    value = config.get("max_memory_mb")
    if value is None and os.environ.get("SPH_MAX_MEMORY_MB"):
        try:
            value = float(os.environ["SPH_MAX_MEMORY_MB"])
        except ValueError:
            raise ParameterError("SPH_MAX_MEMORY_MB", os.environ["SPH_MAX_MEMORY_MB"],
                                 "a number of MB") from None
    return None if value is None else float(value)


def _first_given(params: dict[str, Any], names: tuple[str, ...], default: str) -> str:
    return next((n for n in names if params.get(n) is not None), default)
