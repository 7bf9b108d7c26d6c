# One job per case: results/{study}/cases/{case}.nc


rule simulate_case:
    output:
        case="results/{study}/cases/{case}.nc",
    params:
        sph_parameters=case_params,
        solver_digest=SOLVER_DIGEST,
    log:
        "results/{study}/logs/simulate/{case}.log",
    benchmark:
        "results/{study}/benchmarks/simulate/{case}.tsv"
    threads: study_threads
    priority: case_priority
    resources:
        mem_mb=case_resource("mem_mb"),
        runtime=case_resource("runtime"),
    conda:
        "../envs/sph.yaml"
    script:
        "../scripts/simulate_case.py"
