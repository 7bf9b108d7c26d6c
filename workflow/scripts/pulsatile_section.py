"""The landing page's "Pulsatile (Womersley) flow" HTML fragment (Snakemake `script:` of rule
pulsatile_section); logic in sph.study.pulsatile."""
import sys

from sph.study.pulsatile import write_landing_section

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_section(out=smk.output[0], case_files=dict(smk.params.case_files))
