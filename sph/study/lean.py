"""Numbers of the lean-scene page: the thesis's 3-diameter segment against the
shortest periodic one, the thesis's fixed smoothing length against h
proportional to the spacing (its scale effect), and what the planar,
isothermal, two-snapshot scene saves.

Pure functions on the case tables of the ``analysis: lean`` studies (and one
case file); nothing here runs the solver.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from .analysis import _numeric, cost_per_step


def length_comparison(cases: pd.DataFrame, error: str = "error_l2_final",
                      keys: Sequence[str] = ("kernel", "particles_across")) -> pd.DataFrame:
    """Pairs the longest and the shortest periodic segment of each (kernel,
    resolution), within one study, scene and diameter where the table has
    those columns: both errors, their relative difference, the cost ratio and
    the particle (segment length) ratio."""
    table = cases.copy()
    table["segment_length"] = _numeric(table["segment_length"])
    keys = [k for k in ("study", "scene") if k in table and k not in keys] + list(keys) + \
        (["diameter"] if "diameter" in table and "diameter" not in keys else [])
    rows = []
    for key, group in table.groupby(list(keys), sort=False):
        if len(group) < 2:
            continue
        long, short = group.loc[group["segment_length"].idxmax()], \
            group.loc[group["segment_length"].idxmin()]
        e_long, e_short = float(long[error]), float(short[error])
        rows.append({**dict(zip(keys, key if isinstance(key, tuple) else (key,))),
                     "status_long": long["status"], "status_short": short["status"],
                     "error_long": e_long, "error_short": e_short,
                     "error_relative_difference": abs(e_short - e_long) / e_long,
                     "length_ratio": float(long["segment_length"] / short["segment_length"]),
                     "particle_ratio": float(long["fluid_particles"]) / float(short["fluid_particles"]),
                     "seconds_long": float(long["wall_seconds"]),
                     "seconds_short": float(short["wall_seconds"]),
                     "cost_ratio": float(long["wall_seconds"]) / float(short["wall_seconds"])})
    return pd.DataFrame(rows)


def smoothing_label(cases: pd.DataFrame, fixed_h: float) -> pd.Series:
    """"fixed h" where the case's h equals ``fixed_h`` (relative 1e-6), else
    "h proportional to dx"."""
    h = _numeric(cases["h"])
    return pd.Series(np.where(np.isclose(h, fixed_h, rtol=1e-6), "fixed h",
                              "h proportional to dx"), index=cases.index, name="smoothing")


def requested_particles(cases: pd.DataFrame) -> pd.Series:
    """The particle count the case asked for: the ``particles=`` value of its
    name (the lattice may realise a slightly different count, e.g. 901 for
    900), else the stored ``particles``."""
    named = cases["case"].astype(str).str.extract(r"particles=(\d+)")[0]
    return _numeric(named).fillna(_numeric(cases["particles"])).astype(int)


def scale_effect(cases: pd.DataFrame, fixed_h: float, error: str = "error_thesis_final",
                 small: float = 1e-3, large: float = 2e-3) -> pd.DataFrame:
    """The thesis's scale effect per (smoothing, kernel, particles): error at
    the small diameter over the error at the large one (> 1: the smaller
    channel is less accurate; NaN where either run diverged, see the status
    columns), with h/dx of both; per scene too where the table has one."""
    table = cases.reset_index(drop=True).copy()
    if "scene" not in table:
        table["scene"] = ""
    table["smoothing"] = smoothing_label(table, fixed_h)
    table["h_over_dx_actual"] = _numeric(table["h"]) / _numeric(table["dx"])
    table["requested"] = requested_particles(table)
    rows = []
    for (smoothing, scene, kernel, particles), group in table.groupby(
            ["smoothing", "scene", "kernel", "requested"], sort=False):
        d = _numeric(group["diameter"])
        s, l = group[np.isclose(d, small, rtol=1e-6, atol=0)], \
            group[np.isclose(d, large, rtol=1e-6, atol=0)]
        if not len(s) or not len(l):
            continue
        s, l = s.iloc[0], l.iloc[0]
        both = s["status"] == "completed" and l["status"] == "completed"
        rows.append(dict(smoothing=smoothing, scene=scene, kernel=kernel, particles=int(particles),
                         status_small_d=s["status"], status_large_d=l["status"],
                         error_small_d=float(s[error]), error_large_d=float(l[error]),
                         ratio=float(s[error]) / float(l[error]) if both else math.nan,
                         h_over_dx_small_d=float(s["h_over_dx_actual"]),
                         h_over_dx_large_d=float(l["h_over_dx_actual"]),
                         seconds_small_d=float(s["wall_seconds"]),
                         seconds_large_d=float(l["wall_seconds"])))
    return pd.DataFrame(rows)


def snapshot_savings(case_file: str | Path) -> dict[str, float]:
    """Measured netCDF size of a case file (particle snapshots at the first and
    last output only) against the estimated size with a snapshot at every
    output time: the per-snapshot bytes (particle variables, uncompressed
    in-memory size) times the number of outputs."""
    import xarray as xr

    path = Path(case_file)
    with xr.open_dataset(path) as ds:
        snapshots = int(ds.sizes.get("snapshot", 0))
        per_snapshot = sum(int(v.nbytes) for v in ds.data_vars.values()
                           if "snapshot" in v.dims) / max(snapshots, 1)
        outputs = int(ds.sizes.get("time", 0))
    size = path.stat().st_size
    all_times = size + per_snapshot * max(outputs - snapshots, 0)
    return dict(file_bytes=float(size), snapshot_bytes=per_snapshot, snapshots=snapshots,
                outputs=outputs, all_times_bytes=float(all_times),
                saving_factor=all_times / size)


def three_d_estimate(cases: pd.DataFrame) -> pd.DataFrame:
    """Cost of the same case in 3D (a square duct of the same spacing would be
    needed for a 3D channel; here the planar case extruded over one diameter):
    particles x particles_across, neighbours x the ratio of a sphere's to a
    disc's lattice count within the support radius, so cost per step x both."""
    rows = []
    for _, case in cases[cases["status"] == "completed"].iterrows():
        ratio = float(case["support_radius"]) / float(case["dx"])
        n2 = float(case["mean_neighbours"])
        n3 = n2 * 4.0 / 3.0 * ratio  # (4/3 pi r^3) / (pi r^2), r in spacings
        particle_factor = float(case["particles_across"])
        rows.append(dict(case=case["case"], kernel=case["kernel"],
                         particles_across=int(case["particles_across"]),
                         neighbours_2d=n2, neighbours_3d=n3,
                         particle_factor=particle_factor,
                         cost_factor=particle_factor * n3 / n2,
                         seconds_2d=float(case["wall_seconds"]),
                         seconds_3d_estimate=float(case["wall_seconds"]) * particle_factor * n3 / n2))
    return pd.DataFrame(rows)


def energy_equation_estimate(cases: pd.DataFrame) -> dict[str, float]:
    """Estimated extra cost of an energy equation (isothermal flow leaves it
    out). Its rate du_i/dt = sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2)/2 v_ij.grad W_ij
    + viscous heating needs, per pair, the v_ij.grad W_ij and the viscous
    factor the momentum loop already computes: fused into that loop it adds
    one accumulation (~2 multiply-adds beside the ~30 flops of a pair of the
    momentum loop; estimate 5-10 %); as a separate pass, one more of the
    per-step pair loops (density summation, wall extrapolation, momentum),
    about a third of the step. Plus one state array per particle and its
    time integration. Returns both estimates in seconds for the cases given."""
    table = cost_per_step(cases)
    seconds = float(_numeric(table["wall_seconds"]).sum())
    return dict(seconds=seconds, fused_fraction=0.075, separate_pass_fraction=1 / 3,
                fused_seconds=seconds * 0.075, separate_pass_seconds=seconds / 3)
