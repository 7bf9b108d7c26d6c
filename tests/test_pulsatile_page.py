"""The pulsatile page (sph.study.pulsatile): the convergence and resolution arithmetic on a
synthetic table, the quasi-steady model against the exact periodic flow, and the page's
table, sentence, figures and landing section from two short real runs."""
import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

import sph  # noqa: E402
from sph import io  # noqa: E402
from sph.study import pulsatile  # noqa: E402


def synthetic(order=2.0, constant=0.04):
    """error_l2 = C (delta / dx)^-order exactly, channel and pipe, alpha 4, 10, 20."""
    rows = []
    for scene, across in (("poiseuille", (20, 40)), ("pipe", (10, 20))):
        for alpha in (4.0, 10.0, 20.0):
            for n in across:
                layer = float(pulsatile.stokes_layer_per_dx(alpha, n))
                rows.append(dict(case=f"{scene}_{alpha}_{n}", scene=scene, kernel="quintic",
                                 womersley=alpha, particles_across=n, status="completed",
                                 delta_per_dx=layer, error_l2=constant * layer**-order,
                                 wall_seconds=n**3 / 1e3 * alpha))
    return pd.DataFrame(rows)


def test_stokes_layer_per_spacing():
    # delta = sqrt(2) L / alpha, dx = 2 L / n
    assert pulsatile.stokes_layer_per_dx(20.0, 40) == pytest.approx(math.sqrt(2))
    assert pulsatile.stokes_layer_per_dx(4.0, 20) == pytest.approx(20 / (4 * math.sqrt(2)))


def test_orders_and_layer_resolution_recover_the_power_law():
    table = synthetic(order=2.0, constant=0.04)
    orders = pulsatile.orders(table)
    np.testing.assert_allclose(orders.order, 2.0)
    need = pulsatile.layer_resolution(table)
    assert set(need.error_target) == set(pulsatile.TARGETS) and len(need) == 12
    for row in need.itertuples():  # 0.04 (delta/dx)^-2 = target
        assert row.delta_per_dx == pytest.approx(math.sqrt(0.04 / row.error_target))
        assert row.particles_across == pytest.approx(
            math.sqrt(2) * row.womersley * row.delta_per_dx)
        runs = table[(table.scene == row.scene) & (table.womersley == row.womersley)]
        inside = runs.particles_across.min() <= row.particles_across <= runs.particles_across.max()
        assert row.extrapolated == (not inside)
    assert need.extrapolated.any() and not need.extrapolated.all()


def test_cheapest_picks_the_fastest_case_within_each_target():
    table = synthetic()
    best = pulsatile.cheapest(table)
    row = best[(best.scene == "poiseuille") & (best.womersley == 4.0)
               & (best.error_target == 1e-2)].iloc[0]
    assert row.reached and row.particles_across == 20  # 0.32 % at 20 across, the cheaper
    row = best[(best.scene == "pipe") & (best.womersley == 20.0)
               & (best.error_target == 1e-3)].iloc[0]
    assert not row.reached and row.particles_across == 20  # the most accurate one instead


def test_quasi_steady_error_is_second_order_in_alpha_and_its_onset_is_at_one_percent():
    """For alpha -> 0 the periodic flow departs from the quasi-steady one by i alpha^2 times
    a profile (Womersley's expansion), so halving alpha quarters the error."""
    for scene in pulsatile.SCENES:
        small, smaller = (pulsatile.quasi_steady_error(scene, a) for a in (0.1, 0.05))
        assert small / smaller == pytest.approx(4.0, rel=0.01)
        onset = pulsatile.quasi_steady_onset(scene)
        assert pulsatile.quasi_steady_error(scene, onset) == pytest.approx(0.01, rel=1e-3)
        # with a mean flow, which is exactly quasi-steady, the relative error is smaller
        assert pulsatile.quasi_steady_error(scene, 1.0, mean=1.0) < \
            pulsatile.quasi_steady_error(scene, 1.0)
    # the pipe's core is further from the wall: its flow stays quasi-steady longer
    assert pulsatile.quasi_steady_onset("pipe") > pulsatile.quasi_steady_onset("poiseuille")


@pytest.fixture(scope="module")
def case_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pulsatile")
    files = {}
    for n in (10, 14):  # alpha 10: 2.2 periods, about 1 s each
        ds = sph.run(dict(womersley=10.0, pulse_mean=0.0, particles_across=n, length_ratio=0,
                          t_end=0.035, output_interval=0.001))
        assert ds.attrs["status"] == "completed"
        files[f"study/n={n}"] = io.write_dataset(ds, folder / f"n={n}.nc")
    return files


def test_page_from_real_runs(case_files, tmp_path):
    import matplotlib.pyplot as plt

    table = pulsatile.case_table(case_files)
    assert list(table.particles_across) == [10, 14] and (table.status == "completed").all()
    assert table.error_l2.is_monotonic_decreasing
    resolution = pulsatile.layer_resolution(table)
    onsets = {("poiseuille", 0.0): 0.16}
    text = pulsatile.sentence(table, resolution, onsets)
    assert "alpha = 0.16" in text and "particles per Stokes layer" in text
    for figure in (pulsatile.profile_figure(case_files, table),
                   pulsatile.series_figure(case_files, table, 10.0),
                   pulsatile.error_figure(table), pulsatile.cost_figure(table)):
        plt.close(figure)
    section = pulsatile.write_landing_section(tmp_path / "section.html", case_files)
    assert "pulsatile/analysis.html" in section and "Stokes layer" in section
