"""sph.study: config schema and checking, case naming, aggregation of real
(short) solver runs, and the thesis's Tables 5 and 6 beside ours."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

import sph
from sph import study

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"particles_across": 8, "length_ratio": 0, "t_end": 0.03, "output_interval": 0.01}


def default_config():
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def test_committed_schema_is_the_generated_one():
    committed = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    assert committed == study.config_schema(), (
        "workflow/schemas/config.schema.yaml is out of date with sph.params: regenerate with "
        "`python -m sph.study schema > workflow/schemas/config.schema.yaml`")


def test_schema_parameter_part_follows_sph_params():
    schema = study.config_schema()
    study_schema = next(iter(schema["properties"]["studies"]["patternProperties"].values()))
    fixed = study_schema["properties"]["fixed"]["properties"]
    case = sph.params.json_schema()["properties"]
    assert set(fixed) == set(case) - set(study.RESERVED_PARAMETERS)
    for name, prop in fixed.items():
        assert prop["type"] == case[name]["type"]
        assert prop.get("enum") == case[name].get("enum")
        assert study_schema["properties"]["grid"]["properties"][name]["items"] == prop


def test_default_config_expands_to_the_thesis_grid():
    config = default_config()
    study.check_config(config)
    cases = study.expand_config(config)["thesis"]
    assert len(cases) == 12
    assert "kernel=gaussian_particles=900_diameter=0.001" in cases
    params = cases["kernel=quadratic_particles=6400_diameter=0.002"]
    assert params == {"kernel": "quadratic", "particles": 6400, "diameter": 0.002,
                      "t_end": 0.6, "output_interval": 0.01, "length_ratio": 3}


@pytest.mark.parametrize("value, text", [(0.001, "0.001"), (2.0e-3, "0.002"), (900, "900"),
                                         (20.0, "20"), (True, "true"), ("cubic", "cubic"),
                                         (1e-6, "1e-06")])
def test_format_value(value, text):
    assert study.format_value(value) == text


@pytest.mark.parametrize("fraction, text", [
    (1.7e-5, "0.0017 %"), (0.1426, "14.3 %"), (0.03864, "3.86 %"), (0.1, "10 %"),
    (2.3e-7, "2.3e-05 %"), (1.234, "123 %"), (0.0, "0 %"), (float("nan"), "n/a"),
    (None, "n/a")])
def test_percent_keeps_two_to_three_significant_digits(fraction, text):
    from sph.study import formatting

    assert formatting.percent(fraction) == text


@pytest.mark.parametrize("value, text", [(0.0017, "0.0017"), (3.8642, "3.86"), (14.26, "14.3"),
                                         (2500, "2500"), (2494.0, "2494"), (20.04, "20"),
                                         (5.135781, "5.14"), (5.7e7, "5.7e+07"),
                                         (float("nan"), "")])
def test_significant_digits(value, text):
    from sph.study import formatting

    assert formatting.significant(value) == text


def test_table_cells_show_errors_in_percent_and_other_numbers_short():
    from sph.study import formatting

    table = pd.DataFrame({"case": ["a"], "error_l2_final": [1.7e-5], "error_constant": [0.25],
                          "wall_seconds": [5.135781], "steps": [1500],
                          "divergence_reason": [float("nan")]})
    row = formatting.format_table(table).iloc[0].to_dict()
    assert row == {"case": "a", "error_l2_final": "0.0017 %", "error_constant": "0.25",
                   "wall_seconds": "5.14", "steps": "1500", "divergence_reason": ""}
    boxed = formatting.table_html(table)
    assert boxed.startswith("<div class='table-scroll' style='overflow-x: auto;")
    assert boxed.endswith("</table></div>") and "0.0017&nbsp;%" in boxed


def _bad(mutate):
    config = default_config()
    mutate(config["studies"]["thesis"])
    return config


@pytest.mark.parametrize("mutate, needles", [
    (lambda s: s["fixed"].update(t_edn=0.6), ["thesis", "fixed.t_edn", "t_end"]),
    (lambda s: s["grid"].update(kernel=["gausian"]), ["thesis", "grid.kernel[0]", "gausian"]),
    (lambda s: s["grid"].update(diameter=[-1.0]), ["grid.diameter[0]", "-1.0"]),
    (lambda s: s["grid"].update(diameter=["1e-3"]), ["grid.diameter[0]", "1.0e-3"]),
    (lambda s: s["fixed"].update(output_interval=1.0), ["fixed.output_interval", "1.0"]),
    (lambda s: s["fixed"].update(kernel="cubic"), ["kernel", "both grid and fixed"]),
    (lambda s: s.update(threads=0), ["thesis", "threads", "0"]),
    (lambda s: s["fixed"].update(threads=2), ["fixed.threads", "study option"]),
    (lambda s: s["grid"].update(kernel=["cubic", "cubic"]), ["grid.kernel", "non-unique"]),
    (lambda s: s["fixed"].update(t_end=True), ["fixed.t_end", "True"]),
    (lambda s: s.update(thread=2), ["thesis", "unknown key 'thread'", "threads"]),
    (lambda s: s["grid"].update(kernel=[]), ["grid.kernel", "[]"]),
    (lambda s: s["fixed"].update(walls="yes"), ["fixed.walls", "yes"]),
    (lambda s: s.pop("grid"), ["thesis", "grid"]),
])
def test_bad_config_names_study_key_and_value(mutate, needles):
    with pytest.raises(study.ConfigError) as error:
        study.check_config(_bad(mutate))
    for needle in needles:
        assert needle in str(error.value)


def test_bad_study_name_and_top_level_key():
    config = default_config()
    config["studies"]["my study"] = config["studies"]["thesis"]
    config["thesis_referense"] = "x.yaml"
    with pytest.raises(study.ConfigError) as error:
        study.check_config(config)
    assert "my study" in str(error.value)
    assert "thesis_referense" in str(error.value) and "thesis_reference" in str(error.value)


def test_planning_errors_of_the_solver_are_config_errors():
    config = {"studies": {"short": {"grid": {"kernel": ["quintic"]},
                                    "fixed": {"particles_across": 2, "h_over_dx": 4.0}}}}
    with pytest.raises(study.ConfigError, match=r"study .short.*length_ratio. \(its default"):
        study.check_config(config)


@pytest.fixture(scope="module")
def case_files(tmp_path_factory):
    """Two short real runs, one of them diverged, and one failure marker."""
    folder = tmp_path_factory.mktemp("cases")
    files = {}
    for kernel in ("quintic", "cubic"):
        path = folder / f"{kernel}.nc"
        sph.run(dict(SHORT, kernel=kernel)).to_netcdf(path)
        files[f"kernel={kernel}"] = path
    diverged = dict(SHORT, kernel="wendland", t_end=0.3, output_interval=0.05, dt_factor=20.0)
    sph.run(diverged).to_netcdf(folder / "diverged.nc")
    files["kernel=wendland"] = folder / "diverged.nc"
    study.failed_case_dataset(dict(SHORT, kernel="gaussian"), "boom: out of memory", 1, 0.5) \
        .to_netcdf(folder / "failed.nc")
    files["kernel=gaussian"] = folder / "failed.nc"
    return files


def test_aggregate_tables(case_files, tmp_path):
    outputs = {key: tmp_path / name for key, name in [
        ("cases_csv", "cases.csv"), ("timeseries_csv", "timeseries.csv"),
        ("study_nc", "study.nc"), ("thesis_csv", "thesis.csv")]}
    study.write_study(case_files, ["kernel"], "demo", outputs)
    cases = pd.read_csv(outputs["cases_csv"]).set_index("case")
    assert list(cases.index) == list(case_files)
    assert cases.loc["kernel=quintic", "status"] == "completed"
    assert cases.loc["kernel=wendland", "status"] == "diverged"
    assert cases.loc["kernel=wendland", "divergence_reason"]
    assert cases.loc["kernel=gaussian", "status"] == "failed"
    assert "out of memory" in cases.loc["kernel=gaussian", "divergence_reason"]
    for column in ("error_l2_final", "error_l2_mean", "error_max_final", "error_thesis_mean",
                   "wall_seconds", "steps", "fluid_particles", "particles_across", "t_end"):
        assert column in cases.columns
    quintic = xr.open_dataset(case_files["kernel=quintic"])
    assert cases.loc["kernel=quintic", "error_l2_final"] == pytest.approx(
        float(quintic["error_l2"][-1]))
    assert cases.loc["kernel=quintic", "error_thesis_mean"] == pytest.approx(
        float(quintic["error_thesis"].mean()))
    timeseries = pd.read_csv(outputs["timeseries_csv"])
    assert (timeseries["case"] == "kernel=quintic").sum() == quintic.sizes["time"]
    assert (timeseries["case"] == "kernel=gaussian").sum() == 0
    combined = xr.open_dataset(outputs["study_nc"])
    assert combined.sizes["case"] == 4
    assert combined["error_l2"].dims == ("case", "time")
    assert combined["error_l2"].attrs["units"] == "1"
    assert np.isnan(combined["error_l2"].sel(case="kernel=gaussian")).all()


def test_failed_marker_carries_every_parameter(tmp_path):
    path = tmp_path / "failed.nc"
    study.failed_case_dataset({"kernel": "cubic", "particles_across": 8, "length_ratio": 0},
                              "error: boom", 1).to_netcdf(path)
    row = study.summarize_case(study.load_case(path), "c", ["kernel"])
    assert row["status"] == "failed" and row["divergence_reason"] == "error: boom"
    assert row["kernel"] == "cubic" and row["diameter"] == 0.001 and row["t_end"] == 0.6
    assert row["outputs"] == 0 and np.isnan(row["error_l2_final"])
    cases = pd.DataFrame([row])
    reference = study.load_thesis_reference(ROOT / "config" / "thesis_reference.yaml")
    assert len(study.thesis_comparison(cases, reference)) == 0  # particles unknown: no cell


def test_thesis_reference_holds_tables_5_and_6():
    reference = study.load_thesis_reference(ROOT / "config" / "thesis_reference.yaml")
    assert len(reference) == 12
    diverged = reference[reference["thesis_status"] == "diverged"]
    assert sorted(diverged["diameter"]) == [0.001, 0.002]
    assert set(diverged["kernel"]) == {"gaussian"} and set(diverged["particles"]) == {6400}
    cell = reference[(reference["table"] == 6) & (reference["particles"] == 2500)
                     & (reference["kernel"] == "gaussian")].iloc[0]
    assert cell["thesis_error"] == pytest.approx(0.1426)
    assert cell["thesis_neighbours"] == 47 and cell["diameter"] == 0.001


def test_thesis_comparison_and_rebuilt_tables(case_files):
    cases, _ = study.aggregate(case_files, ["kernel"])
    reference = study.load_thesis_reference(ROOT / "config" / "thesis_reference.yaml")
    # pretend our short runs were the thesis's 900-particle cells of Table 6
    cases = cases.assign(particles=900, diameter=0.001)
    cases.loc[cases["kernel"] == "quintic", "kernel"] = "quadratic"
    comparison = study.thesis_comparison(cases, reference)
    assert set(comparison["kernel"]) == {"gaussian", "quadratic"}
    row = comparison[comparison["kernel"] == "quadratic"].iloc[0]
    assert row["thesis_error"] == pytest.approx(0.10)
    assert row["status"] == "completed"
    tables = study.thesis_tables(comparison)
    assert list(tables) == ["Table 6 (D = 0.001 m)"]
    table = tables["Table 6 (D = 0.001 m)"]
    assert table.loc[900, "quadratic: thesis"] == "10 %"
    assert table.loc[900, "gaussian: thesis"] == "11.9 %"  # 11.90 in the thesis
    assert table.loc[900, "gaussian: ours (final)"] == "failed"
    assert table.loc[900, "neighbours (thesis)"] == 19


def test_solver_digest_is_every_core_source_outside_sph_study(tmp_path):
    """Editing sph/study/ leaves the digest alone; editing or adding a core
    source, also in a nested subpackage, changes it."""
    import shutil

    package = tmp_path / "sph"
    shutil.copytree(Path(sph.__file__).parent, package,
                    ignore=shutil.ignore_patterns("__pycache__"))
    sources = study.solver_sources(package)
    assert package / "solver.py" in sources and package / "__init__.py" in sources
    assert not any("study" in p.relative_to(package).parts for p in sources)
    before = study.solver_digest(package)
    assert before == study.solver_digest(Path(sph.__file__).parent)  # content, not location

    (package / "study" / "plotting.py").write_text("# edited\n", encoding="utf-8")
    (package / "study" / "new_page.py").write_text("x = 1\n", encoding="utf-8")
    (package / "study" / "nested").mkdir()
    (package / "study" / "nested" / "more.py").write_text("y = 2\n", encoding="utf-8")
    assert study.solver_digest(package) == before

    solver = package / "solver.py"
    original = solver.read_text()
    solver.write_text(original + "\n# an edit\n")
    assert study.solver_digest(package) != before
    solver.write_text(original)
    assert study.solver_digest(package) == before

    scenes = package / "scenes_pkg"
    scenes.mkdir()
    (scenes / "__init__.py").write_text("", encoding="utf-8")
    added = study.solver_digest(package)
    assert added != before
    (scenes / "couette.py").write_text("def build(p):\n    return p\n", encoding="utf-8")
    nested = study.solver_digest(package)
    assert nested != added
    (scenes / "couette.py").write_text("def build(p):\n    return None\n", encoding="utf-8")
    assert study.solver_digest(package) != nested
    # the same file name in two folders does not collide
    (scenes / "couette.py").unlink()
    (scenes / "solver.py").write_text(original)
    assert study.solver_digest(package) != added


def test_python_m_sph_study_entry_points():
    import subprocess
    import sys

    env = {**__import__("os").environ, "PYTHONPATH": str(ROOT)}
    schema = subprocess.run([sys.executable, "-m", "sph.study", "schema"], capture_output=True,
                            text=True, env=env, check=True).stdout
    assert yaml.safe_load(schema) == study.config_schema()
    resources = subprocess.run([sys.executable, "-m", "sph.study.resources", "particles_across=8",
                                "length_ratio=0", "t_end=0.05"], capture_output=True, text=True,
                               env=env, check=True)
    assert "mem_mb" in resources.stdout and "runtime" in resources.stdout
    assert "RuntimeWarning" not in resources.stderr


def test_tables_of_a_scene_without_profile_keep_its_own_series(tmp_path):
    """Taylor-Green: no profile (error_thesis all NaN) and scene series of its own."""
    from sph import io
    from sph.study import tables

    ds = sph.run(dict(scene="taylor_green", particles_across=16, v0=1e-3, diameter=0.1,
                      t_end=4.0, output_interval=2.0))
    path = io.write_dataset(ds, tmp_path / "tg.nc")
    cases, timeseries = tables.aggregate({"tg": path})
    assert np.isfinite(cases.loc[0, "error_decay_final"])
    assert "error_l1_speed" in timeseries and len(timeseries) == 2
    study_ds = tables.study_dataset(cases, timeseries, "tg")
    assert study_ds["error_thesis"].shape == (1, 2) and np.isnan(study_ds["error_thesis"]).all()
    assert np.isfinite(study_ds["error_l2"]).all()
