"""The landing page's "Speed against accuracy" HTML fragment (Snakemake
`script:` of rule speed_accuracy_section); logic in sph.study.pages."""
import sys

from sph.study.pages import write_landing_section

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_section(
    out=smk.output[0],
    tradeoff=dict(smk.params.tradeoff),
    stability=dict(smk.params.stability),
    axes=dict(smk.params.axes),
    lean=dict(smk.params.lean),
    report_dir="results/report",
)
