# Analysis pages of the speed/accuracy, stability and lean-scene studies
# (config/extended.yaml) and their summary on the landing page.  Each rule
# is active only when its studies are in the config, so the default config
# (thesis study only) builds exactly what it did before.  Logic: sph/analysis.py.
#
#   tradeoff       -> results/report/tradeoff/analysis.html
#   extremes_*     -> results/report/extremes/analysis.html  (one axis per study)
#   lean_length, lean_fixed_h (+ thesis) -> results/report/lean/analysis.html
#   all present    -> results/report/sections/speed_accuracy.html (landing page)

import sph.analysis as analysis_lib

EXTREMES = analysis_lib.extremes_studies(STUDIES)
EXTREMES_AXES = analysis_lib.extremes_axes(STUDIES)
HAS_TRADEOFF = "tradeoff" in STUDIES
HAS_LEAN = "lean_length" in STUDIES
LEAN_INPUTS = analysis_lib.lean_inputs(STUDIES, CASES)


LANDING_SECTIONS = (
    ["results/report/sections/speed_accuracy.html"] if HAS_TRADEOFF or EXTREMES or HAS_LEAN else []
)


if HAS_TRADEOFF:

    rule tradeoff_analysis:
        input:
            cases_csv="results/tradeoff/tables/cases.csv",
            notebook=BASEDIR / "notebooks" / "tradeoff.ipynb",
        output:
            notebook="results/analysis/notebooks/tradeoff.ipynb",
            html=report("results/report/tradeoff/analysis.html",
                        caption="../report/study_page.rst", category="tradeoff",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"cases_csv": str(Path(input.cases_csv).resolve())},
        log:
            "results/analysis/logs/tradeoff.log",
        benchmark:
            "results/analysis/benchmarks/tradeoff.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"


if EXTREMES:

    rule extremes_analysis:
        input:
            cases=expand("results/{study}/tables/cases.csv", study=EXTREMES),
            notebook=BASEDIR / "notebooks" / "extremes.ipynb",
        output:
            notebook="results/analysis/notebooks/extremes.ipynb",
            html=report("results/report/extremes/analysis.html",
                        caption="../report/study_page.rst", category="extremes",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {
                "studies": {s: str(Path(f"results/{s}/tables/cases.csv").resolve()) for s in EXTREMES},
                "axes": EXTREMES_AXES,
            },
        log:
            "results/analysis/logs/extremes.log",
        benchmark:
            "results/analysis/benchmarks/extremes.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"


if HAS_LEAN:

    rule lean_analysis:
        input:
            **LEAN_INPUTS,
            notebook=BASEDIR / "notebooks" / "lean.ipynb",
        output:
            notebook="results/analysis/notebooks/lean.ipynb",
            html=report("results/report/lean/analysis.html",
                        caption="../report/study_page.rst", category="lean",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {k: str(Path(v).resolve()) for k, v in LEAN_INPUTS.items()},
        log:
            "results/analysis/logs/lean.log",
        benchmark:
            "results/analysis/benchmarks/lean.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"


if LANDING_SECTIONS:

    rule speed_accuracy_section:
        input:
            tradeoff="results/tradeoff/tables/cases.csv" if HAS_TRADEOFF else [],
            extremes=expand("results/{study}/tables/cases.csv", study=EXTREMES),
            lean=list(LEAN_INPUTS.values()),
            pages=(["results/report/tradeoff/analysis.html"] if HAS_TRADEOFF else [])
            + (["results/report/extremes/analysis.html"] if EXTREMES else [])
            + (["results/report/lean/analysis.html"] if HAS_LEAN else []),
        output:
            LANDING_SECTIONS[0],
        params:
            extremes={s: f"results/{s}/tables/cases.csv" for s in EXTREMES},
            axes=EXTREMES_AXES,
            lean=LEAN_INPUTS,
        log:
            "results/analysis/logs/speed_accuracy_section.log",
        benchmark:
            "results/analysis/benchmarks/speed_accuracy_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/speed_accuracy_section.py"
