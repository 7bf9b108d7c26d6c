"""Figures of one case and of a study. Every function returns a matplotlib
Figure and draws nothing else; the notebooks only call these.

Case figures take a case Dataset (see README, Output); study figures take the
tables written by :mod:`sph.study` (pandas DataFrames).
"""
from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import xarray as xr

METRIC_LABELS = {"error_l2": "relative L2 error", "error_max": "max error / v0",
                 "error_thesis": "thesis error (mean relative, per bin)"}
STATUS_MARKERS = {"completed": "o", "diverged": "x", "failed": "s"}


def _title(ds: xr.Dataset) -> str:
    attrs = ds.attrs
    parts = [str(attrs.get("kernel", "")), f"{attrs.get('fluid_particles', '?')} particles",
             f"D = {float(attrs.get('diameter', np.nan)):g} m"]
    status = attrs.get("status", "")
    if status and status != "completed":
        parts.append(status.upper())
    return ", ".join(p for p in parts if p)


def pick_times(times: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` output times spread evenly, always including the last."""
    if len(times) == 0:
        return np.zeros(0, dtype=int)
    count = max(1, min(count, len(times)))
    return np.unique(np.round(np.linspace(0, len(times) - 1, count)).astype(int))


def velocity_profiles(ds: xr.Dataset, count: int = 5) -> plt.Figure:
    """Velocity profile across the channel, numeric (markers) against the
    analytic start-up solution (lines), at ``count`` output times: 2 lines per time."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    times = ds["time"].values if "time" in ds.coords else np.zeros(0)
    if "velocity_profile" not in ds or len(times) == 0:
        ax.text(0.5, 0.5, "no output (case " + str(ds.attrs.get("status", "?")) + ")",
                ha="center", va="center", transform=ax.transAxes)
        return fig
    y = ds["y"].values / float(ds.attrs.get("diameter", 1.0))
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(pick_times(times, count))))
    for colour, index in zip(colours, pick_times(times, count)):
        label = f"t = {times[index]:.3g} s"
        ax.plot(y, ds["velocity_profile_exact"].values[index], "-", color=colour, lw=1.2)
        ax.plot(y, ds["velocity_profile"].values[index], "o", color=colour, ms=3.5,
                label=label)
    ax.set_xlabel("y / D")
    ax.set_ylabel("u_x [m/s]")
    ax.set_title(_title(ds) + "\nmarkers: SPH, lines: analytic", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def particle_snapshots(ds: xr.Dataset) -> plt.Figure:
    """Particle positions at the first and last output, coloured by u_x, wall
    particles in grey: one axes per snapshot."""
    count = int(ds.sizes.get("snapshot", 0))
    fig, axes = plt.subplots(max(count, 1), 1, figsize=(7.0, 2.2 * max(count, 1) + 0.6),
                             layout="constrained", squeeze=False)
    axes = axes[:, 0]
    if count == 0 or "position_x" not in ds:
        axes[0].text(0.5, 0.5, "no snapshot", ha="center", va="center",
                     transform=axes[0].transAxes)
        return fig
    velocity = ds["velocity_x"].values
    finite = velocity[np.isfinite(velocity)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    for index, ax in enumerate(axes):
        if "wall_position_x" in ds:
            ax.scatter(ds["wall_position_x"].values, ds["wall_position_y"].values, s=2,
                       c="0.6", marker="s", linewidths=0)
        points = ax.scatter(ds["position_x"].values[index], ds["position_y"].values[index],
                            c=velocity[index], s=4, cmap="viridis", vmin=vmin, vmax=vmax,
                            linewidths=0)
        ax.set_aspect("equal")
        ax.set_ylabel("y [m]")
        ax.set_title(f"t = {float(ds['snapshot_time'].values[index]):.3g} s", fontsize=9)
    axes[-1].set_xlabel("x [m]")
    fig.colorbar(points, ax=list(axes), label="u_x [m/s]", shrink=0.9)
    fig.suptitle(_title(ds), fontsize=10)
    return fig


def error_vs_time(ds: xr.Dataset, metrics: Sequence[str] = tuple(METRIC_LABELS)) -> plt.Figure:
    """The error metrics over time, one line per metric present (in percent);
    a diverged case gets a dashed vertical line at the divergence time."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
    for metric in metrics:
        if metric in ds and ds.sizes.get("time", 0):
            ax.plot(ds["time"].values, 100 * ds[metric].values, marker=".", ms=3,
                    label=METRIC_LABELS.get(metric, metric))
    divergence = float(ds.attrs.get("divergence_time", np.nan))
    if np.isfinite(divergence):
        ax.axvline(divergence, color="k", ls="--", lw=0.8, label="diverged")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error [%]")
    ax.set_title(_title(ds), fontsize=10)
    if ax.lines:
        ax.legend(fontsize=8)
    return fig


def _facets(table: pd.DataFrame, by: str):
    values = sorted(table[by].dropna().unique()) if by in table and len(table) else [None]
    fig, axes = plt.subplots(1, len(values), figsize=(4.6 * len(values), 3.8),
                             layout="constrained", squeeze=False, sharey=True)
    for value, ax in zip(values, axes[0]):
        part = table if value is None else table[table[by] == value]
        yield fig, ax, value, part


def error_vs_particles(cases: pd.DataFrame, metric: str = "error_thesis_final",
                       x: str = "fluid_particles", facet: str = "diameter",
                       group: str = "kernel") -> plt.Figure:
    """Error against particle count: one axes per ``facet`` value, one line per
    ``group`` value through its completed cases; diverged/failed cases are
    drawn as separate crosses/squares at their last error (or at the bottom)."""
    fig = None
    for fig, ax, value, part in _facets(cases, facet):
        for name, series in part.groupby(group, sort=True) if group in part else [("", part)]:
            series = series.sort_values(x)
            done = series[series["status"] == "completed"]
            line, = ax.plot(done[x], 100 * done[metric], marker="o", label=str(name))
            bad = series[series["status"] != "completed"]
            if len(bad):
                height = 100 * bad[metric].fillna(0.0)
                ax.scatter(bad[x], height, marker="x", s=60, color=line.get_color(),
                           label=f"{name}: diverged/failed")
        ax.set_xscale("log")
        ax.set_xlabel(x.replace("_", " "))
        ax.set_title(f"{facet} = {value:g}" if isinstance(value, float) else str(value or ""),
                     fontsize=10)
        ax.legend(fontsize=8)
    fig.axes[0].set_ylabel(f"{metric.replace('_', ' ')} [%]")
    return fig


def error_time_overlay(timeseries: pd.DataFrame, metric: str = "error_thesis",
                       facet: str = "diameter") -> plt.Figure:
    """Error over time of every case in a study, one line per case, one axes
    per ``facet`` value (if the long table has that column)."""
    fig = None
    for fig, ax, value, part in _facets(timeseries, facet):
        for case, series in part.groupby("case", sort=True):
            ax.plot(series["time"], 100 * series[metric], lw=1.2, label=str(case))
        ax.set_xlabel("t [s]")
        ax.set_title(f"{facet} = {value:g}" if isinstance(value, float) else "", fontsize=10)
        if ax.lines:
            ax.legend(fontsize=6)
    fig.axes[0].set_ylabel(f"{METRIC_LABELS.get(metric, metric)} [%]")
    return fig


def thesis_vs_ours(comparison: pd.DataFrame) -> plt.Figure:
    """Bars per thesis cell: the thesis's error, ours at the final time and
    ours time-averaged (3 bar groups); cells that diverged are labelled."""
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(comparison) + 2), 4.0),
                           layout="constrained")
    positions = np.arange(len(comparison))
    series = [("thesis", "thesis_error", "0.55"), ("ours, final", "error_thesis_final", "C0"),
              ("ours, time mean", "error_thesis_mean", "C1")]
    width = 0.27
    for offset, (label, column, colour) in zip((-width, 0.0, width), series):
        values = 100 * comparison[column].astype(float).fillna(0.0).to_numpy() \
            if column in comparison else np.zeros(len(comparison))
        ax.bar(positions + offset, values, width, label=label, color=colour)
    for index, row in enumerate(comparison.itertuples()):
        if row.thesis_status == "diverged":
            ax.text(index - width, 0.2, "Diverge", rotation=90, fontsize=7, ha="center")
        if row.status != "completed":
            ax.text(index + width / 2, 0.2, str(row.status), rotation=90, fontsize=7,
                    ha="center", color="C3")
    labels = [f"{r.kernel}\n{r.particles}\nD={r.diameter:g}" for r in comparison.itertuples()]
    ax.set_xticks(positions, labels, fontsize=7)
    ax.set_ylabel("thesis error metric [%]")
    ax.set_title("Thesis Tables 5 and 6 against our runs", fontsize=10)
    ax.legend(fontsize=8)
    return fig
