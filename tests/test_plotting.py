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
                            dt_factor=20.0, viscous_integrator="explicit"))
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
    assert ax.get_yscale() == "log"  # errors span decades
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
    assert (ax.get_xscale(), ax.get_yscale()) == ("log", "log")


def test_error_vs_particles_draws_a_case_without_error_at_the_bottom():
    import pandas as pd

    cases = pd.DataFrame({"kernel": ["quintic"] * 3, "diameter": [1e-3] * 3,
                          "fluid_particles": [100, 400, 1600],
                          "status": ["completed", "completed", "failed"],
                          "error_thesis_final": [2e-5, 5e-6, float("nan")]})
    (ax,) = plotting.error_vs_particles(cases).axes
    (cross,) = ax.collections
    assert list(cross.get_offsets()[:, 0]) == [1600]
    assert cross.get_offset_transform() != ax.transData  # y in axes units, x in data
    low, high = ax.get_ylim()
    assert low < 100 * 5e-6 and high > 100 * 2e-5 and low > 0


def test_error_figures_of_a_study_whose_only_case_failed_stay_drawable():
    import pandas as pd

    failed = pd.DataFrame({"kernel": ["quintic"], "diameter": [1e-3], "fluid_particles": [0],
                           "status": ["failed"], "error_thesis_final": [float("nan")]})
    fig = plotting.error_vs_particles(failed)
    fig.canvas.draw()  # a log axis without positive data would raise here
    assert fig.axes[0].get_yscale() == "linear"


def test_error_against_particles_of_a_study_without_the_metric_stays_drawable():
    """The landing page's figure of a study whose scene has no thesis metric (the vortex:
    error_thesis is NaN for every case) and one of whose kernels diverged at every
    resolution (the extended run of 454ee8d): the completed line has no drawn point, so
    neither axis may turn logarithmic (matplotlib raised on drawing, and the report
    stopped)."""
    import pandas as pd

    cases = pd.DataFrame({"kernel": ["quintic"] * 3 + ["wendland"] * 3,
                          "diameter": [0.1] * 6, "fluid_particles": [256, 625, 2500] * 2,
                          "status": ["completed"] * 3 + ["diverged"] * 3,
                          "error_thesis_final": [float("nan")] * 6})
    fig = plotting.error_vs_particles(cases)
    fig.canvas.draw()
    assert fig.axes[0].get_xscale() == fig.axes[0].get_yscale() == "linear"


def test_error_time_overlay_one_line_per_case(runs, tmp_path):
    _, timeseries = _tables(runs, tmp_path)
    (ax,) = plotting.error_time_overlay(timeseries, metric="error_l2").axes
    assert len(ax.lines) == 3
    assert ax.get_yscale() == "log"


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


def test_thesis_bars_are_on_a_log_axis_that_shows_our_smallest_and_its_largest():
    import pandas as pd

    comparison = pd.DataFrame({"kernel": ["gaussian", "quadratic", "gaussian"],
                               "particles": [900, 900, 6400], "diameter": [1e-3] * 3,
                               "thesis_error": [0.1426, 0.10, float("nan")],
                               "thesis_status": ["completed", "completed", "diverged"],
                               "error_thesis_final": [2e-5, 1e-3, 3e-5],
                               "error_thesis_mean": [8e-4, 1.4e-3, 1e-4],
                               "status": ["completed"] * 3})
    (ax,) = plotting.thesis_vs_ours(comparison).axes
    assert ax.get_yscale() == "log"
    low, high = ax.get_ylim()
    assert low < 100 * 2e-5 and high > 100 * 0.1426  # 0.002 % and 14.26 % both on the axis
    heights = sorted(p.get_height() for p in ax.patches if p.get_height() > 0)
    assert heights[0] == pytest.approx(100 * 2e-5) and heights[-1] == pytest.approx(14.26)
    assert [t.get_text() for t in ax.texts] == ["Diverge"]


def test_error_against_particles_draws_one_line_per_scene_and_kernel():
    import pandas as pd

    cases = pd.DataFrame({"scene": ["poiseuille", "poiseuille", "pipe", "pipe"],
                          "kernel": ["quintic"] * 4, "diameter": [1e-3] * 4,
                          "fluid_particles": [100, 400, 300, 2400], "status": ["completed"] * 4,
                          "error_thesis_final": [0.02, 0.005, 0.03, 0.008]})
    fig = plotting.error_vs_particles(cases)
    labels = sorted(line.get_label() for line in fig.axes[0].lines)
    assert labels == ["pipe, quintic", "poiseuille, quintic"]


def test_scene_quantities_of_a_pulsatile_case_draw_flux_centre_line_and_wall_stress():
    ds = sph.run(dict(SHORT, womersley=10.0, pulse_mean=0.0, t_end=0.02, output_interval=0.002))
    fig = plotting.scene_quantities(ds)
    assert [ax.get_ylabel().split(" [")[0] for ax in fig.axes] == [
        "volume flux", "centre-line velocity", "wall shear stress / rho"]
    for ax in fig.axes:  # exact line and SPH markers, one point per output
        assert [len(line.get_xdata()) for line in ax.lines] == [10, 10]
    assert plotting.scene_quantities(sph.run(SHORT)) is None  # the steady channel has none
