"""The landing page's "open duct" HTML fragment (Snakemake `script:` of rule open_section);
logic in sph.study.open_flow."""
import sys

from sph.study.open_flow import read_table, write_landing_section

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_section(out=smk.output[0], table=read_table(smk.input.table))
