"""Run one case: parameters in, xarray Dataset out.

The solver reads a :class:`sph.scenes.Scene` and runs only what it needs: the
dimension comes from its periodic box, wall loops only when it has wall
particles, the body force only where it is not zero.

Choices made here: particle masses are consistent by default (scaled at the start
until the summation density is rho0 at every particle; exact already on a lattice, it
removes the start-up pressure of the pipe's rings and of moderate disorder); where
lattice rows slide past walls and each other (a scene with walls and a shear strain
v0 t_end / D above SLIDING_STRAIN) the auto settings turn on the background pressure
and, in 2D, the tensor Laplacian correction, and elsewhere the run is the one without
them, bit for bit; a diverged run is a result, whose file keeps every output reached
and says why and when it stopped.
"""
from __future__ import annotations

import math
import time as clock
from typing import Callable

import numpy as np

from . import budget, equations, io, kernels, measure, regularisation, scenes
from .equations import density_from_pressure
from .integrator import System, stable_time_step
from .params import ParameterError, parameter_hash, validate

Progress = Callable[[float, float, int, int], None]  # (simulated t, t_end, step, steps)


def plan(params: dict) -> dict:
    """Validated parameters plus the derived quantities, without simulating."""
    p = validate(params)
    budget.check_lengths(p)
    g = scenes.geometry(p)
    kernel = kernels.get(p["kernel"])
    force = max(abs(f) for f in g["body_force"])
    v_ref = g["reference_speed"]
    c0 = p["sound_speed_factor"] * v_ref
    if p["dt_factor"] is None:
        dt_factor = kernel.default_dt_factor(g["dim"])
        acoustic_dt_factor = kernel.default_acoustic_dt_factor(g["dim"])
    else:
        dt_factor = acoustic_dt_factor = p["dt_factor"]
    dt_max = stable_time_step(g["h"], c0, v_ref, force, p["viscosity"], dt_factor,
                              g["wall_layers"], acoustic_dt_factor)
    budget.check_steps(params or {}, p, dt_max)  # refuses before the counts below overflow
    steps_per_output = max(1, math.ceil(p["output_interval"] / dt_max * (1 - 1e-12)))
    outputs = int(math.floor(p["t_end"] / p["output_interval"] * (1 + 1e-12)))
    fluid, wall = g["fluid_particles"], g["wall_particles"]
    reynolds = v_ref * p["diameter"] / p["viscosity"]
    density_method = p["density_method"]
    if density_method == "auto":
        density_method = g.get("auto", {}).get("density_method", "summation")
    info = dict(**remedies(p, g, density_method), **_pressure_and_laplacian(p, g, kernel),
                density_method=density_method, params=p,
                **g, c0=c0, dt_factor=dt_factor, acoustic_dt_factor=acoustic_dt_factor,
                dt=p["output_interval"] / steps_per_output, steps_per_output=steps_per_output,
                output_times=outputs, steps=outputs * steps_per_output,
                reynolds=reynolds, kernel_source=kernel.source,
                estimated_pair_interactions=int(fluid * g["neighbours_estimate"]))
    info["memory_bytes"] = budget.memory_bytes(info)
    info["estimated_cpu_hours"] = budget.cpu_hours(info)
    return info


#: shear strain U t_end / D above which the rows of a walled lattice count as sliding past
#: each other (near the channel's walls the strain is 4x this: 0.04 spacings per row at
#: the threshold, where the trace correction's error is ~0.01 %; the thesis's case has 0.0075)
SLIDING_STRAIN = 0.01


def _pressure_and_laplacian(p: dict, g: dict, kernel: kernels.Kernel) -> dict:
    """The background pressure (Pa) and the Laplacian correction's form that the auto
    settings resolve to: both only where lattice rows slide past walls and each other (a
    scene with walls and a shear strain above SLIDING_STRAIN); elsewhere the run is the one
    without them, bit for bit (the tensor form costs ~35 % a step)."""
    sliding = (g["wall_particles"] > 0
               and g["reference_speed"] * p["t_end"] / p["diameter"] > SLIDING_STRAIN)
    factor = p["background_pressure"]
    if factor is None:
        factor = kernel.default_background_pressure(g["dim"]) if sliding else 0.0
    form = p["laplacian_correction_form"]
    if form == "tensor" and g["dim"] != 2:
        raise ParameterError("laplacian_correction_form", form,
                             f"trace or auto in {g['dim']}D (the tensor form is 2D only)")
    tensor = p["laplacian_correction"] and (
        form == "tensor" or (form == "auto" and sliding and g["dim"] == 2))
    return dict(background_pressure_pa=factor * p["density"] * g["reference_speed"] ** 2,
                background_pressure_factor=factor, tensor_correction_on=tensor)


def remedies(p: dict, g: dict, density_method: str) -> dict:
    """What the auto settings of shifting, density diffusion and relaxation resolve to:
    on for a disordered start, and where the scene asks for them (``g["auto"]``: the
    vortex, whose particles leave any lattice)."""
    disordered = p["layout"] == "random" or p["jitter"] > 0
    scene_choice = g.get("auto", {})

    def chosen(name, default=False):
        return p[name] == "on" or (p[name] == "auto" and scene_choice.get(name, default))

    # Not in the channel at Re 100 on a lattice: there the rows slide past each other
    # and shifting at the default coefficient diverges (20 across, README)
    shifting = chosen("shifting", disordered)
    relaxation = chosen("relaxation", disordered)
    continuity = density_method == "continuity"
    delta = p["density_diffusion"]
    if delta is None:
        delta = 0.1 if continuity else 0.0
    form = p["density_diffusion_form"]
    if form == "auto":
        form = scene_choice.get("density_diffusion_form", "molteni")
    return dict(shifting_on=shifting, density_diffusion_delta=delta if continuity else 0.0,
                relaxation_on=relaxation, smoothing_correction_on=chosen("smoothing_correction"),
                density_diffusion_antuono=continuity and delta > 0 and form == "antuono")


def build_system(info: dict) -> tuple[System, scenes.Scene]:
    p = info["params"]
    scene = scenes.build(p)
    kernel = kernels.get(p["kernel"])
    n_fluid, dim = scene.fluid_position.shape
    pos = np.concatenate([scene.fluid_position, scene.wall_position]).astype(np.float64)
    n = len(pos)
    vel = np.zeros((n, dim))
    if scene.initial_velocity is not None:
        vel[:n_fluid] = scene.initial_velocity
    rho = np.full(n, p["density"])
    tait = p["eos"] == "tait"
    if scene.initial_pressure is not None:
        rho[:n_fluid] = [density_from_pressure(x, p["density"], info["c0"], p["gamma"], tait)
                         for x in scene.initial_pressure]
    h = scene.sizes["h"]
    system = System(
        pos=np.ascontiguousarray(pos), vel=vel, rho=rho,
        mass=np.concatenate([scene.fluid_mass, scene.wall_mass]).astype(np.float64),
        wall_normal=np.ascontiguousarray(scene.wall_normal, dtype=np.float64),
        wall_distance=np.ascontiguousarray(scene.wall_distance, dtype=np.float64),
        wall_velocity=np.ascontiguousarray(scene.wall_velocity, dtype=np.float64),
        wall_curvature=np.ascontiguousarray(scene.wall_curvature, dtype=np.float64),
        wall_axis=np.ascontiguousarray(scene.wall_axis, dtype=np.float64),
        n_fluid=n_fluid, periods=scene.periods, h=h,
        kcode=kernel.loop_code(disordered=info["shifting_on"]),  # shifting: off the lattice
        disordered=info["shifting_on"],
        sigma=kernel.sigma[dim], support=kernel.support, nu=p["viscosity"],
        eta2=p["eta2"] * h**2, force=scene.body_force, rho0=p["density"], c0=info["c0"],
        gamma=p["gamma"], tait=tait, alpha=p["artificial_viscosity"],
        summation=info["density_method"] == "summation",
        wall_model=equations.WALL_MODELS[p["wall_velocity"]],
        skin=info["neighbour_skin"] * scene.sizes["dx"], corrected=p["laplacian_correction"],
        tensor_corrected=info["tensor_correction_on"],
        p_background=info["background_pressure_pa"],
        shift_coefficient=p["shifting_coefficient"] if info["shifting_on"] else 0.0,
        shift_speed=scene.reference_speed, shift_interval=p["shifting_interval"],
        delta=info["density_diffusion_delta"],
        dx=scene.sizes["dx"], antuono=info["density_diffusion_antuono"],
        smoothing_c=kernels.smoothing_coefficient(kernel.code, h, kernel.support, dim)
        if info["smoothing_correction_on"] else 0.0)
    return system, scene


RELAXATION_TOLERANCE = 0.01  # max |C / C_lattice - 1| at which the relaxation stops


def relax(system: System, scene: scenes.Scene, p: dict, info: dict) -> dict:
    """The relaxation stage before t = 0 (sph.regularisation.relax), then the scene's
    initial velocity and pressure at the settled positions. Returns what to record."""
    if not info["relaxation_on"]:
        return dict(relaxation_applied="none", relaxation_iterations=0,
                    relaxation_initial_residual=math.nan, relaxation_residual=math.nan,
                    relaxation_seconds=0.0)
    started = clock.perf_counter()
    system.update_neighbours()
    used, first, residual = regularisation.relax(system, scene.sizes["dx"],
                                                 p["relaxation_iterations"], RELAXATION_TOLERANCE)
    n = system.n_fluid
    if scene.initial_fields is not None:
        velocity, pressure = scene.initial_fields(system.pos[:n])
        system.vel[:n] = velocity
        system.vforce[:n] = velocity
        system.rho[:n] = [density_from_pressure(x, system.rho0, system.c0, system.gamma,
                                                system.tait) for x in pressure]
    return dict(relaxation_applied="shifting along the concentration gradient, walls fixed "
                "(sph.regularisation.relax)", relaxation_iterations=used,
                relaxation_initial_residual=first, relaxation_residual=residual,
                relaxation_seconds=clock.perf_counter() - started)


def start(system: System, scene_density: bool = False, consistent_mass: bool = False) -> None:
    """Neighbour list and the forces of the initial state. Every density method starts
    from the kernel-summed density, except that the continuity equation starts from the
    scene's own density (``scene_density``: the one of its initial pressure)."""
    system.update_neighbours()
    summation = system.summation
    initial = system.rho.copy()
    if consistent_mass:
        system.mass_iterations, system.mass_correction = _consistent_masses(system)
    system.summation = True
    system.compute_forces()
    if system.corrected:  # the first step too uses the correction of its own configuration
        system.compute_forces()
    system.initial_density_deviation = float(
        np.abs(system.rho[: system.n_fluid] / system.rho0 - 1).max())
    system.summation = summation
    if not summation:  # the continuity density's first rate, D_0, comes with these forces
        if scene_density:
            system.rho[:] = initial
        system.compute_forces()


def run(params: dict, progress: Progress | None = None) -> "xarray.Dataset":  # noqa: F821
    """Simulate one case and return its Dataset (status 'completed' or 'diverged')."""
    import numba

    info = plan(params)
    p = info["params"]
    numba.set_num_threads(min(p["threads"], numba.config.NUMBA_NUM_THREADS))
    started = clock.perf_counter()
    system, scene = build_system(info)
    relaxed = relax(system, scene, p, info)
    start(system, scene_density=scene.initial_pressure is not None,
          consistent_mass=p["particle_mass"] == "consistent")
    interactions = system.interactions()

    dt, per_output = info["dt"], info["steps_per_output"]
    records, snapshots = [], []
    status, reason, failed_at, failed_step = "completed", "", math.nan, -1
    step = 0
    for k in range(1, info["output_times"] + 1):
        for _ in range(per_output):
            system.step(dt)
            step += 1
            problem = _divergence(system, scene, p, info)
            if problem:
                status, reason, failed_at, failed_step = "diverged", problem, step * dt, step
                break
            if progress is not None:
                progress(step * dt, info["steps"] * dt, step, info["steps"])
        if status == "diverged":
            break
        t = k * p["output_interval"]  # = k * per_output * dt, without its rounding
        records.append(measure.measure(system, scene, t))
        # first and latest output; the latest is the last one reached if the run diverges
        if snapshots:
            snapshots[1:] = [_snapshot(system, t)]
        else:
            snapshots.append(_snapshot(system, t))
    derived = {key: info[key] for key in (
        "dx", "h", "support_radius", "particles_along", "segment_length", "fluid_particles",
        "wall_particles", "dt", "c0", "reynolds", "dim", "acoustic_dt_factor")}
    derived.update(
        steps=step, mean_neighbours=interactions / system.n_fluid,
        pair_interactions_per_step=interactions, reference_speed=scene.reference_speed,
        neighbour_rebuilds=system.rebuilds, mass_iterations=system.mass_iterations,
        initial_density_deviation=system.initial_density_deviation,
        largest_mass_correction=system.mass_correction, status=status, divergence_reason=reason,
        divergence_time=failed_at, divergence_step=failed_step,
        exact_solution=scene.exact_source if scene.exact_velocity else "",
        no_exact_reason=scene.no_exact_reason,
        # what the auto settings resolved to (the parameters keep their own names)
        **relaxed, shifting_applied="delta-plus (Sun et al. 2017) with Taylor correction"
        if info["shifting_on"] else "none",
        density_diffusion_applied=info["density_diffusion_delta"],
        background_pressure_applied=info["background_pressure_pa"],
        laplacian_correction_applied=("tensor" if info["tensor_correction_on"] else "trace")
        if p["laplacian_correction"] else "none",
        smoothing_correction=system.smoothing_c,
        density_diffusion_form="antuono" if system.antuono else "molteni",
        wall_seconds=clock.perf_counter() - started, params_hash=parameter_hash(p))
    sizes = scene.sizes
    resolved = dict(p, density_method=info["density_method"],
                    particles=p["particles"] or system.n_fluid,
                    particles_across=sizes["particles_across"],
                    neighbour_skin=info["neighbour_skin"],
                    h_over_dx=sizes["h"] / sizes["dx"], smoothing_length=sizes["h"],
                    background_pressure=info["background_pressure_factor"],
                    body_force=scene.body_force[0], dt_factor=info["dt_factor"],
                    wall_layers=sizes["wall_layers"],
                    profile_bins=len(scene.profile.edges) - 1 if scene.profile else None)
    return io.to_dataset(records, snapshots, scene, resolved, derived)


MASS_TOLERANCE = 1e-12  # |rho/rho0 - 1| after the consistent-mass iteration
MASS_ITERATIONS = 150  # rings converge in ~100; strong disorder has no positive solution


def _consistent_masses(system: System) -> tuple[int, float]:
    """Scale each fluid mass by rho0 / rho until the summation density is rho0 everywhere
    (the multiplicative fixed point m_a <- m_a rho0 / sum_b m_b W_ab; wall masses fixed).
    Where particles cluster so closely that no positive masses achieve it (a random
    layout), the iteration stops after MASS_ITERATIONS with the residual left in the
    density. Returns the iterations used and the largest relative change of a mass."""
    n = system.n_fluid
    original = system.mass[:n].copy()
    nl = system.nlist
    for iteration in range(1, MASS_ITERATIONS + 1):
        equations.summation_density(system.pos, n, nl.offsets, nl.neighbours, system.mass,
                                    *system._common(), system.rho0, system.c0, system.gamma,
                                    system.tait, system.rho, system.p, system.inv_rho,
                                    system.p_over_rho2, system.p_background)
        ratio = system.rho0 / system.rho[:n]
        if np.abs(ratio - 1).max() < MASS_TOLERANCE:
            break
        system.mass[:n] *= ratio
    return iteration, float(np.abs(system.mass[:n] / original - 1).max())


def _divergence(system: System, scene: scenes.Scene, p: dict, info: dict) -> str:
    nonfinite, density, speed = system.health()
    if nonfinite:
        return "non-finite value"
    if density > p["density_tolerance"]:
        return f"density deviation {density:.3g} > density_tolerance {p['density_tolerance']:g}"
    if scene.escaped is not None and scene.escaped(system.pos[: system.n_fluid]):
        return "fluid particle crossed a wall"
    bound = p["speed_bound"] * scene.reference_speed
    if speed > bound:
        return f"speed {speed:.3g} m/s > speed_bound x reference speed = {bound:.3g} m/s"
    return ""


def _snapshot(system: System, t: float) -> dict:
    n = system.n_fluid
    return dict(time=t, position=system.pos[:n].copy(), velocity=system.vel[:n].copy(),
                density=system.rho[:n].copy(), pressure=system.p[:n].copy())
