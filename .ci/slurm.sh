#!/usr/bin/env bash
# CI check for issue 5: the pipeline on a real single-node Slurm cluster.
#
#   .ci/slurm.sh      # from the repository root (or anywhere)
#
# Runs tests/slurm/run_slurm_test.sh: installs Debian's Slurm and munge if
# needed, brings up a private cluster on localhost, runs a two-case study
# locally and with `snakemake --workflow-profile workflow/profiles/slurm`,
# compares the netCDF data, stops the daemons it started. About 1-2 minutes.
#
# Exit 0: passed, or the machine does not allow the test (the reason is
# printed: not root, no apt-get, packages not installable, ...).
# Nonzero: the test ran and failed, or ran past its time limit.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if [[ $(id -u) != 0 ]]; then
    echo "slurm check SKIPPED: needs root to start munged, slurmctld and slurmd"
    exit 0
fi
if ! command -v slurmctld >/dev/null && ! command -v apt-get >/dev/null; then
    echo "slurm check SKIPPED: Slurm is not installed and there is no apt-get to install it"
    exit 0
fi

limit=${SPH_SLURM_CI_TIMEOUT:-600}
start=$(date +%s)
# TERM first, so that the test's cleanup stops the daemons it started
timeout -s TERM -k 30 "$limit" bash tests/slurm/run_slurm_test.sh
rc=$?
echo "slurm check: exit $rc after $(($(date +%s) - start)) s"
case $rc in
    0) exit 0 ;;
    77) echo "slurm check SKIPPED (reason above)"; exit 0 ;;
    124 | 137) echo "slurm check FAILED: stopped after ${limit} s"; exit 1 ;;
    *) echo "slurm check FAILED"; exit "$rc" ;;
esac
