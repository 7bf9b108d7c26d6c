"""The landing page's "Planar channel against round pipe" HTML fragment (Snakemake
`script:` of rule channel_pipe_section); logic in sph.study.channel_pipe."""
import sys

from sph.study.channel_pipe import write_landing_section

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_section(out=smk.output[0], case_files=dict(smk.params.case_files))
