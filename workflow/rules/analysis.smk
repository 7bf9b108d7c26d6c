# Analysis pages of the speed/accuracy, stability and lean-scene studies
# (config/extended.yaml) and their summary on the landing page.  Each rule
# is active only when its studies are in the config, so the default config
# (thesis study only) builds exactly what it did before.  Logic: sph/analysis.py.
#
#   tradeoff       -> results/report/tradeoff/analysis.html
#   extremes_*     -> results/report/extremes/analysis.html  (one axis per study)
#   lean_length, lean_fixed_h (+ thesis) -> results/report/lean/analysis.html
#   all present    -> results/report/sections/speed_accuracy.html (landing page)

EXTREMES = [s for s in STUDIES if s.startswith("extremes_")]
HAS_TRADEOFF = "tradeoff" in STUDIES
HAS_LEAN = "lean_length" in STUDIES


def extremes_axes():
    """Study -> the column it sweeps (the grid key beside kernel; v0 as Re)."""
    axes = {}
    for name in EXTREMES:
        keys = [k for k in STUDIES[name]["grid"] if k != "kernel"]
        axes[name] = {"v0": "reynolds"}.get(keys[0], keys[0]) if keys else "kernel"
    return axes


def study_csv(name):
    return f"results/{name}/tables/cases.csv"


def lean_snapshot_case():
    """A case file of the 3-diameter segment for the snapshot-size measurement."""
    for case, params in CASES["lean_length"].items():
        if params.get("length_ratio") == 3:
            return f"results/lean_length/cases/{case}.nc"
    return f"results/lean_length/cases/{next(iter(CASES['lean_length']))}.nc"


def lean_inputs():
    files = {"lean_length_csv": study_csv("lean_length"), "snapshot_case": lean_snapshot_case()}
    for name in ("lean_fixed_h", "thesis"):
        if name in STUDIES:
            files[f"{name}_csv"] = study_csv(name)
    return files


def abspath(path):
    return str(Path(path).resolve())


LANDING_SECTIONS = (
    ["results/report/sections/speed_accuracy.html"] if HAS_TRADEOFF or EXTREMES or HAS_LEAN else []
)


if HAS_TRADEOFF:

    rule tradeoff_analysis:
        input:
            cases_csv=study_csv("tradeoff"),
            notebook=BASEDIR / "notebooks" / "tradeoff.ipynb",
        output:
            notebook="results/analysis/notebooks/tradeoff.ipynb",
            html=report("results/report/tradeoff/analysis.html",
                        caption="../report/study_page.rst", category="tradeoff",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {"cases_csv": abspath(input.cases_csv)},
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
            cases=[study_csv(s) for s in EXTREMES],
            notebook=BASEDIR / "notebooks" / "extremes.ipynb",
        output:
            notebook="results/analysis/notebooks/extremes.ipynb",
            html=report("results/report/extremes/analysis.html",
                        caption="../report/study_page.rst", category="extremes",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {
                "studies": {s: abspath(study_csv(s)) for s in EXTREMES},
                "axes": extremes_axes(),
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
            **lean_inputs(),
            notebook=BASEDIR / "notebooks" / "lean.ipynb",
        output:
            notebook="results/analysis/notebooks/lean.ipynb",
            html=report("results/report/lean/analysis.html",
                        caption="../report/study_page.rst", category="lean",
                        subcategory="Analysis"),
        params:
            parameters=lambda wc, input: {k: abspath(v) for k, v in lean_inputs().items()},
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
            tradeoff=study_csv("tradeoff") if HAS_TRADEOFF else [],
            extremes=[study_csv(s) for s in EXTREMES],
            lean=list(lean_inputs().values()) if HAS_LEAN else [],
            pages=(["results/report/tradeoff/analysis.html"] if HAS_TRADEOFF else [])
            + (["results/report/extremes/analysis.html"] if EXTREMES else [])
            + (["results/report/lean/analysis.html"] if HAS_LEAN else []),
        output:
            LANDING_SECTIONS[0],
        params:
            extremes={s: study_csv(s) for s in EXTREMES},
            axes=extremes_axes(),
            lean=lean_inputs() if HAS_LEAN else {},
        log:
            "results/analysis/logs/speed_accuracy_section.log",
        benchmark:
            "results/analysis/benchmarks/speed_accuracy_section.tsv"
        conda:
            "../envs/sph.yaml"
        script:
            "../scripts/speed_accuracy_section.py"
