"""The channel-against-pipe comparison: exact ratios it must find, and a real run of
both scenes through its table, sentence and figures."""
import math

import matplotlib
import numpy as np
import pytest

import sph
from sph import io
from sph.study import channel_pipe

matplotlib.use("Agg")

D, NU, V0 = 1e-3, 1e-6, 1.25e-5


def test_exact_ratios_of_planar_against_round():
    table = channel_pipe.planar_against_round(D, NU, V0).set_index(["forcing", "scene"])
    thesis, same = table.loc[("thesis", "pipe")], table.loc[("v0", "pipe")]
    # same F: pipe centre F R^2/(4 nu) against channel F d^2/(2 nu); means 1/2 and 2/3 of it
    assert thesis.steady_centre_pipe_over_channel == pytest.approx(0.5)
    assert thesis.steady_mean_pipe_over_channel == pytest.approx(0.5 * 0.5 / (2 / 3))
    assert same.steady_centre_pipe_over_channel == pytest.approx(1.0)
    assert same.steady_mean_pipe_over_channel == pytest.approx(0.75)
    # first modes: channel (pi/2)^2 = 2.47, pipe lambda_1^2 = 5.78 in nu t / R^2, so the
    # 99 % start-up time of the pipe is ~0.43 of the channel's (coefficients 32/pi^3, 1.108)
    channel = math.log(100 * 32 / math.pi**3) / (math.pi / 2) ** 2
    pipe = math.log(100 * 1.1081) / 2.4048**2
    assert thesis.startup_time_pipe_over_channel == pytest.approx(pipe / channel, rel=0.02)


def test_startup_time_interpolates_the_first_crossing():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    u = np.array([0.0, 0.5, 0.995, 1.0])
    assert channel_pipe.startup_time(t, u, 1.0) == pytest.approx(1 + 0.49 / 0.495)
    assert math.isnan(channel_pipe.startup_time(t, u * 0.5, 1.0))


@pytest.fixture(scope="module")
def case_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("channel_pipe")
    files = {}
    for scene in ("poiseuille", "pipe"):
        for forcing in ("thesis", "v0"):
            name = f"{scene}_{forcing}"
            ds = sph.run(dict(scene=scene, forcing=forcing, kernel="quintic",
                              particles_across=8, length_ratio=0, t_end=0.6,
                              output_interval=0.02))
            files[name] = io.write_dataset(ds, folder / f"{name}.nc")
    return files


def test_real_runs_reproduce_the_exact_drivings(case_files):
    table = channel_pipe.comparison_table(case_files).set_index("case")
    assert set(table.status) == {"completed"}
    # the thesis's driving halves the pipe's centre-line velocity (within the 8-across error)
    ratio = table.loc["pipe_thesis", "centre_final"] / table.loc["poiseuille_thesis", "centre_final"]
    exact = (table.loc["pipe_thesis", "centre_exact_final"]
             / table.loc["poiseuille_thesis", "centre_exact_final"])
    assert exact == pytest.approx(0.5, rel=0.03)  # centre bins are not exactly on the axis
    assert ratio == pytest.approx(exact, rel=0.02)
    # the SPH start-up times are those of the exact series, within two output intervals
    for case, row in table.iterrows():
        assert abs(row.startup_time - row.startup_time_exact) < 0.04, case
    text = channel_pipe.sentence(table.reset_index(),
                                 channel_pipe.planar_against_round(D, NU, V0))
    assert "0.50 of the planar channel's" in text and "Bessel" in text and "Fourier" in text
    cost = channel_pipe.cost_table(table.reset_index())
    assert len(cost) == 1 and cost.fluid_particles_pipe.iloc[0] > cost.fluid_particles_channel.iloc[0]
    for figure in (channel_pipe.profile_figure(case_files, table.reset_index()),
                   channel_pipe.centreline_figure(case_files, table.reset_index())):
        assert figure.axes
