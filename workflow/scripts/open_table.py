"""The open duct page's table, once for the page and the landing section (Snakemake
`script:` of rule open_table); logic in sph.study.open_flow."""
import sys

from sph.study.open_flow import write_table

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_table(out=smk.output.table, case_files=dict(smk.params.case_files),
            references=smk.output.references)
