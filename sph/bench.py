"""Benchmark: a reference case per scene, timed in whole steps.

channel (``poiseuille``): quintic, 80 particles across, a segment one diameter long;
``pipe``: quintic, 20 across, one diameter long (about as many fluid particles).
Times whole kick-drift-kick steps (neighbour upkeep included) after a warm-up
that compiles and fills caches; each figure is the median of ``repeats`` runs.
"""
from __future__ import annotations

import statistics
import time

from .solver import build_system, plan, start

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
              scene: str = "poiseuille") -> dict:
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    label, reference = REFERENCES[scene]
    info = plan(dict(reference, threads=threads))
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
            "fluid_particles": system.n_fluid, "wall_particles": system.n_total - system.n_fluid,
            "pair_interactions_per_step": pairs, "seconds_per_step": seconds,
            "pair_interactions_per_second": pairs / seconds,
            "pair_interactions_per_second_per_thread": pairs / seconds / threads}
