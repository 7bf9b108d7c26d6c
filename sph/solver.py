"""Run one case: parameters in, xarray Dataset out."""
from __future__ import annotations

import math
import time as clock
from typing import Callable

import numpy as np

from . import budget, io, kernels, measure, scenes
from .integrator import System, stable_time_step
from .params import parameter_hash, validate

Progress = Callable[[float, float, int, int], None]  # (simulated t, t_end, step, steps)


def plan(params: dict) -> dict:
    """Validated parameters plus the derived quantities, without simulating."""
    p = validate(params)
    budget.check_lengths(p)
    g = scenes.resolve_geometry(p)
    kernel = kernels.get(p["kernel"])
    d = p["diameter"] / 2
    force = p["body_force"] if p["body_force"] is not None else 2 * p["viscosity"] * p["v0"] / d**2
    c0 = p["sound_speed_factor"] * p["v0"]
    dt_max = stable_time_step(g["h"], c0, p["v0"], force, p["viscosity"], p["dt_factor"])
    budget.check_steps(params or {}, p, dt_max)  # refuses before the counts below overflow
    steps_per_output = max(1, math.ceil(p["output_interval"] / dt_max * (1 - 1e-12)))
    outputs = int(math.floor(p["t_end"] / p["output_interval"] * (1 + 1e-12)))
    fluid = g["particles_across"] * g["particles_along"]
    wall = 2 * g["wall_layers"] * g["particles_along"]
    neighbours_estimate = math.pi * (g["support_radius"] / g["dx"]) ** 2
    info = dict(params=p, **g, fluid_particles=fluid, wall_particles=wall, body_force=force,
                c0=c0, dt=p["output_interval"] / steps_per_output,
                steps_per_output=steps_per_output, output_times=outputs,
                steps=outputs * steps_per_output, reynolds=p["v0"] * p["diameter"] / p["viscosity"],
                kernel_source=kernel.source,
                estimated_pair_interactions=int(fluid * neighbours_estimate))
    info["memory_bytes"] = budget.memory_bytes(info)
    return info


def build_system(info: dict) -> tuple[System, scenes.Scene]:
    p = info["params"]
    scene = scenes.build(p)
    kernel = kernels.get(p["kernel"])
    n_fluid, n_wall = len(scene.fluid_position), len(scene.wall_position)
    n = n_fluid + n_wall
    pos = np.concatenate([scene.fluid_position, scene.wall_position]).astype(np.float64)
    system = System(
        pos=np.ascontiguousarray(pos), vel=np.zeros((n, 2)), acc=np.zeros((n, 2)),
        rho=np.full(n, p["density"]), p=np.zeros(n), drho=np.zeros(n),
        wall_depth=scene.wall_normal_distance.astype(np.float64), n_fluid=n_fluid,
        mass=scene.mass, kcode=kernel.code, h=scene.h, sigma=kernel.sigma[2],
        support=kernel.support, length=scene.length, height=scene.height,
        half_width=scene.half_width, nu=p["viscosity"], eta2=p["eta2"] * scene.h**2,
        force=info["body_force"], rho0=p["density"], c0=info["c0"], gamma=p["gamma"],
        tait=p["eos"] == "tait", alpha=p["artificial_viscosity"],
        summation=p["density_method"] == "summation",
        morris_walls=p["wall_velocity"] == "morris", walls=p["walls"],
        skin=p["neighbour_skin"] * scene.dx, corrected=p["laplacian_correction"])
    return system, scene


def run(params: dict, progress: Progress | None = None) -> "xarray.Dataset":  # noqa: F821
    """Simulate one case and return its Dataset (status 'completed' or 'diverged')."""
    import numba

    info = plan(params)
    p = info["params"]
    numba.set_num_threads(min(p["threads"], numba.config.NUMBA_NUM_THREADS))
    started = clock.perf_counter()
    system, scene = build_system(info)
    system.update_neighbours()
    summation = system.summation
    system.summation = True  # every method starts from the kernel-summed density
    system.compute_forces()
    if system.corrected:  # the first step too uses the correction of its own configuration
        system.compute_forces()
    system.summation = summation
    interactions = system.interactions()

    dt, per_output = info["dt"], info["steps_per_output"]
    edges = measure.bin_edges(scene.half_width, p["profile_bins"] or scene.particles_across)
    records, snapshots = [], []
    status, reason, failed_at, failed_step = "completed", "", math.nan, -1
    step = 0
    for k in range(1, info["output_times"] + 1):
        for _ in range(per_output):
            system.step(dt)
            step += 1
            problem = _divergence(system, p)
            if problem:
                status, reason, failed_at, failed_step = "diverged", problem, step * dt, step
                break
            if progress is not None:
                progress(step * dt, info["steps"] * dt, step, info["steps"])
        if status == "diverged":
            break
        t = k * per_output * dt
        n = system.n_fluid
        record = measure.measure(system.pos[:n], system.vel[:n], t, scene.half_width,
                                 p["viscosity"], info["body_force"], p["v0"], edges)
        record["time"] = t
        record["mean_velocity_x"] = float(system.vel[:n, 0].mean())
        record["max_density_deviation"] = float(np.abs(system.rho[:n] / p["density"] - 1).max())
        records.append(record)
        # first and latest output; the latest is the last one reached if the run diverges
        if snapshots:
            snapshots[1:] = [_snapshot(system, t)]
        else:
            snapshots.append(_snapshot(system, t))
    derived = {key: info[key] for key in (
        "dx", "h", "support_radius", "particles_along", "segment_length", "fluid_particles",
        "wall_particles", "dt", "c0", "reynolds")}
    derived.update(
        steps=step, mean_neighbours=interactions / system.n_fluid,
        pair_interactions_per_step=interactions,
        neighbour_rebuilds=system.rebuilds, status=status, divergence_reason=reason,
        divergence_time=failed_at, divergence_step=failed_step,
        wall_seconds=clock.perf_counter() - started, params_hash=parameter_hash(p))
    resolved = dict(p, particles=p["particles"] or system.n_fluid,
                    particles_across=scene.particles_across, h_over_dx=scene.h / scene.dx,
                    smoothing_length=scene.h, body_force=info["body_force"],
                    wall_layers=scene.wall_layers,
                    profile_bins=p["profile_bins"] or scene.particles_across)
    return io.to_dataset(records, snapshots, edges, scene.wall_position, resolved, derived)


def _divergence(system: System, p: dict) -> str:
    nonfinite, density, speed, crossed = system.health()
    if nonfinite:
        return "non-finite value"
    if density > p["density_tolerance"]:
        return f"density deviation {density:.3g} > density_tolerance {p['density_tolerance']:g}"
    if crossed:
        return "fluid particle crossed a wall"
    if speed > p["speed_bound"] * p["v0"]:
        return f"speed {speed:.3g} m/s > speed_bound x v0 = {p['speed_bound'] * p['v0']:.3g} m/s"
    return ""


def _snapshot(system: System, t: float) -> dict:
    n = system.n_fluid
    return dict(time=t, position=system.pos[:n].copy(), velocity=system.vel[:n].copy(),
                density=system.rho[:n].copy(), pressure=system.p[:n].copy())
