#!/usr/bin/env bash
# End-to-end test of the pipeline on a real (single-node, localhost) Slurm cluster.
#
#   tests/slurm/run_slurm_test.sh          # from anywhere; needs root and apt
#
# 1. installs Debian's slurmctld slurmd slurm-client munge if they are missing,
#    and snakemake-executor-plugin-slurm into the project's Python if missing;
# 2. copies the workflow (git's tracked + untracked, non-ignored files) into a
#    scratch directory;
# 3. runs the tiny study tests/slurm/tiny_config.yaml there locally (--cores 2),
#    sets its results aside, and runs it again from scratch through
#    `snakemake --workflow-profile workflow/profiles/slurm` (executor slurm)
#    against a private cluster from tests/slurm/cluster.sh;
# 4. checks that Slurm ran the jobs and that both runs' netCDF files carry the
#    same data (tests/slurm/compare_outputs.py);
# 5. stops exactly the daemons it started (by PID) and removes the scratch
#    directory (kept on failure, and always with SPH_SLURM_KEEP=1).
#
# Exit status: 0 passed, 1 failed, 77 skipped (the reason is printed: not root,
# no apt-get, packages not installable, no pipeline yet).
# Environment: SPH_PYTHON (default: .venv/bin/python of the repo, else python3),
# SPH_SLURM_REPO (the workflow to test; default: this repo),
# SPH_SLURM_RUN_TIMEOUT (seconds per snakemake run, default 300).
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=${SPH_SLURM_REPO:-$(cd "$here/../.." && pwd)}
started=$(date +%s)

say() { echo "[slurm-test] $*"; }
skip() { echo "SKIP (slurm test): $*"; exit 77; }
fail() { echo "FAIL (slurm test): $*"; exit 1; }

# ------------------------------------------------------------------ can we run?
[[ $(id -u) == 0 ]] || skip "needs root (munged, slurmctld and slurmd are started here)"
packages=(slurmctld slurmd slurm-client munge)
missing=()
for b in munged slurmctld slurmd sbatch; do command -v "$b" >/dev/null || missing+=("$b"); done
if ((${#missing[@]})); then
    command -v apt-get >/dev/null || skip "Slurm is not installed (${missing[*]}) and there is no apt-get"
    say "installing ${packages[*]} (missing: ${missing[*]})"
    export DEBIAN_FRONTEND=noninteractive
    if ! timeout -s KILL 300 apt-get install -y -qq --no-install-recommends "${packages[@]}" >/tmp/sph-slurm-apt.log 2>&1; then
        timeout -s KILL 300 apt-get update -qq >>/tmp/sph-slurm-apt.log 2>&1
        timeout -s KILL 300 apt-get install -y -qq --no-install-recommends "${packages[@]}" >>/tmp/sph-slurm-apt.log 2>&1 \
            || skip "could not install ${packages[*]} with apt-get (see /tmp/sph-slurm-apt.log)"
    fi
fi

if [[ -n ${SPH_PYTHON:-} ]]; then py=$SPH_PYTHON
elif [[ -x $repo/.venv/bin/python ]]; then py=$repo/.venv/bin/python
elif [[ -x $here/../../.venv/bin/python ]]; then py=$(cd "$here/../.." && pwd)/.venv/bin/python
else py=$(command -v python3) || skip "no python3"
fi
# jobs call `python` / `snakemake` from PATH, on the node as here
export PATH="$(dirname "$py"):$PATH"
"$py" -c "import snakemake" 2>/dev/null || skip "snakemake is not installed for $py (pip install -e '.[pipeline]')"
if ! "$py" -c "import snakemake_executor_plugin_slurm" 2>/dev/null; then
    say "installing snakemake-executor-plugin-slurm into $py"
    timeout -s KILL 300 "$py" -m pip install -q "snakemake-executor-plugin-slurm>=1,<3" \
        || skip "could not pip install snakemake-executor-plugin-slurm"
fi
snakefile=""
for f in Snakefile workflow/Snakefile; do [[ -f $repo/$f ]] && snakefile=$f && break; done
[[ -n $snakefile ]] || skip "no Snakefile in $repo yet"

# ------------------------------------------------------------------ scratch area
# daemons left behind by an earlier run that was killed before its cleanup
for stale in /tmp/sph-slurm-test.*/cluster; do
    [[ -d $stale ]] && ls "$stale"/*.pid >/dev/null 2>&1 && bash "$here/cluster.sh" down "$stale" >/dev/null 2>&1
done
work=$(mktemp -d /tmp/sph-slurm-test.XXXXXX)
chmod 755 "$work"  # munged wants every directory above its socket world-executable
state=$work/cluster
result=1
cleanup() {
    bash "$here/cluster.sh" down "$state" >/dev/null 2>&1 || true
    if [[ $result == 0 && -z ${SPH_SLURM_KEEP:-} ]]; then
        rm -rf "$work"
    else
        say "kept $work (cluster logs in cluster/log, snakemake output in local.log and slurm.log)"
    fi
}
trap cleanup EXIT

# Long steps run in the background so that a TERM (say, from CI's timeout)
# interrupts the wait at once: the step's process tree is stopped, then the
# EXIT trap stops the daemons.
child=""
descendants() { local c; for c in $(ps -o pid= --ppid "$1" 2>/dev/null); do descendants "$c"; echo "$c"; done; }
kill_tree() { local pids; pids="$(descendants "$1") $1"; kill -TERM $pids 2>/dev/null; sleep 3; kill -KILL $pids 2>/dev/null; }
on_signal() { [[ -n $child ]] && kill_tree "$child"; exit 1; }
trap on_signal INT TERM
guarded() {  # guarded LOG DIR COMMAND...: run COMMAND in DIR, output to LOG
    local log=$1 dir=$2 rc; shift 2
    (cd "$dir" && exec timeout -s KILL "$run_timeout" "$@") >"$log" 2>&1 &
    child=$!
    wait "$child"; rc=$?
    child=""
    return "$rc"
}

copy_workflow() {  # copy the workflow as git sees it (no results, no .snakemake)
    local dest=$1
    mkdir -p "$dest"
    if git -C "$repo" rev-parse --git-dir >/dev/null 2>&1; then
        (cd "$repo" && git ls-files -z --cached --others --exclude-standard \
            | tar --null --ignore-failed-read -T - -cf - 2>/dev/null) | tar -xf - -C "$dest"
    else
        (cd "$repo" && tar --exclude=./results --exclude=./.snakemake --exclude=./.venv -cf - .) \
            | tar -xf - -C "$dest"
    fi
    # the tiny study and the profile under test come from this checkout
    mkdir -p "$dest/tests/slurm" "$dest/workflow/profiles"
    cp "$here/tiny_config.yaml" "$dest/tests/slurm/tiny_config.yaml"
    rm -rf "$dest/workflow/profiles/slurm"
    cp -r "$here/../../workflow/profiles/slurm" "$dest/workflow/profiles/slurm"
    rm -rf "$dest/results"/*
}
# One copy for both runs: the Slurm jobs then find numba's cache (sph/__pycache__)
# warm from the local run instead of each compiling the solver again.
wf=$work/workflow
copy_workflow "$wf"
run_timeout=${SPH_SLURM_RUN_TIMEOUT:-300}
config=(--configfile tests/slurm/tiny_config.yaml --replace-workflow-config)

# ------------------------------------------------------------------ local reference run
say "local run of the tiny study ($snakefile)"
guarded "$work/local.log" "$wf" "$py" -m snakemake -s "$snakefile" --cores 2 "${config[@]}" \
    || { tail -n 40 "$work/local.log"; fail "local snakemake run failed (log: $work/local.log)"; }
[[ -d $wf/results ]] || fail "the local run wrote no results/ directory"
mv "$wf/results" "$work/local-results"
mv "$wf/.snakemake" "$work/local-snakemake"  # the Slurm run starts from scratch

# ------------------------------------------------------------------ cluster
say "starting a single-node Slurm cluster in $state"
cluster_env=$(bash "$here/cluster.sh" up "$state") || fail "could not bring up Slurm (logs in $state/log)"
eval "$cluster_env"   # export SLURM_CONF=...
up_at=$(date +%s)

# The profile asks up to 4 GB for the table and notebook jobs; on a small
# machine the single node cannot offer that, so ask for 1 GB there.
small=()
node_mb=$(sinfo -h -N -o '%m' | head -n 1)
if [[ $node_mb =~ ^[0-9]+$ ]] && ((node_mb < 8000)); then
    say "node has only $node_mb MB: asking 1000 MB for the non-simulation rules"
    # --set-resources replaces the profile's whole list: repeat it with 1 GB
    mapfile -t small < <("$py" -c 'import sys, yaml
print("--set-resources")
for rule, res in yaml.safe_load(open(sys.argv[1]))["set-resources"].items():
    for key, value in dict(res, mem_mb=1000).items():
        print(f"{rule}:{key}={value}")' "$wf/workflow/profiles/slurm/config.yaml")
fi
# Without an accounting database sacct cannot answer, so job states come from
# squeue (the cluster keeps finished jobs for MinJobAge=300 s); status checks
# start after 1 s instead of 40 s; there are no accounts to guess.
say "Slurm run of the tiny study (--workflow-profile workflow/profiles/slurm)"
guarded "$work/slurm.log" "$wf" "$py" -m snakemake -s "$snakefile" \
    --workflow-profile workflow/profiles/slurm "${config[@]}" \
    --slurm-status-command squeue --slurm-init-seconds-before-status-checks 1 \
    --slurm-no-account --latency-wait 5 --jobs 4 --retries 0 "${small[@]}" \
    || { tail -n 60 "$work/slurm.log"; for l in $(find "$wf/.snakemake/slurm_logs" -name '*.log' 2>/dev/null | head -n 3); do echo "--- $l"; tail -n 20 "$l"; done
         fail "snakemake --executor slurm failed (log: $work/slurm.log)"; }

# ------------------------------------------------------------------ checks
jobs_done=$(squeue --states=all -h -o '%T' | grep -c '^COMPLETED$' || true)
jobs_bad=$(squeue --states=all -h -o '%T' | grep -vc '^COMPLETED$' || true)
say "Slurm jobs: $jobs_done completed, $jobs_bad other"
squeue --states=all -o '%.6i %.30j %.10T %.8M %.4C %.8m %.10l' | sed 's/^/    /'
((jobs_done >= 2)) || fail "expected at least 2 completed Slurm jobs (one per case), got $jobs_done"
((jobs_bad == 0)) || fail "$jobs_bad Slurm jobs did not complete"
grep -q "submitted with SLURM jobid" "$work/slurm.log" || fail "snakemake did not submit through Slurm"

"$py" "$here/compare_outputs.py" "$work/local-results" "$wf/results" \
    || fail "the Slurm run's netCDF data differ from the local run's"

result=0
now=$(date +%s)
say "PASSED in $((now - started)) s (cluster up to done: $((now - up_at)) s)"
exit 0
