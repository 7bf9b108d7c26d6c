"""Execute a notebook with papermill (explicit parameters) and render it to
HTML without input cells, figures embedded (Snakemake `script:`)."""
import os
import sys
import time
from pathlib import Path

try:  # the sph package: installed, or else the repository this workflow lives in
    import sph  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(snakemake.scriptdir).parents[1]))  # noqa: F821
    import sph  # noqa: F401

import nbformat
import papermill
from nbconvert import HTMLExporter

smk = snakemake  # noqa: F821 - injected by Snakemake
# the notebook kernel imports the same sph package as this script
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(Path(sph.__path__[0]).parent), *filter(None, [os.environ.get("PYTHONPATH")])])
log = open(smk.log[0], "w")
sys.stderr = log
start = time.perf_counter()
executed = Path(smk.output.notebook)
executed.parent.mkdir(parents=True, exist_ok=True)
papermill.execute_notebook(
    str(smk.input.notebook),
    str(executed),
    parameters=dict(smk.params.parameters),
    kernel_name="python3",
    progress_bar=False,
    cwd=str(Path.cwd()),
)
print(f"executed in {time.perf_counter() - start:.1f} s", file=log)
exporter = HTMLExporter(exclude_input=True, exclude_input_prompt=True,
                        exclude_output_prompt=True)
body, _ = exporter.from_notebook_node(nbformat.read(executed, as_version=4))
html = Path(smk.output.html)
html.parent.mkdir(parents=True, exist_ok=True)
html.write_text(body, encoding="utf-8")
print(f"executed and rendered in {time.perf_counter() - start:.1f} s", file=log)
