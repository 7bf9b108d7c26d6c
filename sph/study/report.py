"""Landing page of the study results: ``results/report/index.html``.

One self-contained HTML file (tables inline, figures as base64 PNG, no
JavaScript, no server): what was run, the config digest, software versions,
date, total compute time, and links to every study and case page (the
nbconvert HTML files next to it under results/report/). Numbers read as
:mod:`sph.study.formatting` says (errors in percent, 2-3 significant digits);
every table sits in its own horizontally scrolling box, so the page never
scrolls sideways.
"""
from __future__ import annotations

import base64
import html
import io
import os
import platform
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any, Iterable, Mapping

import pandas as pd

from . import config as study_config
from . import formatting
from . import tables as study_tables

PACKAGES = ("sph", "numpy", "scipy", "numba", "xarray", "pandas", "netCDF4", "matplotlib",
            "snakemake", "papermill", "nbconvert")

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 75rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; overflow-wrap: anywhere; }
.table-scroll { overflow-x: auto; max-width: 100%; margin: 0.5rem 0 1.5rem; }
table { border-collapse: collapse; font-size: 0.85rem; overflow-wrap: normal; }
pre { overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.4rem; text-align: right; }
td:not(.text) { white-space: nowrap; }
th { background: #f0f0f0; }
td.text, th.text { text-align: left; }
.status-completed { color: #176117; } .status-diverged { color: #b35c00; font-weight: bold; }
.status-failed { color: #b00020; font-weight: bold; }
code { background: #f5f5f5; padding: 0 0.2rem; }
img { max-width: 100%; }
"""


def software_versions(packages: Iterable[str] = PACKAGES) -> dict[str, str]:
    """Python, platform and installed package versions."""
    versions = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def figure_to_data_uri(fig) -> str:
    """PNG of a matplotlib figure as a data: URI (and close the figure)."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def write_fragment(out: str | Path, text: str) -> str:
    """Write a page or page fragment (UTF-8, its folder made) and return its text."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return text


def _escape(value: Any) -> str:
    return html.escape("" if value is None else str(value))


def table_html(table: pd.DataFrame, links: Mapping[str, str] | None = None,
               link_column: str = "case") -> str:
    """A DataFrame as a plain HTML table in its own scroll box
    (:func:`sph.study.formatting.table_html`): errors in percent, numbers with 2-3
    significant digits, ``links`` maps values of ``link_column`` to hrefs."""
    return formatting.table_html(table, links=links, link_column=link_column)


def benchmark_seconds(results_dir: str | Path) -> float:
    """Sum of the wall-clock seconds in every Snakemake benchmark file."""
    total = 0.0
    for path in Path(results_dir).glob("**/benchmarks/**/*.tsv"):
        try:
            total += float(pd.read_csv(path, sep="\t")["s"].sum())
        except (KeyError, ValueError, pd.errors.EmptyDataError):
            continue
    return total


#: The case table's columns after the grid values: outcome and errors first (what a
#: reader compares), then size and cost.
SUMMARY_COLUMNS = ("case", "status", "divergence_reason", "error_l2_final", "error_l2_mean",
                   "error_thesis_final", "error_thesis_mean", "error_max_final",
                   "fluid_particles", "mean_neighbours", "steps", "wall_seconds")


def _study_section(study: str, spec: Mapping[str, Any], results: Path, report_dir: Path,
                   parts: list[str]) -> float:
    from . import plotting

    tables = results / study / "tables"
    cases = pd.read_csv(tables / "cases.csv")
    grid = list(spec.get("grid", {}))
    parts.append(f"<h2 id='{_escape(study)}'>Study <code>{_escape(study)}</code></h2>")
    if spec.get("description"):
        parts.append(f"<p>{_escape(spec['description'])}</p>")
    grid_text = "; ".join(f"{k} = {', '.join(map(str, v))}" for k, v in spec["grid"].items())
    fixed_text = ", ".join(f"{k} = {v}" for k, v in (spec.get("fixed") or {}).items()) or "none"
    counts = cases["status"].value_counts().to_dict()
    parts.append(
        f"<p>Grid: {_escape(grid_text)}.<br>Fixed: {_escape(fixed_text)}.<br>"
        f"{len(cases)} cases: " + ", ".join(
            f"<span class='status-{s}'>{counts.get(s, 0)} {s}</span>"
            for s in study_tables.STATUSES) + ".</p>")
    study_page = report_dir / study / "study.html"
    if study_page.exists():
        parts.append(f"<p><a href='{_rel(study_page, report_dir)}'>Study notebook</a> "
                     "(tables, error against particles and time, thesis comparison)</p>")
    links = {}
    for case in cases["case"]:
        page = report_dir / study / "cases" / f"{case}.html"
        if page.exists():
            links[str(case)] = _rel(page, report_dir)
    columns = [c for c in ("case", *grid, *SUMMARY_COLUMNS[1:]) if c in cases.columns]
    parts.append("<h3>Cases</h3><p>Errors in percent: <code>*_final</code> at the last "
                 "output, <code>*_mean</code> averaged over output times.</p>"
                 + formatting.table_html(cases[columns], links=links, drop_empty=True))
    thesis_file = tables / "thesis_comparison.csv"
    comparison = pd.read_csv(thesis_file) if thesis_file.stat().st_size > 1 else pd.DataFrame()
    if len(comparison):
        parts.append("<h3>The thesis's Tables 5 and 6, rebuilt from our runs</h3>"
                     "<p>Metric: the thesis's relative error (<code>error_thesis</code>) at the "
                     "final output and averaged over output times.</p>")
        for title, table in study_tables.thesis_tables(comparison).items():
            parts.append(f"<h4>{_escape(title)}</h4>" + table_html(table.reset_index()))
        parts.append(f"<img alt='thesis against ours' "
                     f"src='{figure_to_data_uri(plotting.thesis_vs_ours(comparison))}'>")
    if len(cases) and "error_thesis_final" in cases:
        parts.append(f"<img alt='error against particles' "
                     f"src='{figure_to_data_uri(plotting.error_vs_particles(cases))}'>")
    return float(pd.to_numeric(cases["wall_seconds"], errors="coerce").sum())


def _rel(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()


def render_landing_page(config: Mapping[str, Any], studies: Iterable[str],
                        results_dir: str | Path = "results",
                        generated: datetime | None = None,
                        extra_sections: Iterable[str | Path] = ()) -> str:
    """The landing page HTML text. ``extra_sections``: HTML fragment files
    (e.g. the analysis summaries of workflow/rules/analysis.smk) inserted
    before the per-study sections."""
    results = Path(results_dir)
    report_dir = results / "report"
    generated = generated or datetime.now(timezone.utc)
    studies = list(studies)
    sections: list[str] = []
    solver_seconds = sum(_study_section(s, config["studies"][s], results, report_dir, sections)
                         for s in studies)
    job_seconds = benchmark_seconds(results)
    versions = software_versions()
    toc = "".join(f"<li><a href='#{_escape(s)}'>{_escape(s)}</a></li>" for s in studies)
    version_rows = "".join(f"<tr><td class='text'>{_escape(k)}</td><td class='text'>"
                           f"{_escape(v)}</td></tr>" for k, v in versions.items())
    extra = "".join(Path(f).read_text(encoding="utf-8") for f in extra_sections)
    config_text = html.escape(__import__("yaml").safe_dump(dict(config), sort_keys=False))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>SPH study results</title>
<style>{STYLE}</style></head><body>
<h1>SPH start-up Poiseuille flow: study results</h1>
<p>Generated {generated:%Y-%m-%d %H:%M:%S %Z} by <code>snakemake</code> (rule landing_page).
Config digest (sha256 of the canonical JSON, first 16 hex digits):
<code>{study_config.config_digest(config)}</code>.</p>
<p>Total compute time: {solver_seconds:.1f} s in the solver (sum of the cases'
<code>wall_seconds</code>); {job_seconds:.1f} s over all finished jobs (sum of
Snakemake benchmark files, this page excluded).</p>
<h2>Studies</h2><ul>{toc}</ul>
{extra}
{''.join(sections)}
<h2>Software</h2>{formatting.scroll_box(f"<table><tbody>{version_rows}</tbody></table>")}
<h2>Config</h2><pre>{config_text}</pre>
</body></html>
"""


def write_landing_page(out: str | Path, config: Mapping[str, Any], studies: Iterable[str],
                       results_dir: str | Path = "results",
                       extra_sections: Iterable[str | Path] = ()) -> None:
    """Write the landing page to ``out``."""
    write_fragment(out, render_landing_page(config, studies, results_dir,
                                            extra_sections=extra_sections))
