# SPH study pipeline: one simulation per case, a table per study, an executed
# notebook per case and per study, and a landing page tying them together.
#
#   snakemake --cores 2                      # everything in config/config.yaml
#   snakemake --cores 2 --configfile my.yaml # another set of studies (replaces the default)
#   snakemake --report results/report.zip    # Snakemake's own report of the main outputs
#
# Layout of results/: see results/README.md.  Rules by stage: workflow/rules/.

from snakemake.utils import min_version

min_version("9.0")


from pathlib import Path

# A --configfile replaces the default config instead of being merged into it
# (Snakemake would otherwise add its studies to the thesis study).  The
# default is config/config.yaml of the working directory, else of this repo.
DEFAULT_CONFIG = Path("config/config.yaml")
if not DEFAULT_CONFIG.exists():
    DEFAULT_CONFIG = Path(workflow.basedir) / DEFAULT_CONFIG
if not workflow.config_settings.configfiles:

    configfile: DEFAULT_CONFIG


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/notebooks.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/analysis.smk"


rule all:
    input:
        landing_page="results/report/index.html",
    default_target: True
