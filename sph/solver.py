"""Run one case: parameters in, xarray Dataset out.

The solver reads a :class:`sph.scenes.Scene` and runs only what it needs: the
dimension comes from its periodic box, wall loops only when it has wall
particles, the body force only where it is not zero.

Choices made here: particle masses are consistent by default (scaled at the start
until the summation density is rho0 at every particle; exact already on a lattice, it
removes the start-up pressure of the pipe's rings and of moderate disorder); every
automatic numerical choice comes from sph.scheme's rules (declared physics, layout and
resolution, never t_end or the output interval); the step is the stable one and each
output is taken at the first step that reaches it, at that step's exact time; a diverged
run is a result, whose file keeps every output reached and says why and when it stopped.
"""
from __future__ import annotations

import math
import os
import time as clock
import warnings
from typing import Callable

import numpy as np
from numba.core import event as numba_events

from . import budget, equations, io, kernels, measure, regularisation, scenes, scheme, viscous
from .equations import density_from_pressure
from .integrator import (REFERENCE_WALL_LAYERS, STEPS_PER_PERIOD, System, stable_time_step,
                         viscous_stiffening)
from .params import ParameterError, ParameterWarning, parameter_hash, validate

Progress = Callable[[float, float, int, int], None]  # (simulated t, t_end, step, steps)


def plan(params: dict) -> dict:
    """Validated parameters plus the derived quantities, without simulating."""
    p = validate(params)
    budget.check_lengths(p)
    g = scenes.geometry(p)
    kernel = kernels.get(p["kernel"])
    dt_max, dt_factor, acoustic_dt_factor, c0, split = _time_step(p, g, kernel)
    v_ref = g["reference_speed"]
    # refuses before the counts below overflow, naming the parameter that drives them
    schedule = split["schedule"]
    steps = schedule.steps_to(p["t_end"]) if schedule else None
    budget.check_steps(params or {}, p, dt_max, steps_of=_step_count, steps=steps)
    outputs = int(math.floor(p["t_end"] / p["output_interval"] * (1 + 1e-12)))
    fluid = g["fluid_particles"]
    reynolds = v_ref * p["diameter"] / p["viscosity"]
    info = dict(**scheme.resolve(p, g, kernel, dt_max), params=p,
                **g, c0=c0, dt_factor=dt_factor, acoustic_dt_factor=acoustic_dt_factor,
                dt=dt_max, output_times=outputs,
                steps=int(steps if schedule else budget.step_count(p, dt_max)), schedule=schedule,
                reynolds=reynolds, kernel_source=kernel.source,
                estimated_pair_interactions=int(fluid * g["neighbours_estimate"]),
                viscous_integrator_applied=split["viscous_integrator_applied"],
                explicit_dt=split["explicit_dt"], accuracy_dt=split["accuracy_dt"],
                reference_dt=split["reference_dt"],
                stages_estimate=split["stages_estimate"])
    info["pair_passes_per_step"] = budget.passes_per_step(info)
    info["memory_bytes"] = budget.memory_bytes(info)
    info["estimated_cpu_hours"] = budget.cpu_hours(info)
    info.update(_warnings(p, v_ref / c0, shifted_summation=info["shifting_on"]
                          and info["density_method"] == "summation"))
    return info


def _time_step(p: dict, g: dict, kernel: kernels.Kernel) -> tuple:
    """(time step, dt_factor, acoustic dt_factor, c0, the viscous integrator's choice) of
    the case: the stable explicit step, or rkl2's (_viscous_step)."""
    force = max(abs(f) for f in g.get("peak_body_force", g["body_force"]))  # over a period
    c0 = sound_speed(p, g)
    if p["dt_factor"] is None:
        dt_factor = kernel.default_dt_factor(g["dim"])
        acoustic_dt_factor = kernel.default_acoustic_dt_factor(g["dim"])
    else:
        dt_factor = acoustic_dt_factor = p["dt_factor"]
    smoothing_c = smoothing_coefficient(p, g, kernel)
    dt_max = _explicit_step(p, g, kernel, c0, force, smoothing_c, dt_factor, acoustic_dt_factor)
    split = _viscous_step(p, g, dt_max, dt_factor, acoustic_dt_factor, c0,
                          kernel.default_dt_factor(g["dim"]), force, smoothing_c)
    split["reference_dt"] = _explicit_step(p, g, kernel, c0, force, smoothing_c,
                                           kernel.default_dt_factor(g["dim"]),
                                           kernel.default_acoustic_dt_factor(g["dim"]))
    return split["dt"], dt_factor, acoustic_dt_factor, c0, split


def _explicit_step(p, g, kernel, c0, force, smoothing_c, dt_factor, acoustic_dt_factor):
    """The explicit stable step (stable_time_step) at the given dt_factors."""
    return stable_time_step(g["h"], c0, g["reference_speed"], force, p["viscosity"],
                            dt_factor, g["wall_layers"], acoustic_dt_factor,
                            g.get("shortest_driving_period"), smoothing_c,
                            kernel.default_dt_factor(g["dim"]))


def smoothing_coefficient(p: dict, g: dict, kernel: kernels.Kernel) -> float:
    """c of the viscous smoothing correction (m^2), 0 where sph.scheme leaves it off."""
    if not scheme.smoothing_correction(p):
        return 0.0
    return kernels.smoothing_coefficient(kernel.code, g["h"], kernel.support, g["dim"])


def sound_speed(p: dict, g: dict) -> float:
    """c0 = sound_speed_factor x max(U, sqrt(dp / rho0)): U the reference speed, dp the
    pressure differences the flow's driving sets up, where the scene declares them
    (``pressure_scale``: a pressure-driven duct), so that the density varies by ~ dp /
    (rho0 c0^2) = 1 / sound_speed_factor^2 (Morris, Fox & Zhu 1997, eq. 5, its c^2 >= F L
    term; a body-force-driven periodic flow has none)."""
    scale = math.sqrt(g.get("pressure_scale", 0.0) / p["density"])
    return p["sound_speed_factor"] * max(g["reference_speed"], scale)


def _viscous_step(p: dict, g: dict, explicit_dt: float, dt_factor: float,
                  acoustic_dt_factor: float, c0: float, kernel_dt_factor: float,
                  force: float, smoothing_c: float = 0.0) -> dict:
    """The viscous integrator the case resolves to and its step (sph.viscous): the
    explicit step, or the accuracy step within the acoustic, body-force and driving-period
    limits of stable_time_step."""
    h, nu, v = g["h"], p["viscosity"], g["reference_speed"]
    limits = [acoustic_dt_factor * 0.25 * h / (c0 + v)]
    if force != 0.0:
        limits.append(dt_factor * 0.25 * math.sqrt(h / force))
    if g.get("shortest_driving_period") is not None:
        limits.append(dt_factor * g["shortest_driving_period"] / STEPS_PER_PERIOD)
    decay = getattr(scenes.module(p["scene"]), "VISCOUS_DECAY", viscous.CHANNEL_DECAY)
    accuracy = viscous.accuracy_time_step(g["dx"], nu, p["diameter"], decay, p["dt_accuracy"])
    # the explicit viscous step at the kernel's default dt_factor, for the stage estimate
    limit = (kernel_dt_factor * 0.125 * h * h / nu
             / max(1.0, g["wall_layers"] / REFERENCE_WALL_LAYERS)
             / viscous_stiffening(h, smoothing_c, kernel_dt_factor))
    split_dt = min(limits + [accuracy, viscous.stage_limited_step(limit)])
    affine = g["wall_particles"] == 0 or p["wall_velocity"] != "adami"
    if p["viscous_integrator"] == "rkl2" and not affine:
        raise ParameterError("viscous_integrator", "rkl2", "explicit or auto with "
                             "wall_velocity adami (its mirror velocity is not affine in the "
                             "fluid particle's own velocity; quadratic and morris are)")
    # rkl2's wall source sees the body force, not F - a_w
    if g.get("accelerating_walls") or g.get("wall_source_varies"):
        affine = False
        if p["viscous_integrator"] == "rkl2":
            raise ParameterError("viscous_integrator", "rkl2", "explicit or auto for walls "
                                 "that accelerate (womersley in scene couette) or whose "
                                 "momentum balance takes the pressure gradient (the open "
                                 "scenes): rkl2's wall model takes the body force alone")
    chosen = viscous.choose(p["viscous_integrator"], explicit_dt, split_dt, affine)
    stages = viscous.planned_stages(split_dt, limit) if chosen == "rkl2" else 0
    schedule = (viscous.Schedule(min(explicit_dt, split_dt), split_dt,
                                 viscous.RAMP * p["dt_accuracy"]) if chosen == "rkl2" else None)
    return dict(viscous_integrator_applied=chosen, explicit_dt=explicit_dt,
                accuracy_dt=accuracy, dt=split_dt if chosen == "rkl2" else explicit_dt,
                stages_estimate=stages, schedule=schedule)


def _step_count(params: dict) -> float:
    """The step count of a case, unchecked (budget.check_steps asks it which given
    parameter drives the count of a case it refuses)."""
    p = validate(params)
    budget.check_lengths(p)
    g = scenes.geometry(p)
    dt, _, _, _, split = _time_step(p, g, kernels.get(p["kernel"]))
    if split["schedule"] is not None:
        return split["schedule"].steps_to(p["t_end"])
    return budget.step_count(p, dt)


#: reference speed / c0 above which the flow is not weakly compressible (density
#: deviations ~ Ma^2, 9 % at 0.3)
MACH_LIMIT = 0.3


def _warnings(p: dict, mach: float, shifted_summation: bool = False) -> dict:
    """What runs but perhaps not as meant: threads beyond this process's cores, a Mach
    number above MACH_LIMIT, shifting with a summation density (sph.scheme). run() warns of
    them and records them."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    found = []
    if p["threads"] > cores:
        found.append(f"threads = {p['threads']} but this process may run on {cores} cores "
                     "(os.sched_getaffinity): more threads only share them (the case's "
                     "threads_used says how many ran)")
    if mach > MACH_LIMIT:
        found.append(f"Mach number {mach:.3g} (reference speed / c0 = 1 / sound_speed_factor) "
                     f"> {MACH_LIMIT}: the flow is not weakly compressible (density "
                     f"deviations ~ Ma^2 = {mach**2:.2g}); sound_speed_factor >= "
                     f"{1 / MACH_LIMIT:.3g} keeps it below")
    if shifted_summation:
        found.append("shifting with density_method = summation: the kernel sum turns each "
                     "shift into pressure (errors of several percent measured on a lattice "
                     "channel and pipe; sph.scheme); density_method = continuity (or auto) "
                     "is the shift's")
    return dict(mach_number=mach, cpu_cores_available=cores, warnings=found)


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
    split = info.get("viscous_integrator_applied") == "rkl2"
    system = (viscous.SplitSystem if split else System)(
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
        pressure_gradient_scale=info["pressure_gradient_scale"],
        shift_diffusivity=info["shift_diffusivity"],
        shift_heun=p["shift_integrator"] == "heun",
        shift_reference_step=info["reference_dt"],
        delta=info["density_diffusion_delta"],
        dx=scene.sizes["dx"], antuono=info["density_diffusion_antuono"],
        smoothing_c=smoothing_coefficient(p, info, kernel), driving=scene.driving,
        open_ends=scene.open_ends)
    return system, scene


RELAXATION_TOLERANCE = 0.01  # max |C / C_lattice - 1| at which the relaxation stops


class CompileClock(numba_events.Listener):
    """The seconds numba spends compiling the loops a case calls first (event
    numba:compile; loading them from its cache is not an event and stays in the clock):
    kept out of wall_seconds, so a case costs about the same whether the machine's cache
    is cold or warm (measured: a jittered channel of 10 across to 0.01 s, 69 s from an
    empty cache against 0.2 s from a full one) and the studies' costs measure the case."""

    def __init__(self):
        self.seconds = 0.0
        self._depth = 0
        self._started = 0.0

    def on_start(self, event):
        if self._depth == 0:
            self._started = clock.perf_counter()
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            self.seconds += clock.perf_counter() - self._started


def relax(system: System, scene: scenes.Scene, p: dict, info: dict,
          compile_clock: CompileClock | None = None) -> dict:
    """The relaxation stage before t = 0 (sph.regularisation.relax), then the scene's
    initial velocity and pressure at the settled positions. Returns what to record (its
    seconds without the compilation ``compile_clock`` counts, if given)."""
    compile_clock = CompileClock() if compile_clock is None else compile_clock
    if not info["relaxation_on"]:
        return dict(relaxation_applied="none", relaxation_iterations=0,
                    relaxation_initial_residual=math.nan, relaxation_residual=math.nan,
                    relaxation_seconds=0.0)
    started = clock.perf_counter() - compile_clock.seconds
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
                relaxation_seconds=clock.perf_counter() - compile_clock.seconds - started)


def start(system: System, scene_density: bool = False, consistent_mass: bool = False) -> None:
    """Neighbour list, forces and shift rates of the initial state.
    Every density method starts from the kernel-summed density, except that the continuity
    equation starts from the scene's own density (``scene_density``: the one of its initial
    pressure)."""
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
        system.restart_lagged()  # the corrections of this density, not the kernel sum's
        system.compute_forces()
        system.start_kernel_sum_offset()


def run(params: dict, progress: Progress | None = None) -> "xarray.Dataset":  # noqa: F821
    """Simulate one case and return its Dataset (status 'completed' or 'diverged')."""
    import numba

    info = plan(params)
    for text in info["warnings"]:
        warnings.warn(text, ParameterWarning, stacklevel=2)
    p = info["params"]
    numba.set_num_threads(min(p["threads"], numba.config.NUMBA_NUM_THREADS))
    # numba's start-up (0.3-0.5 s, the same for every case) is paid before the clock, and
    # its compilation inside it is subtracted (CompileClock), so that wall_seconds, and
    # the cost the studies fit to it, measure the case
    kernels.shape_derivative(kernels.get(p["kernel"]).code, 0.0)
    compile_clock = CompileClock()
    with numba_events.install_listener("numba:compile", compile_clock):
        started = clock.perf_counter()
        system, scene = build_system(info)
        relaxed = relax(system, scene, p, info, compile_clock)
        consistent = p["particle_mass"] == "consistent"
        if scene.open_ends is not None:  # masses first, then the ends make them uniform along x
            initial = system.rho.copy()
            system.update_neighbours()
            if consistent:
                system.mass_iterations, system.mass_correction = _consistent_masses(system)
            system.rho[:] = initial
            scene.open_ends.start(system)
            consistent = False
        start(system, scene_density=scene.initial_pressure is not None, consistent_mass=consistent)
        interactions = system.interactions()
        if scene.started is not None:
            n = system.n_fluid
            scene.started(system.pos[:n], system.vel[:n], system.mass[:n])

        # The step is the stable one, whatever the output interval: an output is taken at the
        # first step that reaches its time and records that step's exact time (the exact
        # solution is measured there too), so a run to t1 is, bit for bit, the start of a run
        # to t2 > t1, and writing more often changes what is written, not the trajectory.
        # (rkl2: the step follows its schedule, sph.viscous.Schedule, the same way: a function
        # of the simulated time alone)
        dt, steps, schedule = info["dt"], info["steps"], info["schedule"]
        records, snapshots = [], []
        status, reason, failed_at, failed_step = "completed", "", math.nan, -1
        step, now = 0, 0.0
        t_end = steps * dt if schedule is None else p["t_end"]
        for k in range(1, info["output_times"] + 1):
            nominal = k * p["output_interval"]
            while now < nominal * (1 - 1e-12):
                if schedule is None:
                    system.step(dt)
                    step += 1
                    now = step * dt
                else:
                    size = schedule.step(now)
                    system.step(size)
                    step += 1
                    now += size
                problem = _exchange(system, scene) or _divergence(system, scene, p, info)
                if problem:
                    status, reason, failed_at, failed_step = "diverged", problem, now, step
                    break
                if progress is not None:
                    progress(now, t_end, step, steps)
            if status == "diverged":
                break
            record = measure.measure(system, scene, now)
            record.update(time=nominal, simulated_time=now)
            records.append(record)
            # first and latest output; the latest is the last one reached if the run diverges
            if snapshots:
                snapshots[1:] = [_snapshot(system, scene, now)]
            else:
                snapshots.append(_snapshot(system, scene, now))
        elapsed = clock.perf_counter() - started - compile_clock.seconds
    clumped_at, closest = _clumping(records, p["clumping_spacing"])
    derived = {key: info[key] for key in (
        "dx", "h", "support_radius", "particles_along", "segment_length", "fluid_particles",
        "wall_particles", "dt", "c0", "reynolds", "dim", "acoustic_dt_factor", "mach_number",
        "cpu_cores_available", "explicit_dt", "accuracy_dt", "reference_dt")}
    derived.update(
        steps=step, mean_neighbours=interactions / system.n_fluid,
        pair_interactions_per_step=interactions, reference_speed=scene.reference_speed,
        neighbour_rebuilds=system.rebuilds, mass_iterations=system.mass_iterations,
        initial_density_deviation=system.initial_density_deviation,
        largest_mass_correction=system.mass_correction, status=status, divergence_reason=reason,
        divergence_time=failed_at, divergence_step=failed_step,
        clumping_time=clumped_at, closest_pair_spacing_min=closest,
        exact_solution=scene.exact_source if scene.exact_velocity else "",
        no_exact_reason=scene.no_exact_reason,
        # what the auto settings resolved to (the parameters keep their own names)
        **relaxed, shifting_applied="delta-plus (Sun et al. 2017) with Taylor correction, "
        + ("Heun's rule" if p["shift_integrator"] == "heun"
           else "forward Euler at the drift's midpoint")
        if info["shifting_on"] else "none",
        density_diffusion_applied=info["density_diffusion_delta"],
        shift_diffusivity=info["shift_diffusivity"],
        particles_disordered=info["particles_disordered"],
        background_pressure_applied=info["background_pressure_pa"],
        pressure_gradient_scale=info["pressure_gradient_scale"],
        laplacian_correction_applied=("tensor" if info["tensor_correction_on"] else "trace")
        if p["laplacian_correction"] else "none",
        smoothing_correction=system.smoothing_c,
        density_diffusion_form="antuono" if system.antuono else "molteni",
        viscous_integrator_applied=info["viscous_integrator_applied"],
        viscous_stages=getattr(system, "stages_taken", 0),
        viscous_stages_per_half_step=(float(np.mean(system.superstep_stages))
                                      if getattr(system, "superstep_stages", None) else 0.0),
        pair_passes=budget.passes_taken(system, relaxed["relaxation_iterations"]),
        shift_passes=system.calls["shift_pass"],
        threads_used=numba.get_num_threads(), warnings=" | ".join(info["warnings"]),
        # not recorded as parameters: the scene does not use them (sph.scenes.geometry)
        unused_parameters=", ".join(info["unused_parameters"]),
        wall_seconds=elapsed, compile_seconds=compile_clock.seconds,
        params_hash=parameter_hash(p),
        error_l2_normalisation=scene.error_norm_source if scene.error_norm else
        "the L2 norm of the exact velocity at the fluid particles at the output time")
    if scene.open_ends is not None:  # the buffers and what the open scene derived
        derived.update({key: scene.sizes[key] for key in OPEN_SIZES},
                       particle_exchanges=scene.open_ends.exchanges)
    if scene.summarise is not None:  # e.g. amplitude and phase over the last period
        derived.update(scene.summarise(records))
    sizes = scene.sizes
    resolved = dict(p, density_method=info["density_method"],
                    particles=p["particles"] or system.n_fluid,
                    particles_across=sizes["particles_across"],
                    neighbour_skin=info["neighbour_skin"],
                    h_over_dx=sizes["h"] / sizes["dx"], smoothing_length=sizes["h"],
                    background_pressure=info["background_pressure_factor"],
                    shifting_coefficient=info["shifting_coefficient"],
                    body_force=scene.body_force[0], dt_factor=info["dt_factor"],
                    wall_layers=sizes["wall_layers"],
                    profile_bins=len(scene.profile.edges) - 1 if scene.profile else None)
    resolved = {k: v for k, v in resolved.items() if k not in info["unused_parameters"]}
    return io.to_dataset(records, snapshots, scene, resolved, derived)


#: what an open scene's sizes add to the case's attributes (sph.scenes.open_flow)
OPEN_SIZES = ("buffer_columns", "buffer_depth_m", "open_capacity", "pressure_drop_applied",
              "pressure_gradient_force", "developed_flow_rate", "durst_entrance_length")
MASS_TOLERANCE = 1e-12  # |rho/rho0 - 1| after the consistent-mass iteration
# rings converge in ~100; strong disorder has no positive solution, and under the
# disordered scheme's wider kernel the fixed point stalls near 1e-4 (12 across, jitter 0.1),
# where the exact masses would differ from the lattice's by up to 40 %
MASS_ITERATIONS = 150


def _consistent_masses(system: System) -> tuple[int, float]:
    """Scale each fluid mass by rho0 / rho until the summation density is rho0 everywhere
    (the multiplicative fixed point m_a <- m_a rho0 / sum_b m_b W_ab; wall masses fixed).
    Where particles cluster so closely that no positive masses achieve it (a random
    layout), the iteration stops after MASS_ITERATIONS with the residual left in the
    density. Returns the iterations used and the largest relative change of a mass."""
    n = system.n_fluid
    original = system.mass[:n].copy()
    for iteration in range(1, MASS_ITERATIONS + 1):
        equations.summation_density(system.particles(), system.pairs(), system.smoothing(),
                                    system.eos())
        ratio = system.rho0 / system.rho[:n]
        if np.abs(ratio - 1).max() < MASS_TOLERANCE:
            break
        system.mass[:n] *= ratio
    return iteration, float(np.abs(system.mass[:n] / original - 1).max())


def _clumping(records: list[dict], spacing: float) -> tuple[float, float]:
    """(the first output time at which the closest two fluid particles are nearer than
    ``spacing`` x dx, NaN if none; the smallest closest-pair spacing over the outputs / dx).

    A clump is not a divergence: the run goes on, and the file and the stability map say
    when it formed. Measured (config/extended.yaml and config/convergence.yaml): the flows
    without open ends keep the closest pair at 0.69 dx or more (relaxed random starts 0.69 dx,
    the vortex 0.71 dx, lattices 0.87-1 dx). Clumps: a random start without relaxation,
    0.01 dx; the pipe at Re 100, 20 across, cubic, 0.05 dx by t = 0.05 s; the same, 10
    across, quintic, from 0.85 dx to 0.37 dx at t = 0.7 s (the pairing instability), where
    its error jumps from 0.2 % to 10 %; a plug inflow at Re 10 and 50, at the inlet corners
    where it meets the no-slip wall, at moments (20 across, channel: 0.13 and 0.42 dx; 10
    across 0.45 dx at Re 10; the pipe at Re 10, 12 across, 0.54 dx)."""
    closest = np.array([r["closest_pair_spacing"] for r in records], dtype=float)
    below = np.flatnonzero(closest < spacing)
    first = float(records[below[0]]["time"]) if below.size else math.nan
    return first, float(closest.min()) if closest.size else math.nan


def _exchange(system: System, scene: scenes.Scene) -> str:
    """Open ends after a step: their state, then particles created and removed
    (sph.open_ends); a problem if the count exceeds the capacity."""
    if scene.open_ends is None:
        return ""
    return scene.open_ends.exchange(system)


def _divergence(system: System, scene: scenes.Scene, p: dict, info: dict) -> str:
    nonfinite, density, speed = system.health()
    if nonfinite:
        return "non-finite value"
    if density > p["density_tolerance"]:
        return f"density deviation {density:.3g} > density_tolerance {p['density_tolerance']:g}"
    if scene.escaped is not None:
        outside = np.flatnonzero(scene.escaped(system.pos[: system.n_fluid]))
        if outside.size:
            where = ", ".join(f"{x:.4g}" for x in system.pos[outside[0]])
            kind = ""
            kinds = scene.open_ends.kind if scene.open_ends is not None else None
            if kinds is not None and len(kinds) > outside[0]:
                kind = f", {('fluid', 'inlet buffer', 'outlet buffer')[kinds[outside[0]]]}"
            return (f"fluid particle crossed a wall ({outside.size} outside; the first at "
                    f"({where}) m{kind})")
    bound = p["speed_bound"] * scene.reference_speed
    if speed > bound:
        return f"speed {speed:.3g} m/s > speed_bound x reference speed = {bound:.3g} m/s"
    return ""


def _snapshot(system: System, scene: scenes.Scene, t: float) -> dict:
    n = system.n_fluid
    snapshot = dict(time=t, position=system.pos[:n].copy(), velocity=system.vel[:n].copy(),
                    density=system.rho[:n].copy(), pressure=system.p[:n].copy())
    if scene.open_ends is not None:
        snapshot["kind"] = scene.open_ends.kind.copy()
    return snapshot
