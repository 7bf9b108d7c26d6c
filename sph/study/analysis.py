"""Numbers of the speed/accuracy (``analysis: tradeoff``) and stability
(``analysis: stability``) pages.

Pure functions on the per-study case tables that :func:`sph.study.aggregate`
writes (``results/{study}/tables/cases.csv``: one row per case with ``study``,
``status``, ``error_l2_final``, ``wall_seconds``, ``steps``,
``fluid_particles``, every sph parameter (``scene`` among them) ...).
Several studies feed one page, so a table may hold several scenes: errors of
different scenes are never compared with each other (the Pareto front, the
orders of convergence and the recommendation are per scene).

The lean page's numbers: :mod:`sph.study.lean`; the sentences:
:mod:`sph.study.sentences`; figures and pages: :mod:`sph.study.pages`.
Nothing here runs the solver.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import formatting

#: Error targets of the recommendation table (relative L2 error, as fractions).
TARGETS = (0.05, 0.01, 1e-3, 1e-4)
#: A completed run with final relative L2 error below this is "accurate".
ACCURATE = 0.01
#: Classification labels, from good to bad (the order of the map's colours).
CLASSES = ("accurate", "inaccurate", "clumped", "diverged")
CLASS_COLOURS = {"accurate": "#4daf4a", "inaccurate": "#ffbf00", "clumped": "#984ea3",
                 "diverged": "#e41a1c"}
KERNELS = ("gaussian", "quadratic", "cubic", "quintic", "wendland")
#: The default of each swept axis of the extremes study (the centre of the sweep).
AXIS_DEFAULTS = {"dt_factor": 1.0, "h_over_dx": None, "sound_speed_factor": 10.0,
                 "reynolds": 0.0125, "particles_across": 20, "layout": "lattice"}


def _numeric(series: pd.Series) -> pd.Series:
    return pd.to_numeric(series, errors="coerce")


def scene_groups(table: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """(scene, its rows) per scene of the table, sorted; one group named ""
    when the table has no ``scene`` column (or it is empty)."""
    if "scene" not in table or not len(table) or table["scene"].isna().all():
        return [("", table)]
    return [(str(scene), part) for scene, part in table.groupby("scene", sort=True)]


def _group_keys(table: pd.DataFrame, *keys: str) -> list[str]:
    """``keys``, with ``scene`` in front when the table has that column."""
    return (["scene"] if "scene" in table and "scene" not in keys else []) + list(keys)


def percent(value: float, digits: int = 2) -> str:
    """``0.0035 -> '0.35 %'``, ``digits`` significant digits (sph.study.formatting)."""
    return formatting.percent(value, digits)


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
    of the same scene at least as cheap *and* at least as accurate while
    strictly better in one of the two. Unusable (diverged, NaN) cases are
    never on the front."""
    front = pd.Series(False, index=cases.index)
    for _, table in scene_groups(usable(cases, error, cost)):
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
    """Observed order of convergence per kernel (and scene, where the table has
    one): minus the least-squares slope of log(error) against log(resolution)
    over the kernel's usable cases."""
    rows = []
    table = usable(cases, error)
    keys = _group_keys(table, by)
    for key, group in table.groupby(keys, sort=False):
        fit = loglog_fit(_numeric(group[resolution]), _numeric(group[error]))
        rows.append({**dict(zip(keys, key)), "order": -fit["slope"], "order_stderr": fit["slope_stderr"],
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
    """For each target error (and scene, where the table has one), the
    cheapest usable case whose error is at or below it: target, setting, its
    error and cost; "not reached" when none."""
    rows = []
    for scene, table in scene_groups(usable(cases, error, cost)):
        rows += _recommend(table, targets, cost, error, settings,
                           {"scene": scene} if "scene" in cases else {})
    if not rows and "scene" in cases:  # no usable case at all: every target not reached
        rows = _recommend(cases.iloc[:0], targets, cost, error, settings, {"scene": ""})
    return pd.DataFrame(rows)


def _recommend(table: pd.DataFrame, targets: Iterable[float], cost: str, error: str,
               settings: Sequence[str], scene: dict) -> list[dict]:
    rows = []
    for target in targets:
        hits = table[_numeric(table[error]) <= target]
        row: dict = {**scene, "target": target, "target_text": percent(target, 3)}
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
    return rows


# --------------------------------------------------------------------------- stability
def classify(cases: pd.DataFrame, error: str = "error_l2_final",
             threshold: float = ACCURATE) -> pd.Series:
    """"accurate" (completed, error < threshold), "inaccurate" (completed, larger
    or non-finite error), "clumped" (completed, but particles clumped: the
    case's clumping_time, sph.solver, whatever its error) or "diverged"
    (diverged or failed)."""
    errors = _numeric(cases[error])
    completed = cases["status"] == "completed"
    clumped = _numeric(cases["clumping_time"]).notna() if "clumping_time" in cases else False
    labels = np.where(~completed, "diverged",
                      np.where(clumped, "clumped",
                               np.where(errors < threshold, "accurate", "inaccurate")))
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
    v0). Columns: study, scene ("" where the table has none), axis, value,
    value_text, kernel, class, error, status, divergence_reason,
    divergence_time, t_end, wall_seconds, case."""
    rows = []
    for name, cases in studies.items():
        axis = axes[name]
        classes = classify(cases, error, threshold)
        for index, case in cases.iterrows():
            value = case[axis]
            scene = case.get("scene", "")
            rows.append(dict(study=name, scene="" if pd.isna(scene) else str(scene),
                             axis=axis + _start_label(case, axis), value=value,
                             value_text=axis_value_text(value), kernel=case["kernel"],
                             **{"class": classes[index]}, error=_numeric(pd.Series([case[error]]))[0],
                             status=case["status"],
                             divergence_reason=case.get("divergence_reason", ""),
                             divergence_time=case.get("divergence_time", math.nan),
                             clumping_time=case.get("clumping_time", math.nan),
                             t_end=case.get("t_end", math.nan),
                             wall_seconds=case.get("wall_seconds", math.nan),
                             case=case["case"]))
    table = pd.DataFrame(rows)
    if len(table):
        table["divergence_reason"] = ["" if pd.isna(v) else str(v)
                                      for v in table["divergence_reason"]]
    return table


def _start_label(case, axis: str) -> str:
    """", from random" or ", jitter 0.2" where a study sweeps another axis from a
    disordered start, so that its map row is not merged with the lattice's."""
    layout, jitter = case.get("layout", "lattice"), case.get("jitter", 0.0)
    if axis not in ("layout", "jitter") and isinstance(layout, str) and layout != "lattice":
        return f", from {layout}"
    if axis not in ("layout", "jitter") and pd.notna(jitter) and float(jitter) > 0:
        return f", jitter {float(jitter):g}"
    return ""


def _sort_values(values: Iterable) -> list:
    values = list(dict.fromkeys(values))
    try:
        return sorted(values, key=float)
    except (TypeError, ValueError):
        return values


def stable_ranges(table: pd.DataFrame, wanted: str = "accurate") -> pd.DataFrame:
    """Per scene, kernel and axis: the swept values classified ``wanted`` (and
    the stable ones: neither diverged nor clumped), the contiguous range around
    the default and the values outside it. Works on the output of
    :func:`stability_table`."""
    rows = []
    table = table if "scene" in table else table.assign(scene="")
    for (scene, kernel, axis), group in table.groupby(_group_keys(table, "kernel", "axis"),
                                                      sort=False):
        values = _sort_values(group["value"])
        by_value = {v: group[group["value"] == v]["class"].iloc[0] for v in values}
        good = [v for v in values if by_value[v] == wanted]
        stable = [v for v in values if by_value[v] not in ("diverged", "clumped")]
        rows.append(dict(scene=scene, kernel=kernel, axis=axis,
                         swept=", ".join(axis_value_text(v) for v in values),
                         accurate=", ".join(axis_value_text(v) for v in good) or "none",
                         stable=", ".join(axis_value_text(v) for v in stable) or "none",
                         diverged=", ".join(axis_value_text(v) for v in values
                                            if by_value[v] == "diverged") or "none",
                         clumped=", ".join(axis_value_text(v) for v in values
                                           if by_value[v] == "clumped") or "none",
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
    """Kernel x class count table (rows per scene and kernel when the table
    holds more than one scene)."""
    several = "scene" in table and table["scene"].nunique() > 1
    rows = ["scene", "kernel"] if several else ["kernel"]
    counts = table.groupby([*rows, "class"]).size().unstack(fill_value=0)
    return counts.reindex(columns=list(CLASSES), fill_value=0)
