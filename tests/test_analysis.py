"""sph.study analyses: Pareto front, least-squares order, recommendation,
stability classification, lean comparisons, the pages' figures and sentences
and which studies feed which page, on synthetic tables (pure maths) and on
real short solver runs."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import sph
from sph import study
from sph.study import analysis, lean, pages, sentences


def synthetic(orders=None, noise=0.0, seed=0):
    """Tradeoff-like table: error = C n^-order, cost = a n^3 (n^2 steps x n particles)."""
    orders = orders or {"cubic": 2.0, "quintic": 3.0}
    rng = np.random.default_rng(seed)
    rows = []
    for k, (kernel, order) in enumerate(orders.items()):
        for n in (10, 20, 40, 80):
            error = 0.5 * n ** -order * math.exp(noise * rng.standard_normal())
            rows.append(dict(case=f"{kernel}_{n}", kernel=kernel, particles_across=n,
                             status="completed", error_l2_final=error,
                             wall_seconds=(1 + k) * 1e-4 * n ** 3, steps=n ** 2,
                             fluid_particles=6 * n, pair_interactions_per_step=120 * n))
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- pure maths
def test_loglog_fit_recovers_a_power_law_and_its_uncertainty():
    x = np.array([10, 20, 40, 80.0])
    fit = analysis.loglog_fit(x, 3 * x ** -1.7)
    assert fit["slope"] == pytest.approx(-1.7)
    assert fit["r2"] == pytest.approx(1.0)
    assert fit["slope_stderr"] == pytest.approx(0.0, abs=1e-12)
    noisy = analysis.loglog_fit(x, 3 * x ** -1.7 * np.array([1.1, 0.9, 1.1, 0.9]))
    assert noisy["slope_stderr"] > 0 and noisy["r2"] < 1
    # non-positive and NaN points are dropped; one point left is no fit
    assert analysis.loglog_fit([1, 2], [1, np.nan])["points"] == 1
    assert math.isnan(analysis.loglog_fit([1, 2], [1, -1])["slope"])


def test_convergence_orders_per_kernel():
    orders = analysis.convergence_orders(synthetic({"a": 2.0, "b": 1.0}, noise=0.0))
    assert dict(zip(orders["kernel"], orders["order"])) == pytest.approx({"a": 2.0, "b": 1.0})
    assert (orders["points"] == 4).all()


def test_convergence_ignores_diverged_cases():
    table = synthetic({"a": 2.0})
    table.loc[table["particles_across"] == 80, ["status", "error_l2_final"]] = ["diverged", 9.0]
    order = analysis.convergence_orders(table).iloc[0]
    assert order["order"] == pytest.approx(2.0) and order["points"] == 3


def test_pareto_front_by_brute_force():
    rng = np.random.default_rng(3)
    table = pd.DataFrame(dict(case=[f"c{i}" for i in range(40)], status="completed",
                              wall_seconds=rng.uniform(1, 10, 40),
                              error_l2_final=rng.uniform(0.001, 0.1, 40)))
    table.loc[5, "status"] = "diverged"
    table.loc[6, "error_l2_final"] = np.nan
    front = analysis.pareto_front(table)
    for i, row in table.iterrows():
        others = table.drop(i)
        others = others[(others["status"] == "completed") & others["error_l2_final"].notna()]
        dominated = ((others["wall_seconds"] <= row["wall_seconds"])
                     & (others["error_l2_final"] <= row["error_l2_final"])).any()
        expected = row["status"] == "completed" and np.isfinite(row["error_l2_final"]) and not dominated
        assert front[i] == expected, i
    assert front.any() and not front[5] and not front[6]
    # the front is monotone: sorted by cost, errors strictly fall
    on = table[front].sort_values("wall_seconds")
    assert (np.diff(on["error_l2_final"]) < 0).all()


def test_recommendation_picks_the_cheapest_that_reaches_each_target():
    table = synthetic({"cubic": 2.0, "quintic": 3.0})
    rec = analysis.recommendation(table, targets=(1e-2, 1e-4, 1e-9))
    for _, row in rec.iterrows():
        hits = table[table["error_l2_final"] <= row["target"]]
        if len(hits):
            assert row["reached"] and row["cost"] == hits["wall_seconds"].min()
            assert row["error"] <= row["target"]
        else:
            assert not row["reached"] and row["setting"] == "not reached"
    assert not rec.iloc[-1]["reached"]
    shown = pages.recommendation_display(rec)
    assert shown.iloc[-1]["wall time [s]"] == "not reached"


def test_classify_and_stability_tables():
    cases = pd.DataFrame(dict(
        case=list("abcdef"), kernel=["k"] * 3 + ["q"] * 3, dt_factor=[1, 4, 8, 1, 4, 8],
        status=["completed", "completed", "diverged", "completed", "failed", "diverged"],
        error_l2_final=[0.005, 0.02, np.nan, 0.0099, np.nan, 0.001],
        divergence_reason=["", "", "speed", "", "boom", "density"],
        divergence_time=[np.nan, np.nan, 0.05, np.nan, np.nan, 0.0],
        t_end=0.5, wall_seconds=1.0))
    assert list(analysis.classify(cases)) == ["accurate", "inaccurate", "diverged",
                                              "accurate", "diverged", "diverged"]
    table = analysis.stability_table({"extremes_dt": cases}, {"extremes_dt": "dt_factor"})
    assert list(table["class"]) == list(analysis.classify(cases))
    ranges = analysis.stable_ranges(table).set_index("kernel")
    assert ranges.loc["k", "accurate"] == "1" and ranges.loc["k", "stable"] == "1, 4"
    assert ranges.loc["q", "diverged"] == "4, 8"
    counts = analysis.stability_counts(table)
    assert counts.loc["k"].tolist() == [1, 1, 0, 1] and counts.loc["q"].tolist() == [1, 0, 0, 2]
    sentence = sentences.stability_sentence(table)
    assert "Of 6 runs, 2 are accurate" in sentence and "dt_factor = 4, 8" in sentence
    assert "clump" not in sentence


def test_a_completed_run_whose_particles_clumped_is_classed_clumped_whatever_its_error():
    cases = pd.DataFrame(dict(
        case=list("abc"), kernel="k", dt_factor=[1, 2, 4], status="completed",
        error_l2_final=[0.002, 0.003, 0.2], clumping_time=[np.nan, 0.7, 0.3],
        divergence_reason="", divergence_time=np.nan, t_end=1.0, wall_seconds=1.0))
    assert list(analysis.classify(cases)) == ["accurate", "clumped", "clumped"]
    table = analysis.stability_table({"extremes_dt": cases}, {"extremes_dt": "dt_factor"})
    assert table["clumping_time"].tolist()[1:] == [0.7, 0.3]
    ranges = analysis.stable_ranges(table).iloc[0]
    assert ranges["stable"] == "1" and ranges["clumped"] == "2, 4"
    assert ranges["diverged"] == "none"
    assert analysis.stability_counts(table).loc["k"].tolist() == [1, 0, 2, 0]
    sentence = sentences.stability_sentence(table)
    assert "1 are accurate" in sentence and "2 clumped" in sentence
    assert "clumping comes from dt_factor = 2, 4" in sentence


def test_length_comparison_and_scale_effect():
    lengths = pd.DataFrame(dict(
        case=["a", "b"], kernel="k", particles_across=20, status="completed",
        segment_length=[3e-3, 3e-4], fluid_particles=[1200, 120],
        wall_seconds=[5.0, 0.5], error_l2_final=[0.010, 0.0101]))
    row = lean.length_comparison(lengths).iloc[0]
    assert row["error_relative_difference"] == pytest.approx(0.01)
    assert row["cost_ratio"] == pytest.approx(10) and row["length_ratio"] == pytest.approx(10)
    assert "10 times faster" in sentences.lean_sentence(lean.length_comparison(lengths))
    h = 1.73e-4
    scale = pd.DataFrame(dict(
        case=[f"kernel=k_particles=900_diameter={d}" for d in ("0.001", "0.002") * 2],
        status="completed",
        kernel="k", particles=[900, 901, 900, 901], diameter=[1e-3, 2e-3, 1e-3, 2e-3],
        h=[h, h, 1e-5, 2e-5], dx=[1e-5, 2e-5, 1e-5, 2e-5],
        error_thesis_final=[0.3, 0.1, 0.05, 0.05], wall_seconds=1.0))
    effect = lean.scale_effect(scale, h).set_index("smoothing")
    assert effect.loc["fixed h", "ratio"] == pytest.approx(3.0)
    assert effect.loc["fixed h", "h_over_dx_small_d"] == pytest.approx(17.3)
    assert effect.loc["h proportional to dx", "ratio"] == pytest.approx(1.0)
    assert "come from holding h fixed" in sentences.scale_sentence(effect.reset_index())
    scale.loc[0, "status"] = "diverged"
    effect = lean.scale_effect(scale, h).set_index("smoothing")
    assert math.isnan(effect.loc["fixed h", "ratio"])
    assert "diverged at one diameter" in sentences.scale_sentence(effect.reset_index())


def test_sentences_follow_the_numbers():
    table = synthetic({"cubic": 2.0, "quintic": 3.0})
    best = table.loc[table["error_l2_final"].idxmin()]
    text = sentences.tradeoff_sentence(table)
    assert analysis.percent(best["error_l2_final"]) in text
    worse = table.assign(error_l2_final=table["error_l2_final"] + 0.02)
    assert "no case reaches 1 %" in sentences.tradeoff_sentence(worse)
    assert "2.00 (cubic) to 3.00 (quintic)" in sentences.orders_sentence(
        analysis.convergence_orders(table))


# ---------------------------------------------------------------- real runs
@pytest.fixture(scope="module")
def real_cases(tmp_path_factory):
    """Four tiny real runs aggregated as the pipeline does."""
    out = tmp_path_factory.mktemp("cases")
    files = {}
    for kernel in ("cubic", "quintic"):
        for n in (8, 16):
            ds = sph.run(dict(kernel=kernel, particles_across=n, length_ratio=0, t_end=0.1,
                              output_interval=0.05))
            path = out / f"{kernel}_{n}.nc"
            sph.io.write_dataset(ds, path)
            files[f"kernel={kernel}_particles_across={n}"] = path
    cases, _ = study.aggregate(files, ["kernel", "particles_across"])
    return cases, files


def test_real_outputs_converge_and_cost_grows(real_cases):
    cases, _ = real_cases
    orders = analysis.convergence_orders(cases)
    assert (orders["order"] > 1).all(), orders  # both kernels converge, not at first order
    per_step = analysis.cost_per_step(cases)
    assert (per_step["seconds_per_step"] > 0).all()
    front = analysis.pareto_front(cases)
    assert front.any()
    assert front[cases["error_l2_final"].idxmin()]  # the most accurate case is always on it


def test_snapshot_savings_measured_on_a_real_file(real_cases):
    _, files = real_cases
    saving = lean.snapshot_savings(next(iter(files.values())))
    assert saving["snapshots"] == 2 and saving["outputs"] == 2
    assert saving["saving_factor"] == pytest.approx(1.0)  # two outputs: nothing left out
    ds = sph.run(dict(kernel="cubic", particles_across=8, length_ratio=0, t_end=0.1,
                      output_interval=0.01))
    assert ds.sizes["snapshot"] == 2 and ds.sizes["time"] == 10


def test_figures_and_landing_section(real_cases, tmp_path):
    import matplotlib.pyplot as plt

    cases, files = real_cases
    for fig in (pages.pareto_figure(cases), pages.convergence_figure(cases),
                pages.cost_figure(cases)):
        assert fig.axes
        plt.close(fig)
    csv = tmp_path / "cases.csv"
    cases.to_csv(csv, index=False)
    dt = cases.assign(dt_factor=1.0)
    dt_csv = tmp_path / "dt.csv"
    dt.to_csv(dt_csv, index=False)
    fig = pages.stability_map(pages.load_stability({"extremes_dt": dt_csv},
                                                         {"extremes_dt": "dt_factor"}), "cubic")
    plt.close(fig)
    text = pages.write_landing_section(tmp_path / "s.html", tradeoff={"tradeoff": csv},
                                       stability={"extremes_dt": dt_csv},
                                       axes={"extremes_dt": "dt_factor"})
    assert "Speed against accuracy" in text and "data:image/png;base64" in text
    assert sentences.tradeoff_sentence(cases) in text.replace("&#x27;", "'")


def test_extended_config_wiring():
    """config/extended.yaml: every case valid, every study declares its
    analysis, the stability studies sweep one axis each beside kernel, and the
    lean page finds its inputs."""
    import yaml

    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    config = yaml.safe_load((root / "config" / "extended.yaml").read_text())
    study.check_config(config)
    cases = study.expand_config(config)
    studies = config["studies"]
    assert all(spec.get("analysis") in study.ANALYSES for spec in studies.values())
    assert study.analysis_studies(studies, "tradeoff") == [
        "tradeoff", "tradeoff_pipe", "tradeoff_couette", "tradeoff_taylor_green",
        "tradeoff_taylor_green_re1000"]
    assert study.analysis_studies(studies, "scenes") == []  # in config/convergence.yaml
    pulsatile = study.analysis_studies(studies, "pulsatile")
    assert pulsatile == ["pulsatile_a1", "pulsatile_channel_a4", "pulsatile_pipe_a4",
                         "pulsatile_channel_a10_20", "pulsatile_pipe_a10_20"]
    pulsatile_cases = [case for name in pulsatile for case in cases[name].values()]
    assert {case["scene"] for case in pulsatile_cases} == {"poiseuille", "pipe"}
    assert {case["womersley"] for case in pulsatile_cases} == {1.0, 4.0, 10.0, 20.0}
    assert all(len({c["kernel"] for c in pulsatile_cases if c["womersley"] == a}) >= 2
               for a in (1.0, 4.0, 10.0, 20.0))
    axes = study.stability_axes(studies)
    assert set(axes) == set(study.analysis_studies(studies, "stability")) and len(axes) >= 5
    assert axes["extremes_re"] == "reynolds" and axes["extremes_dt"] == "dt_factor"
    for name in axes:
        assert len(studies[name]["grid"]) == 2
    inputs = study.lean_inputs(studies, cases)
    assert list(inputs["length"]) == ["lean_length"]
    assert list(inputs["scale"]) == ["thesis", "lean_fixed_h"]
    assert "lean_length/cases/" in inputs["snapshot_case"]
    assert "length_ratio=3" in inputs["snapshot_case"]
    assert inputs["snapshot_case"] in study.lean_files(inputs)
    assert study.lean_inputs({"thesis": {"grid": {"kernel": ["cubic"]}}}, cases) == {}
    # no analysis declared (the default config): no page
    default = yaml.safe_load((root / "config" / "config.yaml").read_text())
    assert not any(study.analysis_studies(default["studies"], k) for k in study.ANALYSES)


def test_convergence_overlay_only_adds_cases_to_the_extended_config():
    """config/convergence.yaml merged over config/extended.yaml (as Snakemake merges two
    --configfile's): the merged config is valid, every extended case stays a case with the
    same parameters (so only the added cases run), and what was left out of the extended
    run comes back: the 20-across development, the open pipe's development (Re 10 and 50)
    and its Hagen-Poiseuille flow at 20 across, the long runs, the channel against the
    pipe and the periodic pipe's stability at Re 100."""
    import copy

    import yaml
    from snakemake.utils import update_config

    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    extended = yaml.safe_load((root / "config" / "extended.yaml").read_text())
    overlay = yaml.safe_load((root / "config" / "convergence.yaml").read_text())
    merged = copy.deepcopy(extended)
    update_config(merged, overlay)
    study.check_config(merged)
    extended_cases = study.expand_config(extended)
    merged_cases = study.expand_config(merged)
    for name, cases in extended_cases.items():
        for case, parameters in cases.items():
            assert merged_cases[name][case] == parameters, (name, case)
    added = {(name, case) for name, cases in merged_cases.items() for case in cases
             if case not in extended_cases.get(name, {})}
    assert {name for name, _ in added} == {
        "open_hagen_poiseuille", "pulsatile_pipe_a10_20",
        "open_entrance_re10", "open_entrance_re50", "open_entrance_re100", "lean_fixed_h",
        "open_pipe_entrance_re10", "open_pipe_entrance_re50", "open_health_pressure",
        "open_health_plug", "channel_pipe", "open_pipe_hagen_poiseuille_20",
        "extremes_pipe_re100"}
    for name in ("open_entrance_re10", "open_entrance_re50", "open_entrance_re100"):
        assert sorted(c["particles_across"] for c in merged_cases[name].values()) == [10, 20]
        assert [c["particles_across"] for c in extended_cases[name].values()] == [10]
    assert study.analysis_studies(merged["studies"], "scenes") == ["channel_pipe"]
    assert set(merged["studies"]["channel_pipe"]["grid"]["scene"]) == {"poiseuille", "pipe"}
    for name in ("open_pipe_entrance_re10", "open_pipe_entrance_re50"):
        assert {c["scene"] for c in merged_cases[name].values()} == {"open_pipe"}


def test_cost_model_recovers_startup_step_and_particle_costs():
    table = synthetic({"a": 2.0, "b": 2.0})
    table["mean_neighbours"] = 20.0
    table["wall_seconds"] = 0.5 + table["steps"] * (1e-4 + 2e-7 * table["fluid_particles"])
    fit = analysis.cost_model(table)
    assert fit["t0"] == pytest.approx(0.5) and fit["a"] == pytest.approx(1e-4)
    assert fit["b"] == pytest.approx(2e-7) and fit["crossover_particles"] == pytest.approx(500)
    assert fit["pairs_per_second"] == pytest.approx(1e8) and fit["r2"] == pytest.approx(1.0)


# ---------------------------------------------------------------- declared analyses, scenes
def test_two_tradeoff_studies_of_different_scenes_feed_one_page(tmp_path):
    """Two tradeoff studies (scenes poiseuille and couette) make one page's
    tables: errors are compared within a scene only, and every sentence and
    figure names its scene."""
    import matplotlib.pyplot as plt

    studies = {"tradeoff": {"analysis": "tradeoff", "grid": {"kernel": ["cubic"]}},
               "tradeoff_couette": {"analysis": "tradeoff", "grid": {"kernel": ["cubic"]}},
               "other": {"grid": {"kernel": ["cubic"]}}}
    names = study.analysis_studies(studies, "tradeoff")
    assert names == ["tradeoff", "tradeoff_couette"]
    poiseuille = synthetic({"cubic": 2.0, "quintic": 3.0}).assign(study="tradeoff",
                                                                  scene="poiseuille")
    # couette: ten times the error at the same cost, so a mixed front would hold none of it
    couette = synthetic({"cubic": 1.0, "quintic": 1.5}).assign(
        study="tradeoff_couette", scene="couette")
    couette["error_l2_final"] *= 10
    files = {}
    for name, table in zip(names, (poiseuille, couette)):
        files[name] = tmp_path / f"{name}.csv"
        table.to_csv(files[name], index=False)
    cases = pages.load_tradeoff(files)
    assert len(cases) == len(poiseuille) + len(couette)
    assert set(cases["study"]) == set(names)

    front = analysis.pareto_front(cases)
    for scene, part in analysis.scene_groups(cases):
        alone = part.reset_index(drop=True)
        assert list(front[part.index]) == list(analysis.pareto_front(alone.drop(columns="scene")))
        assert front[part.index].any(), scene
    orders = analysis.convergence_orders(cases).set_index(["scene", "kernel"])["order"]
    assert orders[("poiseuille", "quintic")] == pytest.approx(3.0)
    assert orders[("couette", "cubic")] == pytest.approx(1.0)
    rec = analysis.recommendation(cases, targets=(0.01,))
    assert sorted(rec["scene"]) == ["couette", "poiseuille"]
    for _, row in rec.iterrows():
        hits = cases[(cases["scene"] == row["scene"]) & (cases["error_l2_final"] <= 0.01)]
        assert row["cost"] == hits["wall_seconds"].min()
    assert "scene" in pages.recommendation_display(rec)

    text = sentences.tradeoff_sentence(cases)
    assert "For the couette scene" in text and "For the poiseuille scene" in text
    assert "For the couette scene" in sentences.orders_sentence(analysis.convergence_orders(cases))
    fig = pages.pareto_figure(cases)
    assert [ax.get_title().split("scene ")[-1] for ax in fig.axes] == ["couette", "poiseuille"]
    plt.close(fig)
    plt.close(pages.convergence_figure(cases))
    section = pages.write_landing_section(tmp_path / "s.html", tradeoff=files)
    assert "<code>tradeoff_couette</code>" in section and "couette" in section

    # one scene only: no scene named in the sentences beyond the one there is
    single = sentences.tradeoff_sentence(poiseuille.drop(columns="scene"))
    assert single.startswith("The Pareto front")


def test_stability_table_groups_by_scene():
    cases = pd.DataFrame(dict(
        case=list("abcd"), kernel="k", scene=["poiseuille", "poiseuille", "couette", "couette"],
        dt_factor=[1, 8, 1, 8], status=["completed", "diverged", "completed", "completed"],
        error_l2_final=[0.005, np.nan, 0.005, 0.02], divergence_reason="",
        divergence_time=np.nan, t_end=0.5, wall_seconds=1.0))
    table = analysis.stability_table({"s": cases}, {"s": "dt_factor"})
    ranges = analysis.stable_ranges(table).set_index("scene")
    assert ranges.loc["poiseuille", "diverged"] == "8" and ranges.loc["couette", "diverged"] == "none"
    assert analysis.stability_counts(table).index.names == ["scene", "kernel"]
    text = sentences.stability_sentence(table)
    assert text.startswith("Scenes couette, poiseuille") and "dt_factor = 8 (poiseuille)" in text


def test_declared_analyses_are_checked():
    base = {"grid": {"kernel": ["cubic"], "particles_across": [10]},
            "fixed": {"length_ratio": 0, "t_end": 0.05, "output_interval": 0.01}}

    def config(**options):
        return {"studies": {"s": {**base, **options}}}

    study.check_config(config(analysis="tradeoff"))
    study.check_config(config(analysis="stability"))
    with pytest.raises(study.ConfigError, match="analysis.*'tradeof'"):
        study.check_config(config(analysis="tradeof"))
    two_axes = config(analysis="stability")
    two_axes["studies"]["s"]["grid"]["dt_factor"] = [1.0, 2.0]
    with pytest.raises(study.ConfigError, match="one axis beside kernel.*particles_across, dt_factor"):
        study.check_config(two_axes)
    with pytest.raises(study.ConfigError, match="'lean'.*length_ratio or diameter"):
        study.check_config(config(analysis="lean"))
    with pytest.raises(ValueError):
        study.analysis_studies({}, "extremes")
