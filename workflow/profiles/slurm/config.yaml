# Run the SPH study pipeline on a Slurm cluster (snakemake-executor-plugin-slurm).
#
#   pip install -e '.[pipeline,slurm]'
#   snakemake --workflow-profile workflow/profiles/slurm \
#       --default-resources slurm_partition=NAME slurm_account=NAME   # if your site needs them
#
# Start it on a login node inside tmux/screen: Snakemake stays up, submits one
# Slurm job per simulation case and one per table/notebook/page, and follows
# them with sacct (clusters without an accounting database: add
# `--slurm-status-command squeue`; that needs MinJobAge >= 3 x the status
# check interval below).
#
# Requests per job:
# * simulate_case: memory and wall time come from the rule itself, per case, via
#   sph.study.resources.estimate_resources (they grow with particles and steps, and
#   double on the retry); cpus-per-task = the study's `threads` option.
# * the other rules: set-resources below (a rule absent from the run is ignored).
# * cases are planned (and refused by the config check) for max_memory_mb per job:
#   give it with `--config max_memory_mb=64000` or in the config (see README).
# This profile deliberately sets no `default-resources`, so that a site profile's
# (`--profile mysite`) or the command line's default-resources (partition,
# account, ...) still apply: a workflow profile replaces, key by key, the same
# keys of a --profile, and the command line replaces both.

executor: slurm

# at most this many Slurm jobs queued or running at once
jobs: 100
# submit at most 10 jobs per second and query states at most once a second
# (be gentle with slurmctld)
max-jobs-per-timespan: 10/1s
max-status-checks-per-second: 1

# an output written on a compute node may take a while to appear on the
# login node's view of a shared file system
latency-wait: 60

# a job that hit its memory or time limit is resubmitted once; simulate_case's
# requests scale with the attempt number, so the retry asks for twice as much
retries: 1

rerun-incomplete: true
keep-going: true
printshellcmds: true
show-failed-logs: true

set-resources:
  aggregate_study: # reads every case file of a study
    mem_mb: 4000
    runtime: 30
  case_notebook: # papermill + a Jupyter kernel + nbconvert
    mem_mb: 3000
    runtime: 20
  study_notebook:
    mem_mb: 4000
    runtime: 30
  landing_page:
    mem_mb: 1000
    runtime: 10
  # analysis pages (active only when some study declares that analysis)
  tradeoff_analysis:
    mem_mb: 4000
    runtime: 30
  stability_analysis:
    mem_mb: 4000
    runtime: 30
  lean_analysis:
    mem_mb: 4000
    runtime: 30
  speed_accuracy_section:
    mem_mb: 1000
    runtime: 10

# the executor's own settings
slurm-init-seconds-before-status-checks: 20
slurm-logdir: .snakemake/slurm_logs
