# Config checking and expansion of studies into cases; helpers for the rules.
# The logic lives in sph/study/config.py (tested); this file only wires it in.

import importlib.util
from pathlib import Path

from snakemake.utils import validate

import sph.study as study_lib

# 1) Our own pass over the schema first: it reports every problem with the
#    study, the key and the value, and a key given twice in a config file (read
#    again: Snakemake keeps the last value); 2) Snakemake's validate (fills
#    defaults); 3) inside check_config every expanded case also went through
#    sph.params.validate, so schema and solver cannot disagree.
study_lib.check_config(config, files=workflow.configfiles)


validate(config, "../schemas/config.schema.yaml")


STUDIES = config["studies"]
CASES = study_lib.expand_config(config)  # study -> case name -> sph parameters
BASEDIR = Path(workflow.basedir)


wildcard_constraints:
    study="|".join(STUDIES),
    case="[^/]+",


def in_workflow(path):
    """A path from the config: as given if it exists from the working
    directory (or is absolute), else relative to the Snakefile's directory."""
    path = Path(path)
    return str(path if path.is_absolute() or path.exists() else BASEDIR / path)


# Editing the solver reruns the simulations: a digest of the solver's sources
# is a parameter of every simulation job (Snakemake reruns a job whose params
# changed).  Content, not modification time, so a checkout or touch does not
# rerun anything.  Every .py source of the sph package counts, subpackages
# included, except the pipeline side under sph/study/ (tables, analyses,
# figures, report, resource requests), which does not change results.
SPH_PACKAGE = Path(importlib.util.find_spec("sph").submodule_search_locations[0])
SOLVER_DIGEST = study_lib.solver_digest(SPH_PACKAGE)


try:  # per-case memory and wall time for a batch scheduler
    from sph.study.resources import estimate_resources
except ImportError:  # sph/study/resources.py not there: blanket requests
    estimate_resources = None
FALLBACK_RESOURCES = {"mem_mb": 2000, "runtime": 60}


def case_params(wildcards):
    """The sph parameters of one case."""
    return CASES[wildcards.study][wildcards.case]


def case_resource(name):
    def request(wildcards, attempt):
        if estimate_resources is None:
            return FALLBACK_RESOURCES[name] * attempt
        params = dict(case_params(wildcards), threads=study_threads(wildcards))
        return int(estimate_resources(params, attempt)[name])

    return request


def case_priority(wildcards):
    """Longest cases first (Snakemake runs higher priority first), so that on
    a few cores the slowest case does not start last and run alone."""
    return int(study_lib.estimated_work(case_params(wildcards)) // 1e6)


def study_threads(wildcards):
    return STUDIES[wildcards.study].get("threads", 1)


def case_files(wildcards):
    return expand(
        "results/{study}/cases/{case}.nc", study=wildcards.study, case=CASES[wildcards.study]
    )


def grid_keys(study):
    return list(STUDIES[study]["grid"])


def thesis_reference(study):
    if STUDIES[study].get("compare_with_thesis", False):
        return in_workflow(config.get("thesis_reference", "config/thesis_reference.yaml"))
    return []


def study_pages(studies):
    return [f"results/report/{study}/study.html" for study in studies
            if STUDIES[study].get("study_notebook", True)]


def case_pages(study):
    if not STUDIES[study].get("case_notebooks", True):
        return []
    return expand("results/report/{study}/cases/{case}.html", study=study, case=CASES[study])


def cases_tables(studies):
    """Study -> its cases.csv, for the studies given (analysis pages)."""
    return {s: f"results/{s}/tables/cases.csv" for s in studies}


def resolved(inputs):
    """The same nested mapping with every path absolute (papermill parameters of the analysis pages)."""
    if isinstance(inputs, dict):
        return {k: resolved(v) for k, v in inputs.items()}
    return str(Path(inputs).resolve())
