# Run the SPH study pipeline on a Slurm cluster (snakemake-executor-plugin-slurm).
#
#   pip install -e '.[pipeline,slurm]'
#   snakemake --workflow-profile workflow/profiles/slurm
#
# Run it from a login node, inside tmux/screen: Snakemake stays up and submits
# one Slurm job per simulation case. Cheap aggregation rules run on the login
# node when the pipeline lists them in `localrules:`.
#
# Per-case memory and wall time are not set here: the simulate rule asks
# sph.resources.estimate_resources() for each case (more particles and more
# steps ask for more), and threads come from the study's `threads` option
# (they become --cpus-per-task). The values below are defaults for every other
# rule and a fallback.
#
# Site-specific settings belong on the command line or in your own --profile:
#   partition / account:  --default-resources slurm_partition=NAME slurm_account=NAME
#                         (that replaces the whole default-resources list below, so
#                         repeat mem_mb and runtime) or export SBATCH_PARTITION /
#                         SBATCH_ACCOUNT before starting Snakemake;
#   no accounting DB:     --slurm-status-command squeue (needs MinJobAge >= 3 x
#                         the status-check interval below).
# Settings given here override the same keys of a --profile; command-line
# options override both.

executor: slurm

# at most this many Slurm jobs queued or running at once
jobs: 100
# submit at most this many jobs per second (be nice to slurmctld)
max-jobs-per-timespan: 10/1s
# status queries per second
max-status-checks-per-second: 1

# an output written on a compute node may take a while to appear on the
# login node's view of a shared file system
latency-wait: 60

# a case that hit its memory or time limit is resubmitted once; the
# simulate rule's requests scale with the attempt number, so it asks for twice
retries: 1

rerun-incomplete: true
keep-going: true
printshellcmds: true
show-failed-logs: true

# local (login node) rules: one core
local-cores: 1

default-resources:
  mem_mb: 2000
  runtime: 30 # minutes

# rules of the pipeline that are heavier than the defaults (rules not present in
# the workflow are ignored)
set-resources:
  report:
    mem_mb: 4000
    runtime: 30

# the executor's own settings
slurm-init-seconds-before-status-checks: 20
slurm-logdir: .snakemake/slurm_logs
slurm-keep-successful-logs: false
