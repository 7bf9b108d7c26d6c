"""Analysis of the speed/accuracy, stability and lean-scene studies.

Pure functions on the per-study case tables that ``sph.study.aggregate``
writes (``results/{study}/tables/cases.csv``: one row per case with
``status``, ``error_l2_final``, ``wall_seconds``, ``steps``,
``fluid_particles``, ``pair_interactions_per_step``, every sph parameter ...),
plus the plain-language summary sentences the notebooks
``notebooks/{tradeoff,extremes,lean}.ipynb`` and the landing page show (their
figures and the landing-page section: :mod:`sph.analysis_pages`).

Nothing here runs the solver; every number in a sentence comes from the table
handed in (no hard-coded results).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

#: Error targets of the recommendation table (relative L2 error, as fractions).
TARGETS = (0.05, 0.01, 1e-3, 1e-4)
#: A completed run with final relative L2 error below this is "accurate".
ACCURATE = 0.01
#: Classification labels, from good to bad (the order of the map's colours).
CLASSES = ("accurate", "inaccurate", "diverged")
CLASS_COLOURS = {"accurate": "#4daf4a", "inaccurate": "#ffbf00", "diverged": "#e41a1c"}
KERNELS = ("gaussian", "quadratic", "cubic", "quintic", "wendland")
#: The default of each swept axis of the extremes study (the centre of the sweep).
AXIS_DEFAULTS = {"dt_factor": 1.0, "h_over_dx": None, "sound_speed_factor": 10.0,
                 "reynolds": 0.0125, "particles_across": 20, "layout": "lattice"}


def _numeric(series: pd.Series) -> pd.Series:
    return pd.to_numeric(series, errors="coerce")


def percent(value: float, digits: int = 2) -> str:
    """``0.0035 -> '0.35 %'`` with a sensible number of significant digits."""
    if value is None or not np.isfinite(value):
        return "n/a"
    return f"{100 * value:.{digits}g} %"


# --------------------------------------------------------------------------- cost / accuracy
def usable(cases: pd.DataFrame, error: str = "error_l2_final",
           cost: str = "wall_seconds") -> pd.DataFrame:
    """Completed cases with a finite, positive error and cost."""
    table = cases.copy()
    ok = (table["status"] == "completed") & np.isfinite(_numeric(table[error])) & \
        np.isfinite(_numeric(table[cost])) & (_numeric(table[error]) > 0)
    return table[ok]


def pareto_front(cases: pd.DataFrame, cost: str = "wall_seconds",
                 error: str = "error_l2_final") -> pd.Series:
    """Boolean Series (index of ``cases``): True where no other usable case is
    at least as cheap *and* at least as accurate while strictly better in one
    of the two. Unusable (diverged, NaN) cases are never on the front."""
    front = pd.Series(False, index=cases.index)
    table = usable(cases, error, cost)
    costs, errors = _numeric(table[cost]).to_numpy(), _numeric(table[error]).to_numpy()
    for i, index in enumerate(table.index):
        dominated = (costs <= costs[i]) & (errors <= errors[i]) & \
            ((costs < costs[i]) | (errors < errors[i]))
        front[index] = not dominated.any()
    return front


def loglog_fit(x: Sequence[float], y: Sequence[float]) -> dict[str, float]:
    """Least-squares fit of log y = intercept + slope log x: slope, intercept,
    standard error of the slope, r^2 and the number of points."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    lx, ly = np.log(x[keep]), np.log(y[keep])
    n = int(keep.sum())
    if n < 2 or np.ptp(lx) == 0:
        return dict(slope=math.nan, intercept=math.nan, slope_stderr=math.nan, r2=math.nan,
                    points=n)
    slope, intercept = np.polyfit(lx, ly, 1)
    residual = ly - (intercept + slope * lx)
    ss_res, ss_tot = float((residual ** 2).sum()), float(((ly - ly.mean()) ** 2).sum())
    stderr = math.sqrt(ss_res / (n - 2) / ((lx - lx.mean()) ** 2).sum()) if n > 2 else math.nan
    return dict(slope=float(slope), intercept=float(intercept), slope_stderr=stderr,
                r2=1 - ss_res / ss_tot if ss_tot > 0 else 1.0, points=n)


def convergence_orders(cases: pd.DataFrame, resolution: str = "particles_across",
                       error: str = "error_l2_final", by: str = "kernel") -> pd.DataFrame:
    """Observed order of convergence per kernel: minus the least-squares slope
    of log(error) against log(resolution) over the kernel's usable cases."""
    rows = []
    table = usable(cases, error)
    for key, group in table.groupby(by, sort=False):
        fit = loglog_fit(_numeric(group[resolution]), _numeric(group[error]))
        rows.append({by: key, "order": -fit["slope"], "order_stderr": fit["slope_stderr"],
                     "r2": fit["r2"], "points": fit["points"],
                     "error_constant": math.exp(fit["intercept"])
                     if np.isfinite(fit["intercept"]) else math.nan,
                     "resolutions": ", ".join(str(int(v)) for v in
                                              sorted(_numeric(group[resolution])))})
    return pd.DataFrame(rows)


def cost_per_step(cases: pd.DataFrame) -> pd.DataFrame:
    """Cases with ``seconds_per_step`` and ``pairs_per_second`` added."""
    table = cases[cases["status"] == "completed"].copy()
    steps = _numeric(table["steps"]).replace(0, np.nan)
    table["seconds_per_step"] = _numeric(table["wall_seconds"]) / steps
    if "pair_interactions_per_step" in table:
        pairs = _numeric(table["pair_interactions_per_step"])
    else:  # the study's case table keeps the mean neighbour count instead
        pairs = _numeric(table["fluid_particles"]) * _numeric(table["mean_neighbours"])
    table["pairs_per_second"] = pairs / table["seconds_per_step"]
    return table


def cost_scaling(cases: pd.DataFrame, x: str = "fluid_particles",
                 y: str = "seconds_per_step") -> dict[str, float]:
    """Log-log slope of the cost per step against the particle count (1 = linear)."""
    table = cost_per_step(cases)
    return loglog_fit(_numeric(table[x]), _numeric(table[y]))


def cost_model(cases: pd.DataFrame) -> dict[str, float]:
    """Least-squares fit of wall = t0 + steps (a + b N) over the completed cases
    (N = fluid particles): t0 the start-up (loading the compiled kernels,
    building the scene), a the fixed cost of a step (Python dispatch of the
    per-step loops), b the cost per particle-step; ``crossover_particles`` =
    a / b is where the linear part takes over; ``pairs_per_second`` =
    mean neighbours / b; ``r2`` of the fit."""
    table = cost_per_step(cases)
    wall = _numeric(table["wall_seconds"]).to_numpy()
    steps = _numeric(table["steps"]).to_numpy()
    n = _numeric(table["fluid_particles"]).to_numpy()
    keep = np.isfinite(wall) & np.isfinite(steps) & np.isfinite(n)
    if keep.sum() < 4:
        return dict(t0=math.nan, a=math.nan, b=math.nan, crossover_particles=math.nan,
                    pairs_per_second=math.nan, r2=math.nan, points=int(keep.sum()))
    design = np.c_[np.ones(keep.sum()), steps[keep], steps[keep] * n[keep]]
    (t0, a, b), *_ = np.linalg.lstsq(design, wall[keep], rcond=None)
    residual = wall[keep] - design @ np.array([t0, a, b])
    r2 = 1 - float((residual ** 2).sum()) / float(((wall[keep] - wall[keep].mean()) ** 2).sum())
    neighbours = float(_numeric(table["mean_neighbours"]).mean()) if "mean_neighbours" in table \
        else math.nan
    return dict(t0=float(t0), a=float(a), b=float(b), crossover_particles=float(a / b),
                pairs_per_second=neighbours / float(b), r2=r2, points=int(keep.sum()))


def recommendation(cases: pd.DataFrame, targets: Iterable[float] = TARGETS,
                   cost: str = "wall_seconds", error: str = "error_l2_final",
                   settings: Sequence[str] = ("kernel", "particles_across")) -> pd.DataFrame:
    """For each target error, the cheapest usable case whose error is at or
    below it: target, setting, its error and cost; "not reached" when none."""
    table = usable(cases, error, cost)
    rows = []
    for target in targets:
        hits = table[_numeric(table[error]) <= target]
        row: dict = {"target": target, "target_text": percent(target, 3)}
        if len(hits):
            best = hits.loc[_numeric(hits[cost]).idxmin()]
            row.update({key: best[key] for key in settings if key in best})
            row.update(case=best["case"], error=float(best[error]), cost=float(best[cost]),
                       reached=True, setting=", ".join(f"{k} {best[k]}" for k in settings
                                                       if k in best))
        else:
            row.update({key: None for key in settings}, case=None, error=math.nan,
                       cost=math.nan, reached=False, setting="not reached")
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- stability
def classify(cases: pd.DataFrame, error: str = "error_l2_final",
             threshold: float = ACCURATE) -> pd.Series:
    """"accurate" (completed, error < threshold), "inaccurate" (completed, larger
    or non-finite error) or "diverged" (diverged or failed)."""
    errors = _numeric(cases[error])
    completed = cases["status"] == "completed"
    labels = np.where(~completed, "diverged",
                      np.where(errors < threshold, "accurate", "inaccurate"))
    return pd.Series(labels, index=cases.index, name="class")


def axis_value_text(value) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{value:g}"
    return str(value)


def stability_table(studies: Mapping[str, pd.DataFrame], axes: Mapping[str, str],
                    error: str = "error_l2_final", threshold: float = ACCURATE) -> pd.DataFrame:
    """One row per extremes case from several one-axis studies.

    ``studies``: study name -> its case table; ``axes``: study name -> the
    column that study sweeps (e.g. ``dt_factor``; ``reynolds`` for a sweep of
    v0). Columns: study, axis, value, value_text, kernel, class, error, status,
    divergence_reason, divergence_time, t_end, wall_seconds, case."""
    rows = []
    for name, cases in studies.items():
        axis = axes[name]
        classes = classify(cases, error, threshold)
        for index, case in cases.iterrows():
            value = case[axis]
            rows.append(dict(study=name, axis=axis, value=value,
                             value_text=axis_value_text(value), kernel=case["kernel"],
                             **{"class": classes[index]}, error=_numeric(pd.Series([case[error]]))[0],
                             status=case["status"],
                             divergence_reason=case.get("divergence_reason", ""),
                             divergence_time=case.get("divergence_time", math.nan),
                             t_end=case.get("t_end", math.nan),
                             wall_seconds=case.get("wall_seconds", math.nan),
                             case=case["case"]))
    table = pd.DataFrame(rows)
    if len(table):
        table["divergence_reason"] = ["" if pd.isna(v) else str(v)
                                      for v in table["divergence_reason"]]
    return table


def _sort_values(values: Iterable) -> list:
    values = list(dict.fromkeys(values))
    try:
        return sorted(values, key=float)
    except (TypeError, ValueError):
        return values


def stable_ranges(table: pd.DataFrame, wanted: str = "accurate") -> pd.DataFrame:
    """Per kernel and axis: the swept values classified ``wanted`` (and the
    not-diverged ones), the contiguous range around the default and the
    values outside it. Works on the output of :func:`stability_table`."""
    rows = []
    for (kernel, axis), group in table.groupby(["kernel", "axis"], sort=False):
        values = _sort_values(group["value"])
        by_value = {v: group[group["value"] == v]["class"].iloc[0] for v in values}
        good = [v for v in values if by_value[v] == wanted]
        stable = [v for v in values if by_value[v] != "diverged"]
        rows.append(dict(kernel=kernel, axis=axis,
                         swept=", ".join(axis_value_text(v) for v in values),
                         accurate=", ".join(axis_value_text(v) for v in good) or "none",
                         stable=", ".join(axis_value_text(v) for v in stable) or "none",
                         diverged=", ".join(axis_value_text(v) for v in values
                                            if by_value[v] == "diverged") or "none",
                         accurate_range=_range_text(values, good),
                         stable_range=_range_text(values, stable)))
    return pd.DataFrame(rows)


def _range_text(values: list, subset: list) -> str:
    if not subset:
        return "none"
    if len(subset) == len(values):
        return "all swept"
    try:
        return f"{axis_value_text(min(subset, key=float))} to {axis_value_text(max(subset, key=float))}" \
            if len(subset) > 1 else axis_value_text(subset[0])
    except (TypeError, ValueError):
        return ", ".join(map(axis_value_text, subset))


def stability_counts(table: pd.DataFrame) -> pd.DataFrame:
    """Kernel x class count table."""
    counts = table.groupby(["kernel", "class"]).size().unstack(fill_value=0)
    return counts.reindex(columns=list(CLASSES), fill_value=0)


# --------------------------------------------------------------------------- lean scenes
def length_comparison(cases: pd.DataFrame, error: str = "error_l2_final",
                      keys: Sequence[str] = ("kernel", "particles_across")) -> pd.DataFrame:
    """Pairs the longest and the shortest periodic segment of each (kernel,
    resolution): both errors, their relative difference, the cost ratio and the
    particle (segment length) ratio."""
    table = cases.copy()
    table["segment_length"] = _numeric(table["segment_length"])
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
    columns), with h/dx of both."""
    table = cases.reset_index(drop=True).copy()
    table["smoothing"] = smoothing_label(table, fixed_h)
    table["h_over_dx_actual"] = _numeric(table["h"]) / _numeric(table["dx"])
    table["requested"] = requested_particles(table)
    rows = []
    for (smoothing, kernel, particles), group in table.groupby(
            ["smoothing", "kernel", "requested"], sort=False):
        d = _numeric(group["diameter"])
        s, l = group[np.isclose(d, small, rtol=1e-6, atol=0)], \
            group[np.isclose(d, large, rtol=1e-6, atol=0)]
        if not len(s) or not len(l):
            continue
        s, l = s.iloc[0], l.iloc[0]
        both = s["status"] == "completed" and l["status"] == "completed"
        rows.append(dict(smoothing=smoothing, kernel=kernel, particles=int(particles),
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


# --------------------------------------------------------------------------- sentences
def tradeoff_sentence(cases: pd.DataFrame, error: str = "error_l2_final") -> str:
    """Plain-language conclusion of the speed/accuracy study from its numbers."""
    table = usable(cases, error)
    if not len(table):
        return "No case of the trade-off study completed, so there is no trade-off to report."
    front = table[pareto_front(table, error=error)]
    kernels = front["kernel"].value_counts()
    best = table.loc[_numeric(table[error]).idxmin()]
    rec = recommendation(cases, targets=(0.01,), error=error).iloc[0]
    text = (f"The Pareto front (no case both cheaper and more accurate) holds {len(front)} of "
            f"{len(table)} completed cases, {kernels.iloc[0]} of them with the "
            f"{kernels.index[0]} kernel; the most accurate case, {best['kernel']} at "
            f"{int(best['particles_across'])} particles across, reaches "
            f"{percent(float(best[error]))} in {float(best['wall_seconds']):.2g} s")
    if rec["reached"]:
        text += (f", while 1 % is reached most cheaply by {rec['setting']} in "
                 f"{rec['cost']:.2g} s.")
    else:
        text += ", and no case reaches 1 %."
    return text


def orders_sentence(orders: pd.DataFrame) -> str:
    if not len(orders):
        return "No kernel had two completed resolutions to fit an order of convergence."
    lo, hi = orders.loc[orders["order"].idxmin()], orders.loc[orders["order"].idxmax()]
    return (f"The observed orders of convergence (least-squares slopes) range from "
            f"{lo['order']:.2f} ({lo['kernel']}) to {hi['order']:.2f} ({hi['kernel']}).")


def stability_sentence(table: pd.DataFrame) -> str:
    """Plain-language summary of the stability map from its numbers."""
    if not len(table):
        return "The stability study has no cases."
    counts = table["class"].value_counts()
    diverged = table[table["class"] == "diverged"]
    parts = [f"Of {len(table)} runs, {counts.get('accurate', 0)} are accurate (< "
             f"{percent(ACCURATE, 2)}), {counts.get('inaccurate', 0)} inaccurate and "
             f"{counts.get('diverged', 0)} diverged"]
    if len(diverged):
        by_axis = diverged.groupby("axis")["value_text"].apply(
            lambda v: ", ".join(_sort_values(v)))
        parts.append("; divergence comes from " + "; ".join(
            f"{axis} = {values}" for axis, values in by_axis.items()))
    return "".join(parts) + "."


def lean_sentence(lengths: pd.DataFrame, snapshots: Mapping[str, float] | None = None) -> str:
    if not len(lengths):
        return "The lean study has no segment-length pairs."
    diff = float(lengths["error_relative_difference"].max())
    cost = float(np.median(lengths["cost_ratio"]))
    particles = float(np.median(lengths["particle_ratio"]))
    finest = lengths.loc[_numeric(lengths["particle_ratio"]).idxmax()]
    text = (f"The shortest periodic segment reproduces the 3-diameter segment's error to within "
            f"{100 * diff:.2g} % (relative) while running {cost:.2g} times faster "
            f"(median; it has {particles:.2g} times fewer particles; "
            f"{float(finest['cost_ratio']):.2g} times for {float(finest['particle_ratio']):.2g} "
            f"times fewer at the finest resolution, where the fixed cost of a step matters least)")
    if snapshots:
        text += (f", and keeping particle snapshots at 2 of {snapshots['outputs']} output times "
                 f"makes a case file {snapshots['saving_factor']:.2g} times smaller")
    return text + "."


def scale_sentence(effect: pd.DataFrame) -> str:
    if not len(effect):
        return "The fixed-h comparison has no diameter pairs."
    med = effect.groupby("smoothing")["ratio"].median()
    fixed, prop = med.get("fixed h", math.nan), med.get("h proportional to dx", math.nan)
    lost = effect[(effect["status_small_d"] != "completed") | (effect["status_large_d"] != "completed")]
    verdict = ("so the thesis's larger errors at the smaller diameter come from holding h fixed"
               if fixed > 1.2 and abs(prop - 1) < abs(fixed - 1) else
               "so holding h fixed does not explain a scale effect on its own")
    text = (f"Error at D = 1 mm over error at D = 2 mm (median over kernels and particle counts): "
            f"{fixed:.3g} with the thesis's fixed h, {prop:.3g} with h proportional to the "
            f"spacing, {verdict}")
    if len(lost):
        text += ("; " + ", ".join(f"{r.kernel} {r.particles} ({r.smoothing})" for r in lost.itertuples())
                 + f" diverged at one diameter and {'is' if len(lost) == 1 else 'are'} left out of the median")
    return text + "."


# --------------------------------------------------------------------------- pipeline wiring
def extremes_studies(studies: Mapping[str, Mapping]) -> list[str]:
    """The config's one-axis stability studies (named ``extremes_*``)."""
    return [name for name in studies if name.startswith("extremes_")]


def extremes_axes(studies: Mapping[str, Mapping]) -> dict[str, str]:
    """Study -> the column it sweeps (the grid key beside kernel; v0 shown as
    the Reynolds number, which the case table carries)."""
    axes = {}
    for name in extremes_studies(studies):
        keys = [k for k in studies[name]["grid"] if k != "kernel"]
        axes[name] = {"v0": "reynolds"}.get(keys[0], keys[0]) if keys else "kernel"
    return axes


def lean_inputs(studies: Mapping[str, Mapping], cases: Mapping[str, Mapping[str, Mapping]],
                results: str = "results") -> dict[str, str]:
    """Files the lean page reads: the case tables of lean_length, lean_fixed_h
    and thesis (those configured) and one 3-diameter case file of
    lean_length for the snapshot-size measurement."""
    if "lean_length" not in studies:
        return {}
    names = list(cases["lean_length"])
    long = [n for n in names if cases["lean_length"][n].get("length_ratio") == 3] or names
    files = {"lean_length_csv": f"{results}/lean_length/tables/cases.csv",
             "snapshot_case": f"{results}/lean_length/cases/{long[0]}.nc"}
    for name in ("lean_fixed_h", "thesis"):
        if name in studies:
            files[f"{name}_csv"] = f"{results}/{name}/tables/cases.csv"
    return files
