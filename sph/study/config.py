"""Study configs: the schema, checking, expansion of studies into cases, the
config and solver digests, and which studies feed which analysis page.

A *study* in the config is ``{grid: {param: [values...]}, fixed: {param: value}}``
plus per-study options; its *cases* are the product of the grid lists, each
completed with the fixed parameters and checked by :func:`sph.params.validate`.
A study's ``analysis`` option declares the analysis page it feeds (several
studies may feed one page); see :func:`analysis_studies`.

Everything here is tested in tests/test_study.py.
"""
from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from sph import budget as sph_budget
from sph import params as sph_params

#: The analysis pages a study can feed (its ``analysis`` option).
ANALYSES = ("tradeoff", "stability", "lean", "scenes", "pulsatile", "open")
#: Grid keys that do not count as the swept axis of a stability study.
STABILITY_NON_AXES = ("kernel", "scene")
#: Parameters that are per-study options rather than grid/fixed values.
STUDY_OPTIONS = {
    "description": {"type": "string", "description": "one line on what the study is for"},
    "threads": {"type": "integer", "minimum": 1, "maximum": 256, "default": 1,
                "description": "threads per simulation job (handed to sph as `threads`)"},
    "compare_with_thesis": {"type": "boolean", "default": False,
                            "description": "rebuild the thesis's Tables 5 and 6 from this study"},
    "case_notebooks": {"type": "boolean", "default": True,
                       "description": "render one case notebook per case"},
    "study_notebook": {"type": "boolean", "default": True,
                       "description": "render the study's own notebook (its tables and "
                                      "figures; off where an analysis page shows the study)"},
    "analysis": {"type": "string", "enum": list(ANALYSES),
                 "description": "the analysis page this study feeds: tradeoff (speed "
                                "against accuracy), stability (one axis of the stability "
                                "map: grid = kernel x that axis), lean (segment length, "
                                "fixed h against the thesis grid), scenes (planar "
                                "channel against round pipe: grid with scene poiseuille "
                                "and pipe) or pulsatile (Womersley flow: particles per "
                                "Stokes layer, cost, the quasi-steady model, against alpha) "
                                "or open (the open duct: Hagen-Poiseuille, development "
                                "length, health of the ends, cost against the periodic "
                                "segment)"},
}
#: sph parameters the config may not set in grid/fixed (they are study options).
RESERVED_PARAMETERS = ("threads",)
STUDY_NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_-]*$"


class ConfigError(ValueError):
    """The pipeline config is invalid; the message names study, key and value."""


# --------------------------------------------------------------------------- naming
def format_value(value: Any) -> str:
    """Short, stable text for a parameter value inside a file name."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(int(value)) if value.is_integer() and abs(value) >= 1 else repr(value)
    return str(value)


def case_name(grid_values: Mapping[str, Any]) -> str:
    """Readable case name, ``kernel=gaussian_particles=900_diameter=0.001``."""
    return "_".join(f"{key}={format_value(value)}" for key, value in grid_values.items())


# --------------------------------------------------------------------------- schema
def config_schema() -> dict[str, Any]:
    """JSON schema of the whole pipeline config, with the per-case parameter
    part generated from :func:`sph.params.json_schema` (so the two agree)."""
    case = sph_params.json_schema()
    parameter_props = {name: {k: v for k, v in prop.items() if k != "default"}
                       for name, prop in case["properties"].items()
                       if name not in RESERVED_PARAMETERS}
    grid_props = {name: {"type": "array", "minItems": 1, "uniqueItems": True,
                         "items": prop, "description": "values to sweep: " + prop["description"]}
                  for name, prop in parameter_props.items()}
    study = {
        "type": "object",
        "description": "one study: the product of the grid lists, plus the fixed parameters",
        "properties": {
            "grid": {"type": "object", "properties": grid_props, "additionalProperties": False,
                     "minProperties": 1},
            "fixed": {"type": "object", "properties": parameter_props,
                      "additionalProperties": False, "default": {}},
            **STUDY_OPTIONS,
        },
        "required": ["grid"],
        "additionalProperties": False,
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "description": "Config of the SPH study pipeline (generated by "
                       "`python -m sph.study schema`; do not edit by hand)",
        "type": "object",
        "properties": {
            "studies": {"type": "object", "minProperties": 1,
                        "patternProperties": {STUDY_NAME_PATTERN: study},
                        "additionalProperties": False},
            "thesis_reference": {"type": "string", "default": "config/thesis_reference.yaml",
                                 "description": "YAML file with the thesis's Tables 5 and 6"},
            "max_memory_mb": {"type": ["number", "null"], "exclusiveMinimum": 0,
                              "description": "memory per simulation job that cases are planned "
                                             "for (absent: this machine's; see README)"},
        },
        "required": ["studies"],
        "additionalProperties": False,
    }


def _key_text(path: Iterable[Any]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _schema_messages(config: Mapping[str, Any], schema: Mapping[str, Any]) -> list[str]:
    import jsonschema

    messages = []
    validator = jsonschema.Draft202012Validator(schema)
    for error in sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.path))):
        path = list(error.absolute_path)
        where = ""
        if len(path) >= 2 and path[0] == "studies":
            where, path = f"study '{path[1]}': ", path[2:]
        if error.validator == "additionalProperties" or (
                error.validator == "patternProperties"):
            known = set(error.schema.get("properties", {}))
            pattern = next(iter(error.schema.get("patternProperties", {})), None)
            for extra in sorted(k for k in error.instance if k not in known
                                and not (pattern and re.match(pattern, str(k)))):
                hint = difflib.get_close_matches(str(extra), sorted(known), n=1)
                if extra in RESERVED_PARAMETERS:
                    hint = []
                    known = {f"{extra} (as a study option, next to grid and fixed)"}
                key = _key_text([*path, extra])
                if error.validator == "additionalProperties" and pattern:
                    what = (f"study name '{extra}' is not allowed "
                            f"(must match {pattern})")
                    messages.append(f"{where}key '{key}': {what}")
                    continue
                messages.append(
                    f"{where}unknown key '{key}' (value {error.instance[extra]!r})"
                    + (f"; did you mean '{hint[0]}'?" if hint else "")
                    + (f"; known keys: {', '.join(sorted(known))}" if known and not hint else ""))
            continue
        key = _key_text(path) or "<top level>"
        detail = error.message
        if isinstance(error.instance, str) and error.validator == "type" and (
                "number" in str(error.validator_value)):
            detail += " (YAML reads 1e-3 as text: write 1.0e-3)"
        messages.append(f"{where}key '{key}' has value {error.instance!r}: {detail}")
    return messages


def check_config(config: Mapping[str, Any], schema: Mapping[str, Any] | None = None,
                 files: Iterable[str | Path] = ()) -> None:
    """Check the config against the schema (every problem reported, each naming
    study, key and value) and check every expanded case with sph.params.validate.
    ``files`` are the config files it was read from (Snakemake's
    ``workflow.configfiles``): read again, a key given twice in one mapping is refused
    (Snakemake keeps the last value without a word).

    Raises ConfigError.
    """
    schema = schema if schema is not None else config_schema()
    messages = [*_duplicate_key_messages(files), *_schema_messages(config, schema)]
    if not messages:
        for study, spec in config["studies"].items():
            both = sorted(set(spec["grid"]) & set(spec.get("fixed", {})))
            for key in both:
                messages.append(f"study '{study}': key '{key}' is in both grid and fixed "
                                f"(values {spec['grid'][key]!r} and {spec['fixed'][key]!r}); "
                                "set it in one place")
            if both:
                continue
            analysis_problems = _analysis_messages(study, spec)
            messages.extend(analysis_problems)
            if analysis_problems:
                continue
            for name, case in expand_study(spec).items():
                try:
                    check_case(case, sph_budget.pipeline_limit_mb(config))
                except sph_params.ParameterError as error:
                    key = (f"grid.{error.name}" if error.name in spec["grid"] else
                           f"fixed.{error.name}" if error.name in spec.get("fixed", {}) else
                           f"{error.name}' (its default, not set in the config")
                    messages.append(f"study '{study}', case '{name}': key '{key}' has value "
                                    f"{error.value!r}: allowed: {error.allowed}")
                    break
    if messages:
        raise ConfigError("invalid pipeline config:\n  " + "\n  ".join(messages))


def _duplicate_key_messages(files: Iterable[str | Path]) -> list[str]:
    from sph.cli import DuplicateKeyError, safe_load_unique

    messages = []
    for path in files:
        try:
            safe_load_unique(Path(path).read_text(encoding="utf-8"))
        except DuplicateKeyError as error:
            messages.append(f"config file '{path}': key {error.key!r} is given twice in one "
                            f"mapping (lines {error.lines[0]} and {error.lines[1]}); give it "
                            "once")
        except (OSError, yaml.YAMLError):  # Snakemake has read it: not ours to judge
            pass
    return messages


def check_case(case: Mapping[str, Any], max_memory_mb: float | None = None) -> dict[str, Any]:
    """Check one case as the solver will: sph.params.validate, then the
    solver's cheap planning step (sph.plan: e.g. a segment too short for the
    kernel support, too many steps or too much work), then its memory estimate
    against ``max_memory_mb`` (None: this machine's memory; sph.budget), without
    simulating. Raises sph.params.ParameterError."""
    from sph import plan

    return sph_budget.check_feasible(plan(dict(case)), max_memory_mb)["params"]


def estimated_work(case: Mapping[str, Any]) -> float:
    """Pair interactions over the whole run (force passes x pairs per pass, from
    sph.plan and sph.budget.pair_passes): a cheap measure of how long a case takes, 0 if unknown."""
    from sph import plan

    try:
        info = plan(dict(case))
    except sph_params.ParameterError:  # refused by the config check anyway
        return 0.0
    return sph_budget.pair_passes(info) * float(info.get("estimated_pair_interactions", 0))


# --------------------------------------------------------------------------- expansion
def expand_study(study: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Case name -> the parameters handed to sph (grid values plus fixed), in
    grid order (first grid key varies slowest)."""
    grid = study["grid"]
    fixed = dict(study.get("fixed") or {})
    cases = {}
    for values in itertools.product(*grid.values()):
        point = dict(zip(grid, values))
        cases[case_name(point)] = {**point, **fixed}
    return cases


def expand_config(config: Mapping[str, Any]) -> dict[str, dict[str, dict[str, Any]]]:
    """Study -> case name -> parameters, for every study in the config."""
    return {study: expand_study(spec) for study, spec in config["studies"].items()}


def config_digest(config: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON of the config (first 16 hex digits)."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def source_digest(paths: Iterable[str | Path], root: str | Path | None = None) -> str:
    """sha256 (16 hex digits) of the names and contents of source files; a
    file is named by its path relative to ``root`` (by its file name if no
    root is given), so that the same name in two folders does not collide."""
    digest = hashlib.sha256()
    for path in sorted(Path(p) for p in paths):
        name = path.relative_to(root).as_posix() if root is not None else path.name
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


#: The pipeline-side subpackage of sph (this one): its edits do not change results.
PIPELINE_SUBPACKAGE = Path(__file__).resolve().parent.name


def solver_sources(package_dir: str | Path) -> list[Path]:
    """Every .py file of the sph package at ``package_dir``, in subpackages
    too, except those of the pipeline-side subpackage sph/study/ (and of
    hidden folders such as .ipynb_checkpoints)."""
    package_dir = Path(package_dir)
    sources = []
    for path in package_dir.rglob("*.py"):
        parts = path.relative_to(package_dir).parts
        if parts[0] == PIPELINE_SUBPACKAGE or any(p.startswith(".") for p in parts):
            continue
        sources.append(path)
    return sorted(sources)


def solver_digest(package_dir: str | Path) -> str:
    """Digest of the solver's sources (:func:`solver_sources`): a parameter of
    every simulation job, so editing the solver reruns the simulations while
    editing the pipeline side (tables, figures, pages) does not."""
    return source_digest(solver_sources(package_dir), root=package_dir)


# --------------------------------------------------------------------------- analyses
def analysis_studies(studies: Mapping[str, Mapping], kind: str) -> list[str]:
    """The studies (config order) whose ``analysis`` option is ``kind``."""
    if kind not in ANALYSES:
        raise ValueError(f"unknown analysis {kind!r}; known: {', '.join(ANALYSES)}")
    return [name for name, spec in studies.items() if spec.get("analysis") == kind]


def _stability_keys(spec: Mapping[str, Any]) -> list[str]:
    return [key for key in spec["grid"] if key not in STABILITY_NON_AXES]


def stability_axes(studies: Mapping[str, Mapping]) -> dict[str, str]:
    """Stability study -> the column it sweeps (its grid key beside kernel and
    scene; v0 shown as the Reynolds number, which the case table carries)."""
    axes = {}
    for name in analysis_studies(studies, "stability"):
        keys = _stability_keys(studies[name])
        axes[name] = {"v0": "reynolds"}.get(keys[0], keys[0]) if keys else "kernel"
    return axes


#: Grid key -> the part of the lean page a lean study feeds.
LEAN_ROLES = {"length_ratio": "length", "diameter": "scale"}


def lean_inputs(studies: Mapping[str, Mapping], cases: Mapping[str, Mapping[str, Mapping]],
                results: str = "results") -> dict[str, Any]:
    """What the lean page reads, from the ``lean`` studies: ``length`` (study
    -> cases.csv of those sweeping length_ratio: long against short segment),
    ``scale`` (those sweeping diameter: the thesis's scale effect, fixed h
    against h proportional to dx) and ``snapshot_case`` (the longest-segment
    case file of the first length study, for the snapshot-size measurement).
    Empty when the config has no lean study."""
    lean = analysis_studies(studies, "lean")
    if not lean:
        return {}
    inputs: dict[str, Any] = {role: {} for role in LEAN_ROLES.values()}
    for name in lean:
        for key, role in LEAN_ROLES.items():
            if key in studies[name]["grid"]:
                inputs[role][name] = f"{results}/{name}/tables/cases.csv"
    if inputs["length"]:
        first = next(iter(inputs["length"]))
        names = list(cases[first])
        longest = max(names, key=lambda n: float(cases[first][n].get("length_ratio", 0)))
        inputs["snapshot_case"] = f"{results}/{first}/cases/{longest}.nc"
    return inputs


def lean_files(inputs: Mapping[str, Any]) -> list[str]:
    """Every file named in :func:`lean_inputs` (the lean rules' input)."""
    files = [path for role in LEAN_ROLES.values() for path in inputs.get(role, {}).values()]
    if inputs.get("snapshot_case"):
        files.append(inputs["snapshot_case"])
    return list(dict.fromkeys(files))


def _analysis_messages(study: str, spec: Mapping[str, Any]) -> list[str]:
    kind = spec.get("analysis")
    if kind == "stability" and len(_stability_keys(spec)) > 1:
        return [f"study '{study}': key 'analysis' has value 'stability': a stability study "
                f"sweeps one axis beside kernel (and scene), its grid has "
                f"{', '.join(_stability_keys(spec))}; make one study per axis"]
    if kind == "lean" and not set(LEAN_ROLES) & set(spec["grid"]):
        return [f"study '{study}': key 'analysis' has value 'lean': a lean study sweeps "
                f"{' or '.join(LEAN_ROLES)} in its grid (it has "
                f"{', '.join(spec['grid'])}), else the lean page has nothing to compare"]
    return []


class _NoAliasDumper(yaml.SafeDumper):
    def ignore_aliases(self, data):  # noqa: D102 - write repeated parts out in full
        return True


def schema_yaml() -> str:
    """The config schema as the YAML text committed in workflow/schemas/."""
    return yaml.dump(config_schema(), Dumper=_NoAliasDumper, sort_keys=False, width=100)


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m sph.study")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("schema", help="print the pipeline config schema (YAML)")
    args = parser.parse_args(argv)
    if args.command == "schema":
        print(schema_yaml(), end="")
    return 0

