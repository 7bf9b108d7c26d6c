"""Figures of one case and of a study. Every function returns a matplotlib
Figure and draws nothing else; the notebooks only call these.

Case figures take a case Dataset (README, "Output"); study figures take the
tables written by :mod:`sph.study.tables` (pandas DataFrames).
"""
from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import xarray as xr

METRIC_LABELS = {"error_l2": "relative L2 error", "error_max": "max error / reference speed",
                 "error_thesis": "thesis error (mean relative, per bin)"}
STATUS_MARKERS = {"completed": "o", "diverged": "x", "failed": "s"}


def _title(ds: xr.Dataset) -> str:
    attrs = ds.attrs
    parts = [str(attrs.get("scene", "")), str(attrs.get("kernel", "")),
             f"{attrs.get('fluid_particles', '?')} particles",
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


def profile_coordinate(ds: xr.Dataset) -> str:
    """The coordinate the velocity profile is binned over: y (planar) or r (pipe)."""
    if "velocity_profile" in ds:
        return ds["velocity_profile"].dims[-1]
    return str(ds.attrs.get("profile_coordinate", "")) or "y"


def _message(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)


def velocity_profiles(ds: xr.Dataset, count: int = 5) -> plt.Figure:
    """Velocity profile along the scene's profile coordinate (y across the channel, r
    from the pipe axis), numeric (markers) against the exact solution (lines), at
    ``count`` output times: 2 lines per time."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    times = ds["time"].values if "time" in ds.coords else np.zeros(0)
    if "velocity_profile" not in ds or len(times) == 0:
        _message(ax, "no profile (case " + str(ds.attrs.get("status", "?")) + ")"
                 if "velocity_profile" in ds or not ds.sizes.get("time", 0)
                 else "this scene has no velocity profile")
        return fig
    name = profile_coordinate(ds)
    coordinate = ds[name].values / float(ds.attrs.get("diameter", 1.0))
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(pick_times(times, count))))
    for colour, index in zip(colours, pick_times(times, count)):
        label = f"t = {times[index]:.3g} s"
        ax.plot(coordinate, ds["velocity_profile_exact"].values[index], "-", color=colour,
                lw=1.2)
        ax.plot(coordinate, ds["velocity_profile"].values[index], "o", color=colour, ms=3.5,
                label=label)
    ax.set_xlabel(f"{name} / D")
    ax.set_ylabel("u_x [m/s]")
    ax.set_title(_title(ds) + "\nmarkers: SPH, lines: exact", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def particle_snapshots(ds: xr.Dataset) -> plt.Figure:
    """Particle positions at the first and last output, coloured by u_x, wall particles
    in grey: one row per snapshot; a 3D case shows a cross-section (y, z) and a side view
    (x, y of the particles within half a spacing of z = 0)."""
    count = int(ds.sizes.get("snapshot", 0))
    three = "position_z" in ds
    columns = 2 if three else 1
    fig, axes = plt.subplots(max(count, 1), columns,
                             figsize=(7.0 if not three else 9.0, 2.2 * max(count, 1) + 0.6
                                      if not three else 3.4 * max(count, 1) + 0.6),
                             layout="constrained", squeeze=False)
    if count == 0 or "position_x" not in ds:
        _message(axes[0, 0], "no snapshot")
        return fig
    velocity = ds["velocity_x"].values
    finite = velocity[np.isfinite(velocity)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    style = dict(cmap="viridis", vmin=vmin, vmax=vmax, linewidths=0)
    wall = {c: ds[f"wall_position_{c}"].values for c in "xyz" if f"wall_position_{c}" in ds}
    for index in range(count):
        x, y = ds["position_x"].values[index], ds["position_y"].values[index]
        title = f"t = {float(ds['snapshot_time'].values[index]):.3g} s"
        if three:
            z = ds["position_z"].values[index]
            section, side = axes[index]
            first_layer = x < np.nanmin(x) + float(ds.attrs.get("dx", np.inf))
            if wall:
                layer = wall["x"] < np.nanmin(wall["x"]) + float(ds.attrs.get("dx", np.inf))
                section.scatter(wall["y"][layer], wall["z"][layer], s=3, c="0.6", marker="s",
                                linewidths=0)
            points = section.scatter(y[first_layer], z[first_layer], c=velocity[index][first_layer],
                                     s=8, **style)
            section.set(aspect="equal", xlabel="y [m]", ylabel="z [m]",
                        title=f"cross-section, {title}")
            slab = np.abs(z) < 0.5 * float(ds.attrs.get("dx", np.inf))
            if wall:
                near = np.abs(wall["z"]) < 0.5 * float(ds.attrs.get("dx", np.inf))
                side.scatter(wall["x"][near], wall["y"][near], s=3, c="0.6", marker="s",
                             linewidths=0)
            side.scatter(x[slab], y[slab], c=velocity[index][slab], s=8, **style)
            side.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title=f"side view, {title}")
        else:
            ax = axes[index, 0]
            if wall:
                ax.scatter(wall["x"], wall["y"], s=2, c="0.6", marker="s", linewidths=0)
            points = ax.scatter(x, y, c=velocity[index], s=4, **style)
            ax.set(aspect="equal", ylabel="y [m]", title=title)
            if index == count - 1:
                ax.set_xlabel("x [m]")
    fig.colorbar(points, ax=list(axes.ravel()), label="u_x [m/s]", shrink=0.9)
    fig.suptitle(_title(ds), fontsize=10)
    return fig


def scene_quantities(ds: xr.Dataset) -> plt.Figure | None:
    """The scene's own quantities over time against their exact values: the volume flux
    of the pipe, the kinetic energy decay of the Taylor-Green vortex, the flux, centre-line
    velocity and wall shear stress of a pulsatile case (None otherwise)."""
    pairs = [("flux_ratio", "flux_ratio_exact", "volume flux / steady flux"),
             ("flux", "flux_exact", "volume flux"),
             ("centreline_velocity", "centreline_velocity_exact", "centre-line velocity [m/s]"),
             ("wall_shear_stress", "wall_shear_stress_exact", "wall shear stress / rho [m2/s2]")]
    if "kinetic_energy_ratio" in ds:
        from sph.analytic import taylor_green

        exact = taylor_green.kinetic_energy_ratio(ds["time"].values,
                                                  float(ds.attrs["segment_length"]),
                                                  float(ds.attrs["viscosity"]))
        ds = ds.assign(kinetic_energy_ratio_exact=("time", np.asarray(exact)))
        pairs.append(("kinetic_energy_ratio", "kinetic_energy_ratio_exact",
                      "kinetic energy / initial"))
    present = [p for p in pairs if p[0] in ds]
    if not present or not ds.sizes.get("time", 0):
        return None
    fig, axes = plt.subplots(1, len(present), figsize=(6.4 * len(present), 3.8),
                             layout="constrained", squeeze=False)
    for ax, (name, exact, label) in zip(axes[0], present):
        ax.plot(ds["time"].values, ds[exact].values, "-", color="k", lw=1.2, label="exact")
        ax.plot(ds["time"].values, ds[name].values, "o", ms=3.5, label="SPH")
        ax.set(xlabel="t [s]", ylabel=label, title=_title(ds))
        ax.title.set_fontsize(10)
        ax.legend(fontsize=8)
    return fig


def error_vs_time(ds: xr.Dataset, metrics: Sequence[str] | None = None) -> plt.Figure:
    """The error metrics over time, one line per metric present with finite values (percent,
    log axis); a diverged case gets a dashed vertical line at the divergence time."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
    if metrics is None:  # the three common errors and the scene's own (error_decay, ...)
        metrics = list(METRIC_LABELS) + sorted(
            name for name in ds.data_vars if name.startswith("error_") and name not in METRIC_LABELS)
    for metric in metrics:
        if metric in ds and ds.sizes.get("time", 0) and np.isfinite(ds[metric].values).any():
            ax.plot(ds["time"].values, 100 * ds[metric].values, marker=".", ms=3,
                    label=METRIC_LABELS.get(metric, metric))
    divergence = float(ds.attrs.get("divergence_time", np.nan))
    if np.isfinite(divergence):
        ax.axvline(divergence, color="k", ls="--", lw=0.8, label="diverged")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error [%]")
    _log_errors(ax)
    ax.set_title(_title(ds), fontsize=10)
    if ax.lines:
        ax.legend(fontsize=8)
    return fig


def _log_errors(ax) -> None:
    """Errors span decades (0.002 % beside 14 %): a log axis, with a grid to read them
    off. Zero and NaN values are left out of the line, not drawn at the axis' edge. An
    axes without a positive error (a study whose only case failed) stays linear."""
    if not _has_positive(ax, "y"):
        return
    ax.set_yscale("log", nonpositive="mask")
    ax.grid(True, which="major", alpha=0.3)
    ax.grid(True, which="minor", axis="y", alpha=0.1)


def _has_positive(ax, axis: str) -> bool:
    """Whether a drawn point of a line, or a data-placed marker, of ``ax`` has a finite
    positive ``axis`` value (a line's point with a NaN coordinate is not drawn and sets no
    limit: a log axis over those alone has no range, and matplotlib raises on drawing)."""
    column = 0 if axis == "x" else 1
    points = [np.asarray(line.get_xydata(), float) for line in ax.lines
              if line.get_transform() == ax.transData and len(line.get_xdata())]
    values = [xy[np.isfinite(xy).all(axis=1), column] for xy in points]
    values += [np.asarray(c.get_offsets(), float)[:, column] for c in ax.collections
               if c.get_offset_transform() == ax.transData and len(c.get_offsets())]
    return any(((v > 0) & np.isfinite(v)).any() for v in values)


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
    """Error against particle count (log-log): one axes per ``facet`` value, one line
    per ``group`` value through its completed cases; diverged/failed cases are drawn as
    separate crosses at their last error, or at the bottom of the axes without one."""
    fig = None
    cases = _by_scene(cases, group)
    for fig, ax, value, part in _facets(cases, facet):
        for name, series in part.groupby(group, sort=True) if group in part else [("", part)]:
            series = series.sort_values(x)
            done = series[series["status"] == "completed"]
            line, = ax.plot(done[x], 100 * done[metric], marker="o", label=str(name))
            bad = series[series["status"] != "completed"]
            error = pd.to_numeric(bad[metric], errors="coerce") if len(bad) else bad
            with_error = bad[np.isfinite(error) & (error > 0)] if len(bad) else bad
            without = bad.drop(with_error.index) if len(bad) else bad
            style = dict(marker="x", s=60, color=line.get_color(), label=f"{name}: diverged/failed")
            if len(with_error):
                ax.scatter(with_error[x], 100 * with_error[metric], **style)
                style.pop("label")
            if len(without):  # x in data, y in axes units: at the bottom whatever the range
                ax.scatter(without[x], np.full(len(without), 0.03), clip_on=False,
                           transform=ax.get_xaxis_transform(), **style)
        if _has_positive(ax, "x"):
            ax.set_xscale("log")
        _log_errors(ax)
        ax.set_xlabel(x.replace("_", " "))
        ax.set_title(f"{facet} = {value:g}" if isinstance(value, float) else str(value or ""),
                     fontsize=10)
        ax.legend(fontsize=8)
    fig.axes[0].set_ylabel(f"{metric.replace('_', ' ')} [%]")
    return fig


def _by_scene(table: pd.DataFrame, group: str) -> pd.DataFrame:
    """With several scenes in one table, lines are per scene and ``group`` value, so
    errors of different scenes are never joined into one line."""
    if "scene" not in table or table["scene"].nunique() < 2 or group not in table:
        return table
    table = table.copy()
    table[group] = table["scene"].astype(str) + ", " + table[group].astype(str)
    return table


def error_time_overlay(timeseries: pd.DataFrame, metric: str = "error_thesis",
                       facet: str = "diameter") -> plt.Figure:
    """Error over time (log axis) of every case in a study, one line per case, one axes
    per ``facet`` value (if the long table has that column)."""
    fig = None
    for fig, ax, value, part in _facets(timeseries, facet):
        for case, series in part.groupby("case", sort=True):
            ax.plot(series["time"], 100 * series[metric], lw=1.2, label=str(case))
        ax.set_xlabel("t [s]")
        _log_errors(ax)
        ax.set_title(f"{facet} = {value:g}" if isinstance(value, float) else "", fontsize=10)
        if ax.lines:
            ax.legend(fontsize=6)
    fig.axes[0].set_ylabel(f"{METRIC_LABELS.get(metric, metric)} [%]")
    return fig


def thesis_vs_ours(comparison: pd.DataFrame) -> plt.Figure:
    """Bars per thesis cell: the thesis's error, ours at the final time and ours
    time-averaged (3 bar groups), on a log axis so that our 0.002 % and the thesis's
    14 % are both readable; cells that diverged (or have no value) are labelled."""
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(comparison) + 2), 4.0),
                           layout="constrained")
    positions = np.arange(len(comparison))
    series = [("thesis", "thesis_error", "0.55"), ("ours, final", "error_thesis_final", "C0"),
              ("ours, time mean", "error_thesis_mean", "C1")]
    width = 0.27
    drawn = []
    for offset, (label, column, colour) in zip((-width, 0.0, width), series):
        values = 100 * pd.to_numeric(comparison[column], errors="coerce").to_numpy(float) \
            if column in comparison else np.full(len(comparison), np.nan)
        shown = np.where(np.isfinite(values) & (values > 0), values, np.nan)
        ax.bar(positions + offset, np.nan_to_num(shown, nan=0.0), width, label=label,
               color=colour)
        drawn.append(shown)
    finite = np.concatenate(drawn)
    finite = finite[np.isfinite(finite)]
    if finite.size:  # bars start at the axis' bottom: half a decade below the smallest
        ax.set_yscale("log")
        ax.set_ylim(finite.min() / 3, finite.max() * 3)
    ax.grid(True, which="major", axis="y", alpha=0.3)
    at_bottom = ax.get_xaxis_transform()  # x in data, y in axes units
    for index, row in enumerate(comparison.itertuples()):
        if row.thesis_status == "diverged":
            ax.text(index - width, 0.02, "Diverge", rotation=90, fontsize=7, ha="center",
                    va="bottom", transform=at_bottom)
        if row.status != "completed":
            ax.text(index + width / 2, 0.02, str(row.status), rotation=90, fontsize=7,
                    ha="center", va="bottom", color="C3", transform=at_bottom)
    labels = [f"{r.kernel}\n{r.particles}\nD={r.diameter:g}" for r in comparison.itertuples()]
    ax.set_xticks(positions, labels, fontsize=7)
    ax.set_ylabel("thesis error metric [%] (log)")
    ax.set_title("Thesis Tables 5 and 6 against our runs", fontsize=10)
    fig.legend(loc="outside upper center", ncols=3, fontsize=8, frameon=False)  # off the bars
    return fig
