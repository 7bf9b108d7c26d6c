"""sph.study.report: the landing page from a results tree built with real short runs
(no Snakemake; the end-to-end run in test_pipeline.py covers the wiring)."""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

import sph
from sph import study
from sph.study import report

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"particles_across": 8, "length_ratio": 0, "t_end": 0.03, "output_interval": 0.01}


def _results(tmp_path: Path) -> tuple[Path, dict]:
    results = tmp_path / "results"
    config = {"studies": {"demo": {"grid": {"kernel": ["quintic", "cubic"]}, "fixed": SHORT}}}
    files = {}
    for name, params in study.expand_study(config["studies"]["demo"]).items():
        path = results / "demo" / "cases" / f"{name}.nc"
        path.parent.mkdir(parents=True, exist_ok=True)
        sph.run(params).to_netcdf(path)
        files[name] = path
    outputs = {key: results / "demo" / "tables" / name for key, name in [
        ("cases_csv", "cases.csv"), ("timeseries_csv", "timeseries.csv"),
        ("study_nc", "study.nc"), ("thesis_csv", "thesis_comparison.csv")]}
    study.write_study(files, ["kernel"], "demo", outputs,
                      thesis_reference=ROOT / "config" / "thesis_reference.yaml")
    page = results / "report" / "demo" / "cases" / "kernel=cubic.html"
    page.parent.mkdir(parents=True)
    page.write_text("<html>case page</html>")
    (results / "report" / "demo" / "study.html").write_text("<html>study page</html>")
    bench = results / "demo" / "benchmarks" / "simulate" / "kernel=cubic.tsv"
    bench.parent.mkdir(parents=True)
    bench.write_text("s\th:m:s\n2.5\t0:00:02\n")
    return results, config


def test_landing_page_links_tables_versions_and_digest(tmp_path):
    results, config = _results(tmp_path)
    out = results / "report" / "index.html"
    report.write_landing_page(out, config, ["demo"], results_dir=results)
    text = out.read_text()
    assert f"<code>{study.config_digest(config)}</code>" in text
    assert "2.5 s over all finished jobs" in text
    cases = pd.read_csv(results / "demo" / "tables" / "cases.csv")
    assert f"{cases['wall_seconds'].sum():.1f} s in the solver" in text
    links = re.findall(r"href='([^']+)'", text)
    assert "demo/cases/kernel=cubic.html" in links and "demo/study.html" in links
    assert "demo/cases/kernel=quintic.html" not in links  # no page, no dead link
    assert text.count("status-completed'>completed</td>") == 2
    for package in ("python", "numpy", "xarray", "snakemake"):
        assert f"<td class='text'>{package}</td>" in text
    assert "data:image/png;base64," in text
    # every table in a sideways-scrolling box of its own, so the page never scrolls sideways
    assert text.count("<table>") == text.count("<div class='table-scroll'") == 2  # cases, software
    assert ".table-scroll { overflow-x: auto;" in text
    assert not re.search(r"\b0\.00 %", text)  # small errors keep their significant digits


def test_table_html_escapes_and_formats():
    table = pd.DataFrame({"case": ["a<b"], "status": ["diverged"], "error": [0.123456],
                          "steps": [pd.Series([3]).iloc[0]]})
    html = report.table_html(table, links={"a<b": "x.html"})
    assert "a&lt;b" in html and "<a href='x.html'>" in html
    assert "<td class='text status-diverged'>diverged</td>" in html
    assert "<td class=''>12.3&nbsp;%</td>" in html and "<td class=''>3</td>" in html
    assert html.startswith("<div class='table-scroll'") and html.endswith("</table></div>")
