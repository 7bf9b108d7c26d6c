# Executed notebooks (papermill, parameters passed explicitly) rendered to
# HTML without their input cells (nbconvert --no-input), figures embedded.


rule case_notebook:
    input:
        case="results/{study}/cases/{case}.nc",
        notebook=BASEDIR / "notebooks" / "case.ipynb",
    output:
        notebook="results/{study}/notebooks/cases/{case}.ipynb",
        html=report(
            "results/report/{study}/cases/{case}.html",
            caption="../report/case_page.rst",
            category="{study}",
            subcategory="Cases",
            labels={"case": "{case}"},
        ),
    params:
        parameters=lambda wc, input: {
            "case_file": str(Path(input.case).resolve()),
            "case": wc.case,
            "study": wc.study,
        },
    log:
        "results/{study}/logs/notebooks/{case}.log",
    benchmark:
        "results/{study}/benchmarks/notebooks/{case}.tsv"
    conda:
        "../envs/sph.yaml"
    script:
        "../scripts/render_notebook.py"


rule study_notebook:
    input:
        cases_csv="results/{study}/tables/cases.csv",
        timeseries_csv="results/{study}/tables/timeseries.csv",
        thesis_csv="results/{study}/tables/thesis_comparison.csv",
        notebook=BASEDIR / "notebooks" / "study.ipynb",
    output:
        notebook="results/{study}/notebooks/study.ipynb",
        html=report(
            "results/report/{study}/study.html",
            caption="../report/study_page.rst",
            category="{study}",
            subcategory="Study",
        ),
    params:
        parameters=lambda wc, input: {
            "study": wc.study,
            "cases_csv": str(Path(input.cases_csv).resolve()),
            "timeseries_csv": str(Path(input.timeseries_csv).resolve()),
            "thesis_csv": str(Path(input.thesis_csv).resolve()),
        },
    log:
        "results/{study}/logs/notebooks/study.log",
    benchmark:
        "results/{study}/benchmarks/notebooks/study.tsv"
    conda:
        "../envs/sph.yaml"
    script:
        "../scripts/render_notebook.py"
