"""results/report/index.html (Snakemake `script:` of landing_page); logic in sph.study.report."""
import sys
from pathlib import Path

try:  # the sph package: installed, or else the repository this workflow lives in
    import sph  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(snakemake.scriptdir).parents[1]))  # noqa: F821
    import sph  # noqa: F401

from sph.study.report import write_landing_page

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_page(
    out=smk.output[0],
    config=smk.params.config,
    studies=smk.params.studies,
    results_dir="results",
    extra_sections=getattr(smk.input, "sections", []),
)
