"""sph.study.plotting draws what it says, from real short solver runs."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402

import sph  # noqa: E402
from sph import study  # noqa: E402
from sph.study import plotting  # noqa: E402

SHORT = {"particles_across": 8, "length_ratio": 0, "t_end": 0.05, "output_interval": 0.01}


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def runs():
    completed = {kernel: sph.run(dict(SHORT, kernel=kernel)) for kernel in ("quintic", "cubic")}
    diverged = sph.run(dict(SHORT, kernel="quintic", t_end=0.3, output_interval=0.05,
                            dt_factor=20.0))
    return completed, diverged


def test_velocity_profiles_draws_numeric_and_analytic_per_time(runs):
    ds = runs[0]["quintic"]
    assert ds.sizes["time"] == 5
    fig = plotting.velocity_profiles(ds, count=3)
    assert isinstance(fig, plt.Figure)
    (ax,) = fig.axes
    assert len(ax.lines) == 2 * 3
    markers = [line for line in ax.lines if line.get_linestyle() == "None"]
    assert len(markers) == 3 and all(len(m.get_xdata()) == ds.sizes["y"] for m in markers)
    assert np.allclose(markers[-1].get_ydata(), ds["velocity_profile"].values[-1])


def test_pick_times_includes_the_last_output():
    assert list(plotting.pick_times(np.arange(10), 3)) == [0, 4, 9]
    assert len(plotting.pick_times(np.arange(2), 5)) == 2
    assert len(plotting.pick_times(np.zeros(0), 5)) == 0


def test_particle_snapshots_one_axes_per_snapshot_all_particles(runs):
    ds = runs[0]["quintic"]
    fig = plotting.particle_snapshots(ds)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == ds.sizes["snapshot"] == 2
    for ax in panels:
        fluid = [c for c in ax.collections if isinstance(c, PathCollection)][-1]
        assert len(fluid.get_offsets()) == ds.sizes["particle"]


def test_error_vs_time_one_line_per_metric_and_divergence_marker(runs):
    completed, diverged = runs
    ds = completed["cubic"]
    (ax,) = plotting.error_vs_time(ds).axes
    assert len(ax.lines) == 3
    assert all(len(line.get_xdata()) == ds.sizes["time"] for line in ax.lines)
    (ax,) = plotting.error_vs_time(diverged).axes
    assert diverged.attrs["status"] == "diverged"
    assert len(ax.lines) == 3 + 1  # three metrics and the divergence time


def _tables(runs, tmp_path):
    completed, diverged = runs
    files = {}
    for name, ds in [("kernel=quintic", completed["quintic"]), ("kernel=cubic", completed["cubic"]),
                     ("diverged", diverged)]:
        ds.to_netcdf(tmp_path / f"{name}.nc")
        files[name] = tmp_path / f"{name}.nc"
    return study.aggregate(files, ["kernel"])


def test_error_vs_particles_one_line_per_kernel(runs, tmp_path):
    cases, _ = _tables(runs, tmp_path)
    fig = plotting.error_vs_particles(cases, metric="error_l2_final")
    (ax,) = fig.axes  # one diameter
    assert len(ax.lines) == 2  # quintic, cubic
    points = sum(len(line.get_xdata()) for line in ax.lines)
    assert points == 2  # the diverged quintic case is not on the line ...
    assert len(ax.collections) == 1  # ... but drawn as a cross


def test_error_time_overlay_one_line_per_case(runs, tmp_path):
    _, timeseries = _tables(runs, tmp_path)
    (ax,) = plotting.error_time_overlay(timeseries, metric="error_l2").axes
    assert len(ax.lines) == 3


def test_thesis_vs_ours_three_bars_per_cell(runs, tmp_path):
    cases, _ = _tables(runs, tmp_path)
    from pathlib import Path

    reference = study.load_thesis_reference(
        Path(__file__).resolve().parents[1] / "config" / "thesis_reference.yaml")
    cases = cases.assign(particles=900, diameter=0.002,
                         kernel=["gaussian", "quadratic", "quadratic_x"])
    comparison = study.thesis_comparison(cases, reference)
    assert len(comparison) == 2
    (ax,) = plotting.thesis_vs_ours(comparison).axes
    assert len(ax.patches) == 3 * 2


def test_error_against_particles_draws_one_line_per_scene_and_kernel():
    import pandas as pd

    cases = pd.DataFrame({"scene": ["poiseuille", "poiseuille", "pipe", "pipe"],
                          "kernel": ["quintic"] * 4, "diameter": [1e-3] * 4,
                          "fluid_particles": [100, 400, 300, 2400], "status": ["completed"] * 4,
                          "error_thesis_final": [0.02, 0.005, 0.03, 0.008]})
    fig = plotting.error_vs_particles(cases)
    labels = sorted(line.get_label() for line in fig.axes[0].lines)
    assert labels == ["pipe, quintic", "poiseuille, quintic"]
