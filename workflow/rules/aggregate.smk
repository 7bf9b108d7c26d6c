# Per study: the case table, the long time-series table, both as netCDF too,
# and the thesis's Tables 5 and 6 beside ours.


rule aggregate_study:
    input:
        cases=case_files,
        thesis_reference=lambda wc: thesis_reference(wc.study),
    output:
        cases_csv=report(
            "results/{study}/tables/cases.csv",
            caption="../report/cases_table.rst",
            category="{study}",
            subcategory="Tables",
        ),
        timeseries_csv="results/{study}/tables/timeseries.csv",
        study_nc="results/{study}/tables/study.nc",
        thesis_csv=report(
            "results/{study}/tables/thesis_comparison.csv",
            caption="../report/thesis_comparison.rst",
            category="{study}",
            subcategory="Tables",
        ),
    params:
        grid_keys=lambda wc: grid_keys(wc.study),
        case_names=lambda wc: list(CASES[wc.study]),
    log:
        "results/{study}/logs/aggregate.log",
    benchmark:
        "results/{study}/benchmarks/aggregate.tsv"
    conda:
        "../envs/sph.yaml"
    script:
        "../scripts/aggregate_study.py"
