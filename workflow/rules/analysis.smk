# Analysis pages of the speed/accuracy, stability and lean-scene studies
# (config/extended.yaml) and their summary on the landing page.  A study
# feeds a page through its `analysis:` option (several studies may feed one
# page; the pages split their tables by scene).  Each rule is active only
# when some study declares its analysis, so the default config (thesis study
# only) builds exactly what it did before.  Logic: sph/study/ (config.py
# says which studies feed which page; analysis.py, lean.py, sentences.py,
# pages.py build them).
#
#   analysis: tradeoff   -> results/report/tradeoff/analysis.html
#   analysis: stability  -> results/report/extremes/analysis.html  (one axis per study)
#   analysis: lean       -> results/report/lean/analysis.html
#   any of them          -> results/report/sections/speed_accuracy.html (landing page)

TRADEOFF = study_lib.analysis_studies(STUDIES, "tradeoff")
STABILITY = study_lib.analysis_studies(STUDIES, "stability")
STABILITY_AXES = study_lib.stability_axes(STUDIES)
LEAN_INPUTS = study_lib.lean_inputs(STUDIES, CASES)
LEAN_FILES = study_lib.lean_files(LEAN_INPUTS)


LANDING_SECTIONS = (
    ["results/report/sections/speed_accuracy.html"] if TRADEOFF or STABILITY or LEAN_FILES else []
)


if TRADEOFF:

    rule tradeoff_analysis:
        input:
            cases=list(cases_tables(TRADEOFF).values()),
            notebook=BASEDIR / "notebooks" / "tradeoff.ipynb",
        output:
            notebook="results/analysis/notebooks/tradeoff.ipynb",
            html=report("results/report/tradeoff/analysis.html",
                        caption="../report/study_page.rst", category="tradeoff",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"studies": resolved(cases_tables(TRADEOFF))},
        log:
            "results/analysis/logs/tradeoff.log",
        benchmark:
            "results/analysis/benchmarks/tradeoff.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"


if STABILITY:

    rule stability_analysis:
        input:
            cases=list(cases_tables(STABILITY).values()),
            notebook=BASEDIR / "notebooks" / "extremes.ipynb",
        output:
            notebook="results/analysis/notebooks/extremes.ipynb",
            html=report("results/report/extremes/analysis.html",
                        caption="../report/study_page.rst", category="extremes",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {
                "studies": resolved(cases_tables(STABILITY)),
                "axes": STABILITY_AXES,
            },
        log:
            "results/analysis/logs/extremes.log",
        benchmark:
            "results/analysis/benchmarks/extremes.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"


if LEAN_FILES:

    rule lean_analysis:
        input:
            cases=LEAN_FILES,
            notebook=BASEDIR / "notebooks" / "lean.ipynb",
        output:
            notebook="results/analysis/notebooks/lean.ipynb",
            html=report("results/report/lean/analysis.html",
                        caption="../report/study_page.rst", category="lean",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: resolved(LEAN_INPUTS),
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
            tradeoff=list(cases_tables(TRADEOFF).values()),
            stability=list(cases_tables(STABILITY).values()),
            lean=LEAN_FILES,
            pages=(["results/report/tradeoff/analysis.html"] if TRADEOFF else [])
            + (["results/report/extremes/analysis.html"] if STABILITY else [])
            + (["results/report/lean/analysis.html"] if LEAN_FILES else []),
        output:
            LANDING_SECTIONS[0],
        params:
            tradeoff=cases_tables(TRADEOFF),
            stability=cases_tables(STABILITY),
            axes=STABILITY_AXES,
            lean=LEAN_INPUTS,
        log:
            "results/analysis/logs/speed_accuracy_section.log",
        benchmark:
            "results/analysis/benchmarks/speed_accuracy_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/speed_accuracy_section.py"


# Planar channel against round pipe (studies with `analysis: scenes`).
SCENE_STUDIES = study_lib.analysis_studies(STUDIES, "scenes")
SCENE_CASES = {case: f"results/{study}/cases/{case}.nc" for study in SCENE_STUDIES
               for case in CASES[study]}


if SCENE_STUDIES:

    rule channel_pipe_analysis:
        input:
            cases=list(SCENE_CASES.values()),
            notebook=BASEDIR / "notebooks" / "channel_pipe.ipynb",
        output:
            notebook="results/analysis/notebooks/channel_pipe.ipynb",
            html=report("results/report/channel_pipe/analysis.html",
                        caption="../report/study_page.rst", category="channel_pipe",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"case_files": resolved(SCENE_CASES),
                                          "studies": SCENE_STUDIES},
        log:
            "results/analysis/logs/channel_pipe.log",
        benchmark:
            "results/analysis/benchmarks/channel_pipe.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"

    rule channel_pipe_section:
        input:
            cases=list(SCENE_CASES.values()),
            page="results/report/channel_pipe/analysis.html",
        output:
            "results/report/sections/channel_pipe.html",
        params:
            case_files=SCENE_CASES,
        log:
            "results/analysis/logs/channel_pipe_section.log",
        benchmark:
            "results/analysis/benchmarks/channel_pipe_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/channel_pipe_section.py"

    LANDING_SECTIONS.append("results/report/sections/channel_pipe.html")


# Pulsatile (Womersley) flow (studies with `analysis: pulsatile`); the case files are keyed
# study/case, since the per-alpha studies share case names.
PULSATILE_STUDIES = study_lib.analysis_studies(STUDIES, "pulsatile")
PULSATILE_CASES = {f"{study}/{case}": f"results/{study}/cases/{case}.nc"
                   for study in PULSATILE_STUDIES for case in CASES[study]}


if PULSATILE_STUDIES:

    rule pulsatile_analysis:
        input:
            cases=list(PULSATILE_CASES.values()),
            notebook=BASEDIR / "notebooks" / "pulsatile.ipynb",
        output:
            notebook="results/analysis/notebooks/pulsatile.ipynb",
            html=report("results/report/pulsatile/analysis.html",
                        caption="../report/study_page.rst", category="pulsatile",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"case_files": resolved(PULSATILE_CASES),
                                          "studies": PULSATILE_STUDIES},
        log:
            "results/analysis/logs/pulsatile.log",
        benchmark:
            "results/analysis/benchmarks/pulsatile.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"

    rule pulsatile_section:
        input:
            cases=list(PULSATILE_CASES.values()),
            page="results/report/pulsatile/analysis.html",
        output:
            "results/report/sections/pulsatile.html",
        params:
            case_files=PULSATILE_CASES,
        log:
            "results/analysis/logs/pulsatile_section.log",
        benchmark:
            "results/analysis/benchmarks/pulsatile_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/pulsatile_section.py"

    LANDING_SECTIONS.append("results/report/sections/pulsatile.html")


# The open duct (studies with `analysis: open`): Hagen-Poiseuille, development length,
# health of the open ends and their cost; case files keyed study/case.
OPEN_STUDIES = study_lib.analysis_studies(STUDIES, "open")
OPEN_CASES = {f"{study}/{case}": f"results/{study}/cases/{case}.nc"
              for study in OPEN_STUDIES for case in CASES[study]}


if OPEN_STUDIES:

    rule open_table:
        input:
            cases=list(OPEN_CASES.values()),
        output:
            table="results/analysis/tables/open.csv",
            references="results/analysis/tables/open_flat_inlet.npz",
        params:
            case_files=OPEN_CASES,
        log:
            "results/analysis/logs/open_table.log",
        benchmark:
            "results/analysis/benchmarks/open_table.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/open_table.py"

    rule open_analysis:
        input:
            cases=list(OPEN_CASES.values()),
            table="results/analysis/tables/open.csv",
            references="results/analysis/tables/open_flat_inlet.npz",
            notebook=BASEDIR / "notebooks" / "open.ipynb",
        output:
            notebook="results/analysis/notebooks/open.ipynb",
            html=report("results/report/open/analysis.html",
                        caption="../report/study_page.rst", category="open",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"case_files": resolved(OPEN_CASES),
                                          "table_csv": str(Path(input.table).resolve()),
                                          "references": str(Path(input.references).resolve()),
                                          "studies": OPEN_STUDIES},
        log:
            "results/analysis/logs/open.log",
        benchmark:
            "results/analysis/benchmarks/open.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/render_notebook.py"

    rule open_section:
        input:
            table="results/analysis/tables/open.csv",
            page="results/report/open/analysis.html",
        output:
            "results/report/sections/open.html",
        log:
            "results/analysis/logs/open_section.log",
        benchmark:
            "results/analysis/benchmarks/open_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/open_section.py"

    LANDING_SECTIONS.append("results/report/sections/open.html")
