"""Tables of one study (Snakemake `script:` of aggregate_study); logic in sph.study.tables."""
import sys
from pathlib import Path

try:  # the sph package: installed, or else the repository this workflow lives in
    import sph  # noqa: F401
except ImportError:
    sys.path.insert(0, str(Path(snakemake.scriptdir).parents[1]))  # noqa: F821
    import sph  # noqa: F401

from sph.study.tables import write_study

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_study(
    case_files=dict(zip(smk.params.case_names, smk.input.cases)),
    grid_keys=smk.params.grid_keys,
    study=smk.wildcards.study,
    outputs=smk.output,
    thesis_reference=smk.input.thesis_reference or None,
)
