"""The landing page's "Speed against accuracy" HTML fragment (Snakemake
`script:` of rule speed_accuracy_section); logic in sph.analysis."""
import sys

from sph.analysis_pages import write_landing_section

smk = snakemake  # noqa: F821 - injected by Snakemake
sys.stderr = open(smk.log[0], "w")
write_landing_section(
    out=smk.output[0],
    tradeoff_csv=smk.input.tradeoff or None,
    extremes=dict(smk.params.extremes),
    axes=dict(smk.params.axes),
    lean=dict(smk.params.lean),
    report_dir="results/report",
)
