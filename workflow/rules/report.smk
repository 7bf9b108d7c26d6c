# Landing page results/report/index.html linking every study and case page.


rule landing_page:
    input:
        cases_csv=expand("results/{study}/tables/cases.csv", study=STUDIES),
        thesis_csv=expand("results/{study}/tables/thesis_comparison.csv", study=STUDIES),
        study_pages=study_pages(STUDIES),
        case_pages=[page for study in STUDIES for page in case_pages(study)],
        # HTML fragments of workflow/rules/analysis.smk (none without its studies)
        sections=lambda wc: globals().get("LANDING_SECTIONS", []),
    output:
        report("results/report/index.html", caption="../report/landing_page.rst", category="Overview"),
    params:
        studies=list(STUDIES),
        config=config,
    log:
        "results/logs/landing_page.log",
    benchmark:
        "results/benchmarks/landing_page.tsv"
    conda:
        "../envs/sph.yaml"
    script:
        "../scripts/build_landing_page.py"
