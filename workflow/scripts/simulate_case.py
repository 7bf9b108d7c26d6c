"""Run one case with ``python -m sph run`` (Snakemake `script:` of simulate_case).

Exit 0 of the solver: the case file it wrote is the output, whether the run
completed or diverged (the status is in the file).  Any nonzero exit (invalid
input that slipped past the config check, a crash, being killed) does not stop
the workflow: a minimal case file with status "failed", the exit code and the
end of the solver's stderr is written instead, so the aggregation and the
report show the failure.  Delete that file (or use --forcerun) to retry.
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:  # the sph package: installed, or else the repository this workflow lives in
    import sph  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(snakemake.scriptdir).parents[1]))  # noqa: F821
    import sph  # noqa: F401

import yaml

smk = snakemake  # noqa: F821 - injected by Snakemake
out = Path(smk.output.case)
log = Path(smk.log[0])
params = dict(smk.params.sph_parameters, threads=smk.threads)

out.parent.mkdir(parents=True, exist_ok=True)
with tempfile.TemporaryDirectory(dir=out.parent, prefix=".params-") as scratch:
    params_file = Path(scratch) / "params.yaml"
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    command = [sys.executable, "-m", "sph", "run", "--out", str(out),
               "--params", str(params_file)]
    start = time.perf_counter()
    with log.open("w") as stream:
        print("$", " ".join(command), file=stream)
        print(yaml.safe_dump(params, sort_keys=False), file=stream, flush=True)
        # the solver process imports the same sph package as this script
        package_root = str(Path(sph.__path__[0]).parent)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [package_root, *filter(None, [os.environ.get("PYTHONPATH")])]))
        completed = subprocess.run(command, stdout=stream, stderr=subprocess.STDOUT, env=env)
    seconds = time.perf_counter() - start

if completed.returncode != 0 or not out.exists():
    # xarray only where a run failed: importing it cost every case 0.6 s
    from sph.io import write_dataset
    from sph.study.tables import failed_case_dataset

    lines = [line for line in log.read_text().splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error:")]
    reason = errors[-1] if errors else " | ".join(lines[-3:])
    message = f"sph run exited with code {completed.returncode}: {reason} (log: {log})"
    # atomically (temporary file in the same folder, then rename): an interrupted
    # write leaves no half-written marker that a rerun would take for a result
    write_dataset(failed_case_dataset(params, message, completed.returncode, seconds), out)
    with log.open("a") as stream:
        print(f"[pipeline] case FAILED (exit {completed.returncode}); wrote a failure "
              f"marker {out} with status 'failed'", file=stream)
