# Tiny study for the Slurm executor test (tests/slurm/run_slurm_test.sh):
# two short cases, a second each, run once locally and once through Slurm.
# Used with --configfile ... --replace-workflow-config, so it replaces
# config/config.yaml instead of being merged into it.
thesis_reference: config/thesis_reference.yaml
studies:
  slurmtiny:
    description: "Two tiny cases: the Slurm run must give the same data as a local run"
    grid:
      kernel: [quintic, gaussian]
    fixed:
      particles: 100
      t_end: 0.05
      output_interval: 0.01
      length_ratio: 3
    threads: 1
    compare_with_thesis: false
    case_notebooks: false
