"""Study tables: per-case summaries of the case files, the study's aggregated
tables (cases.csv, timeseries.csv, study.nc) and the thesis's published results
(Tables 5 and 6) set beside ours.

Everything here is tested in tests/test_study.py.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd
import xarray as xr
import yaml

from sph import params as sph_params
from sph.io import attribute

from . import formatting

#: Case outcomes as they appear in tables and the report.
STATUSES = ("completed", "diverged", "failed")
#: The three error metrics every case file carries over time.
METRICS = ("error_l2", "error_max", "error_thesis")


# --------------------------------------------------------------------------- cases
def failed_case_dataset(params: Mapping[str, Any], error: str, returncode: int,
                        wall_seconds: float = float("nan")) -> xr.Dataset:
    """Minimal case file standing in for a run that failed hard (nonzero exit
    of ``python -m sph run``): no time series, status "failed", the error text
    in ``divergence_reason`` so the aggregation and report can show it."""
    try:  # every parameter, defaults filled in, so the tables show them
        params = sph_params.validate(dict(params))
    except sph_params.ParameterError:
        pass
    attrs = {key: attribute(value) for key, value in params.items() if value is not None}
    attrs.update(status="failed", divergence_reason=error.strip()[-2000:] or "unknown error",
                 divergence_time=float("nan"), divergence_step=-1,
                 wall_seconds=float(wall_seconds), steps=0, returncode=int(returncode),
                 Conventions="CF-1.8", title="SPH case that failed (marker written by the pipeline)")
    empty = np.zeros(0)
    data = {metric: ("time", empty, {"units": "1"}) for metric in METRICS}
    return xr.Dataset(data, coords={"time": ("time", empty, {"units": "s"})}, attrs=attrs)


def load_case(path: str | Path) -> xr.Dataset:
    """Read a case file fully into memory (and close it)."""
    with xr.open_dataset(path) as ds:
        return ds.load()


def _number(value: Any, default: float = float("nan")) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return default


#: series every case records beside the errors (sph.measure)
COMMON_SERIES = ("mean_velocity_x", "max_density_deviation", "closest_pair_spacing")


def _final_and_mean(series: np.ndarray) -> tuple[float, float]:
    finite = series[np.isfinite(series)]
    if series.size == 0 or finite.size == 0:
        return float("nan"), float("nan")
    return float(series[-1]), float(finite.mean())


def scene_series(ds: xr.Dataset) -> list[str]:
    """Time series a scene records beside the common ones (error_decay, flux_ratio, ...)."""
    common = {*METRICS, *COMMON_SERIES}
    return sorted(name for name, var in ds.data_vars.items()
                  if var.dims == ("time",) and name not in common)


def summarize_case(ds: xr.Dataset, case: str, grid_keys: Iterable[str] = ()) -> dict[str, Any]:
    """One row for the case table: grid values first, then the outcome, the
    errors at the last output and averaged over output times, the cost, then
    every sph parameter and derived quantity stored as an attribute."""
    attrs = dict(ds.attrs)
    status = str(attrs.get("status", "failed"))
    row: dict[str, Any] = {"case": case}
    for key in grid_keys:
        row[key] = attrs.get(key)
    times = ds["time"].values if "time" in ds.coords else np.zeros(0)
    row.update(status=status, divergence_reason=str(attrs.get("divergence_reason", "")),
               divergence_time=_number(attrs.get("divergence_time")),
               clumping_time=_number(attrs.get("clumping_time")),
               closest_pair_spacing_min=_number(attrs.get("closest_pair_spacing_min")),
               outputs=int(times.size),
               time_reached=float(times[-1]) if times.size else float("nan"))
    for metric in METRICS:
        values = ds[metric].values.astype(float) if metric in ds else np.zeros(0)
        row[f"{metric}_final"], row[f"{metric}_mean"] = _final_and_mean(values)
    for name in scene_series(ds):  # the scene's own (Taylor-Green decay, pipe flux, ...)
        row[f"{name}_final"], row[f"{name}_mean"] = _final_and_mean(ds[name].values.astype(float))
    row.update(wall_seconds=_number(attrs.get("wall_seconds")),
               steps=int(_number(attrs.get("steps"), 0)),
               fluid_particles=int(_number(attrs.get("fluid_particles"), 0)),
               wall_particles=int(_number(attrs.get("wall_particles"), 0)),
               mean_neighbours=_number(attrs.get("mean_neighbours")))
    for key in ("particles_across", "particles_along", "dx", "h", "support_radius", "dt",
                "c0", "body_force", "reynolds", "segment_length"):
        if key in attrs:
            row[key] = attrs[key]
    for key in sph_params.PARAMETERS:
        if key not in row and key in attrs:
            row[key] = attrs[key]
    for key in ("sph_version", "params_hash"):
        row[key] = str(attrs.get(key, ""))
    return row


def timeseries_rows(ds: xr.Dataset, case: str, grid_keys: Iterable[str] = ()) -> list[dict]:
    """Long-table rows (one per output time) of a case."""
    grid_values = {key: ds.attrs.get(key) for key in grid_keys}
    status = str(ds.attrs.get("status", "failed"))
    rows = []
    times = ds["time"].values if "time" in ds.coords else np.zeros(0)
    for index, time in enumerate(times):
        row = {"case": case, **grid_values, "status": status, "time": float(time)}
        for metric in METRICS:
            row[metric] = float(ds[metric].values[index]) if metric in ds else float("nan")
        for extra in (*COMMON_SERIES, *scene_series(ds)):
            if extra in ds:
                row[extra] = float(ds[extra].values[index])
        rows.append(row)
    return rows


def aggregate(case_files: Mapping[str, str | Path],
              grid_keys: Iterable[str] = ()) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(cases table, long time-series table) of a study from its case files."""
    grid_keys = list(grid_keys)
    summaries, series = [], []
    for case, path in case_files.items():
        ds = load_case(path)
        summaries.append(summarize_case(ds, case, grid_keys))
        series.extend(timeseries_rows(ds, case, grid_keys))
    cases = pd.DataFrame(summaries)
    columns = ["case", *grid_keys, "status", "time", *METRICS]
    timeseries = pd.DataFrame(series) if series else pd.DataFrame(columns=columns)
    return cases, timeseries


_UNITS = {"time": "s", "divergence_time": "s", "time_reached": "s", "wall_seconds": "s",
          "dx": "m", "h": "m", "support_radius": "m", "dt": "s", "c0": "m s-1",
          "body_force": "m s-2", "segment_length": "m", "mean_velocity_x": "m s-1"}


def study_dataset(cases: pd.DataFrame, timeseries: pd.DataFrame,
                  study: str = "") -> xr.Dataset:
    """The study as one netCDF-ready Dataset: case-level variables over ``case``
    and the error time series over (case, time) (NaN where a case has no output)."""
    table = cases.set_index("case")
    data = {}
    for column in table.columns:
        values = table[column]
        if values.dtype == object or pd.api.types.is_string_dtype(values):
            values = values.map(lambda v: "" if v is None or (isinstance(v, float)
                                                             and math.isnan(v)) else str(v))
            data[column] = ("case", values.to_numpy(dtype=str))
        else:
            data[column] = ("case", values.to_numpy())
    ds = xr.Dataset(data, coords={"case": table.index.to_numpy(dtype=str)})
    if len(timeseries):
        times = np.sort(timeseries["time"].unique()).astype(float)
        for metric in METRICS:
            grid = timeseries.pivot_table(index="case", columns="time", values=metric,
                                          aggfunc="first", dropna=False)
            grid = grid.reindex(index=table.index, columns=times)  # all-NaN metrics too
            ds[metric] = (("case", "time"), grid.to_numpy(float))
        ds = ds.assign_coords(time=("time", times))
    for name in ds.variables:
        if name in _UNITS:
            ds[name].attrs["units"] = _UNITS[name]
        elif name.startswith("error_"):
            ds[name].attrs["units"] = "1"
    ds.attrs.update(Conventions="CF-1.8", title=f"SPH study {study}".strip(),
                    source="sph.study.aggregate")
    return ds


# --------------------------------------------------------------------------- thesis
def load_thesis_reference(path: str | Path) -> pd.DataFrame:
    """The thesis's Tables 5 and 6 as a long table: table, diameter, particles,
    neighbours, kernel, thesis_status ("completed" or "diverged"),
    thesis_error (fraction; NaN where the thesis says "Diverge")."""
    spec = yaml.safe_load(Path(path).read_text())
    rows = []
    for table in spec["tables"]:
        for entry in table["rows"]:
            for kernel in spec["kernels"]:
                value = entry[kernel]
                diverged = isinstance(value, str) and value.strip().lower().startswith("diverge")
                rows.append({"table": int(table["table"]), "diameter": float(table["diameter"]),
                             "particles": int(entry["particles"]),
                             "thesis_neighbours": int(entry["neighbours"]), "kernel": kernel,
                             "thesis_status": "diverged" if diverged else "completed",
                             "thesis_error": float("nan") if diverged else float(value) / 100})
    return pd.DataFrame(rows)


def thesis_comparison(cases: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """Case by case, the thesis's number beside ours (metric error_thesis, at
    the final output and averaged over output times). Only cases whose kernel,
    particles and diameter appear in the thesis's tables."""
    needed = {"kernel", "particles", "diameter"}
    if not needed <= set(cases.columns):
        return pd.DataFrame(columns=[*reference.columns, "case", "status"])
    ours = cases.copy()
    ours["particles"] = pd.to_numeric(ours["particles"], errors="coerce")
    ours = ours[ours["particles"].notna()].astype({"particles": int})
    ours["diameter_key"] = pd.to_numeric(ours["diameter"], errors="coerce").round(12)
    ref = reference.copy()
    ref["diameter_key"] = ref["diameter"].round(12)
    merged = ref.merge(ours[["case", "kernel", "particles", "diameter_key", "status",
                             "divergence_reason", "mean_neighbours", "error_thesis_final",
                             "error_thesis_mean", "error_l2_final"]],
                       on=["kernel", "particles", "diameter_key"], how="inner")
    merged = merged.drop(columns="diameter_key")
    merged["difference_final"] = merged["error_thesis_final"] - merged["thesis_error"]
    merged["status_agrees"] = merged["status"] == merged["thesis_status"]
    return merged.sort_values(["table", "particles", "kernel"]).reset_index(drop=True)


def _cell(status: str, error: float) -> str:
    if status == "diverged":
        return "Diverge"
    if status == "failed":
        return "failed"
    return formatting.percent(error, missing="-")


def thesis_tables(comparison: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The thesis's Tables 5 and 6 rebuilt: one text table per diameter, a row
    per particle count (with the thesis's and our neighbour counts), and per
    kernel the thesis's value, ours at the final time and ours time-averaged."""
    tables = {}
    for (number, diameter), part in comparison.groupby(["table", "diameter"], sort=True):
        rows = []
        for particles, by_particles in part.groupby("particles", sort=True):
            first = by_particles.iloc[0]
            row = {"particles": int(particles),
                   "neighbours (thesis)": int(first["thesis_neighbours"]),
                   "neighbours (ours)": formatting.significant(by_particles["mean_neighbours"].mean())}
            for _, entry in by_particles.sort_values("kernel").iterrows():
                kernel = entry["kernel"]
                row[f"{kernel}: thesis"] = _cell(entry["thesis_status"], entry["thesis_error"])
                row[f"{kernel}: ours (final)"] = _cell(entry["status"], entry["error_thesis_final"])
                row[f"{kernel}: ours (time mean)"] = _cell(entry["status"],
                                                           entry["error_thesis_mean"])
            rows.append(row)
        title = f"Table {number} (D = {diameter:g} m)"
        tables[title] = pd.DataFrame(rows).set_index("particles")
    return tables


# --------------------------------------------------------------------------- outputs
def write_study(case_files: Mapping[str, str | Path], grid_keys: Iterable[str], study: str,
                outputs: Mapping[str, str | Path],
                thesis_reference: str | Path | None = None) -> None:
    """Aggregate a study and write its tables: ``outputs`` maps cases_csv,
    timeseries_csv, study_nc, thesis_csv to paths (thesis_csv gets an empty
    table when no reference is given or no case matches the thesis)."""
    cases, timeseries = aggregate(case_files, grid_keys)
    cases.insert(0, "study", study)
    for key in ("cases_csv", "timeseries_csv", "study_nc", "thesis_csv"):
        Path(outputs[key]).parent.mkdir(parents=True, exist_ok=True)
    cases.to_csv(outputs["cases_csv"], index=False)
    timeseries.to_csv(outputs["timeseries_csv"], index=False)
    study_dataset(cases.drop(columns="study"), timeseries, study).to_netcdf(outputs["study_nc"])
    if thesis_reference:
        comparison = thesis_comparison(cases, load_thesis_reference(thesis_reference))
    else:
        comparison = pd.DataFrame(columns=["table", "diameter", "particles", "kernel"])
    comparison.to_csv(outputs["thesis_csv"], index=False)
