"""Benchmark: a reference case per scene, timed in whole steps.

channel (``poiseuille``): quintic, 80 particles across, a segment one diameter long;
``pipe``: quintic, 20 across, one diameter long (about as many fluid particles).
Times whole kick-drift-kick steps of the explicit integrator (neighbour upkeep included)
after a warm-up that compiles and fills caches; each figure is the median of ``repeats``
runs. ``peer`` (``python -m sph bench --peer``) times whole runs beside PySPH's stock
example instead; ``time_to_error`` (``--time-to-error``) whole runs of issue #19's cases
with the explicit viscous step and with the default (auto).
"""
from __future__ import annotations

import statistics
import time

REFERENCES = {
    "poiseuille": ("quintic, 80 across, segment of one diameter",
                   dict(kernel="quintic", particles_across=80, length_ratio=1, t_end=0.6)),
    "pipe": ("quintic, 20 across, pipe segment of one diameter",
             dict(scene="pipe", kernel="quintic", particles_across=20, length_ratio=1, t_end=0.5)),
    "couette": ("quintic, 80 across, segment of one diameter",
                dict(scene="couette", kernel="quintic", particles_across=80, length_ratio=1,
                     t_end=0.5)),
    "taylor_green": ("quintic, 100 x 100, Re 100",
                     dict(scene="taylor_green", kernel="quintic", particles_across=100,
                          v0=1e-4, diameter=1e-1, t_end=1000.0, output_interval=10.0)),
}


def benchmark(threads: int = 1, repeats: int = 5, steps: int = 200,
              scene: str = "poiseuille", shift_integrator: str = "euler") -> dict:
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    from .solver import build_system, plan, start

    label, reference = REFERENCES[scene]
    # the force pass's rate: the explicit step is one pass (rkl2 adds its stages)
    shift = (dict(shifting="none") if shift_integrator == "none"
             else dict(shift_integrator=shift_integrator))
    info = plan(dict(reference, threads=threads, viscous_integrator="explicit", **shift))
    system, _ = build_system(info)
    start(system)
    pairs = system.interactions()
    dt = info["dt"]
    for _ in range(20):  # warm-up
        system.step(dt)
    per_step = []
    for _ in range(repeats):
        began = time.perf_counter()
        for _ in range(steps):
            system.step(dt)
        per_step.append((time.perf_counter() - began) / steps)
    seconds = statistics.median(per_step)
    return {"case": f"{scene}: {label}", "threads": threads,
            "shift_integrator": shift_integrator if info["shifting_on"] else "none (no shift)",
            "fluid_particles": system.n_fluid, "wall_particles": system.n_total - system.n_fluid,
            "pair_interactions_per_step": pairs, "seconds_per_step": seconds,
            "pair_interactions_per_second": pairs / seconds,
            "pair_interactions_per_second_per_thread": pairs / seconds / threads}


#: PySPH 1.0b2's stock examples/poiseuille.py (transport velocity formulation, quintic,
#: h = dx, channel 0.4 D long, Re 0.0125) to nu t/d^2 = 2, one thread, on the 2-core
#: development machine: (particles across, seconds, error) as measured for issue #19
PEER = "PySPH 1.0b2 examples/poiseuille.py, one thread"
PEER_FIGURES = ((30, 9.3, 0.0083), (60, 80.0, 0.0066))


def peer(threads: int = 1, integrator: str = "auto", repeats: int = 3) -> list[dict]:
    """Our channel at PySPH's resolutions and segment (0.4 D long: as many particles),
    quintic at its defaults, from rest to nu t/d^2 = 2 (d = D/2: t = 0.5 s at D = 1 mm,
    nu = 1e-6), whole runs (build, start, steps, outputs every 0.05 s) after a short
    warm-up run that compiles; the median wall time of ``repeats`` runs and the relative
    L2 error at the end."""
    import numba

    from .solver import run

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    rows = []
    for across, peer_seconds, peer_error in PEER_FIGURES:
        case = dict(kernel="quintic", particles_across=across, length_ratio=0.4, t_end=0.5,
                    output_interval=0.05, threads=threads, viscous_integrator=integrator)
        run(dict(case, t_end=0.05))  # warm-up: numba compiles (or loads) its loops
        times, ds = [], None
        for _ in range(repeats):
            began = time.perf_counter()
            ds = run(case)
            times.append(time.perf_counter() - began)
        seconds = statistics.median(times)
        error = float(ds.error_l2.values[-1])
        rows.append({"particles_across": across, "fluid_particles": int(ds.attrs["fluid_particles"]),
                     "integrator": ds.attrs["viscous_integrator_applied"],
                     "steps": int(ds.attrs["steps"]), "seconds": seconds, "error_l2": error,
                     "peer_seconds": peer_seconds, "peer_error_l2": peer_error,
                     "speedup": peer_seconds / seconds, "error_ratio": error / peer_error})
    return rows


#: whole runs where the explicit viscous limit binds: (label, case)
TIME_TO_ERROR = (
    ("channel, quintic, 80 across, shortest segment, to nu t/D^2 = 0.5",
     dict(kernel="quintic", particles_across=80, length_ratio=0, t_end=0.5,
          output_interval=0.05)),
    ("pipe, quintic, 40 across, shortest segment, to nu t/R^2 = 2",
     dict(scene="pipe", kernel="quintic", particles_across=40, length_ratio=0, t_end=0.5,
          output_interval=0.05)),
)


def time_to_error(threads: int = 1, repeats: int = 3):
    """Yield, per TIME_TO_ERROR case, the median wall time of ``repeats`` whole runs (after
    a short warm-up run each) and the final error_l2 with viscous_integrator explicit and
    auto, the two alternating so that a change of machine load hits both."""
    import numba

    from .solver import run

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    for label, case in TIME_TO_ERROR:
        times = {"explicit": [], "auto": []}
        result = {}
        for integrator in times:
            run(dict(case, t_end=case["output_interval"], threads=threads,
                     viscous_integrator=integrator))
        for _ in range(repeats):
            for integrator in times:
                began = time.perf_counter()
                ds = run(dict(case, threads=threads, viscous_integrator=integrator))
                times[integrator].append(time.perf_counter() - began)
                result[integrator] = ds
        row = {"case": label}
        for integrator, ds in result.items():
            row[integrator] = {"seconds": statistics.median(times[integrator]),
                               "steps": int(ds.attrs["steps"]),
                               "applied": ds.attrs["viscous_integrator_applied"],
                               "error_l2": float(ds.error_l2.values[-1])}
        yield row
