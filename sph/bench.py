"""Benchmark: the reference case (quintic, 80 particles across, a segment one diameter long).

Times whole kick-drift-kick steps (neighbour upkeep included) after a warm-up
that compiles and fills caches; each figure is the median of ``repeats`` runs.
"""
from __future__ import annotations

import statistics
import time

from .solver import build_system, plan

REFERENCE = dict(kernel="quintic", particles_across=80, length_ratio=1, t_end=0.6)


def benchmark(threads: int = 1, repeats: int = 5, steps: int = 200) -> dict:
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    info = plan(dict(REFERENCE, threads=threads))
    system, _ = build_system(info)
    system.update_neighbours()
    system.compute_forces()
    pairs = system.interactions()
    dt = info["dt"]
    for _ in range(20):  # warm-up
        system.step(dt)
    per_step = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            system.step(dt)
        per_step.append((time.perf_counter() - start) / steps)
    seconds = statistics.median(per_step)
    return {"case": "quintic, 80 across, segment of one diameter", "threads": threads,
            "fluid_particles": system.n_fluid, "wall_particles": system.n_total - system.n_fluid,
            "pair_interactions_per_step": pairs, "seconds_per_step": seconds,
            "pair_interactions_per_second": pairs / seconds,
            "pair_interactions_per_second_per_thread": pairs / seconds / threads}
