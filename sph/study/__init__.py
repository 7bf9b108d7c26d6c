"""The study pipeline's side of sph: config checking and expansion, study
tables, analyses, figures, pages and cluster requests. Nothing here changes
simulation results, so editing it does not rerun the simulations (see
:func:`solver_digest`).

Modules: :mod:`.config` (schema, checking, expansion, digests, which studies
feed which analysis), :mod:`.tables` (case summaries, aggregation, thesis
comparison), :mod:`.analysis`, :mod:`.lean` and :mod:`.sentences` (numbers
and sentences of the analysis pages), :mod:`.pages` (their figures and the
landing-page section), :mod:`.plotting` (case and study figures),
:mod:`.report` (landing page), :mod:`.resources` (cluster requests).

This package re-exports the config and table API, so
``import sph.study as study_lib; study_lib.check_config(config)`` works; the
other modules are imported by name (``from sph.study import plotting``).
``python -m sph.study schema`` prints the config schema.
"""
from .config import (
    ANALYSES,
    LEAN_ROLES,
    PIPELINE_SUBPACKAGE,
    RESERVED_PARAMETERS,
    STABILITY_NON_AXES,
    STUDY_NAME_PATTERN,
    STUDY_OPTIONS,
    ConfigError,
    analysis_studies,
    case_name,
    check_case,
    check_config,
    config_digest,
    config_schema,
    estimated_work,
    expand_config,
    expand_study,
    format_value,
    lean_files,
    lean_inputs,
    main,
    schema_yaml,
    solver_digest,
    solver_sources,
    source_digest,
    stability_axes,
)
from .tables import (
    METRICS,
    STATUSES,
    aggregate,
    failed_case_dataset,
    load_case,
    load_thesis_reference,
    study_dataset,
    summarize_case,
    thesis_comparison,
    thesis_tables,
    timeseries_rows,
    write_study,
)

__all__ = [
    "ANALYSES", "LEAN_ROLES", "METRICS", "PIPELINE_SUBPACKAGE", "RESERVED_PARAMETERS",
    "STABILITY_NON_AXES", "STATUSES", "STUDY_NAME_PATTERN", "STUDY_OPTIONS", "ConfigError",
    "aggregate", "analysis_studies", "case_name", "check_case", "check_config",
    "config_digest", "config_schema", "estimated_work", "expand_config", "expand_study",
    "failed_case_dataset", "format_value", "lean_files", "lean_inputs", "load_case",
    "load_thesis_reference", "main", "schema_yaml", "solver_digest", "solver_sources",
    "source_digest", "stability_axes", "study_dataset", "summarize_case",
    "thesis_comparison", "thesis_tables", "timeseries_rows", "write_study",
]
