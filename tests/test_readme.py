"""README.md is the user's guide: its commands are the ones CI and reviewers run, its
config example is the shipped config, and the only measured figures it keeps carry the
commit and command that produced them (everything else measured is on the report's
pages, recomputed by each run). Cheap: reads files, runs no simulation."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from sph import cli
from sph.study import analysis

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
MEASURED = "## Cost and speed (measured)"


def _section(title: str) -> str:
    start = README.index(title)
    following = README.find("\n## ", start + len(title))
    return README[start:following if following > 0 else len(README)]


def test_quick_start_commands_are_the_ones_ci_and_reviewers_run():
    assert ("python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[pipeline]' "
            "&& snakemake --cores 2") in README
    assert ("python3 -m venv .venv && . .venv/bin/activate && pip install -e "
            "'.[pipeline,test]' && python -m pytest -q") in README
    assert "\npython -m pytest -q\n" in (ROOT / ".ci" / "run").read_text()


def test_config_example_is_the_shipped_thesis_study():
    example = yaml.safe_load(re.search(r"```yaml\n(.*?)```", README, re.S).group(1))
    shipped = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    for key in ("grid", "fixed", "threads", "compare_with_thesis", "case_notebooks",
                "study_notebook"):
        assert example["studies"]["thesis"][key] == shipped["studies"]["thesis"][key], key
    assert example["thesis_reference"] == shipped["thesis_reference"]


def test_measured_figures_carry_commit_and_command():
    rows = [line for line in _section(MEASURED).splitlines()
            if line.startswith("|") and not line.startswith(("| what", "|---"))]
    assert len(rows) >= 5
    for row in rows:
        what, figure, commit, command = [cell.strip() for cell in row.strip("|").split("|")]
        assert re.search(r"\d", figure), row
        assert re.fullmatch(r"`[0-9a-f]{7,40}`", commit), row
        assert command.startswith("`") or "quick-start command" in command, row


def test_no_measured_percentages_outside_the_measured_section():
    """Accuracy figures live on the report's pages; the README may only name the
    thresholds the pages use (the recommendation's targets, the stability classes')."""
    rest = README.replace(_section(MEASURED), "")
    allowed = {analysis.formatting.significant(100 * t) for t in
               (*analysis.TARGETS, analysis.ACCURATE)}
    found = set(re.findall(r"(\d+(?:\.\d+)?)\s?%", rest))
    assert found <= allowed, found - allowed


def test_module_table_lists_every_module_on_one_line():
    table = _section("## The solver")
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    named = {name for row in rows for name in re.findall(r"`([a-z_]+(?:\.py|/))`", row.split("|")[1])}
    modules = {p.name for p in (ROOT / "sph").glob("*.py") if p.stem not in ("__init__", "__main__")}
    packages = {f"{p.name}/" for p in (ROOT / "sph").iterdir()
                if p.is_dir() and (p / "__init__.py").exists()}
    assert modules | packages <= named, (modules | packages) - named
    assert named <= modules | packages, named - (modules | packages)


@pytest.mark.parametrize("command, options", [
    ("run", ["--out", "--params", "--set"]),
    ("bench", ["--scene", "--threads", "--repeats", "--steps"]),
    ("export", ["--vtu"]),
])
def test_cli_summary_options_exist(command, options, capsys):
    summary = next(line for line in README.splitlines()
                   if line.startswith(f"python -m sph {command} "))
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    usage = capsys.readouterr().out
    for option in options:
        assert option in summary and option in usage, option
