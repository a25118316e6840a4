# gnoME: guided non-linear articulatory models of speech motion capture.
# Stages: recordings -> clean -> align -> fit -> evaluate -> figures and report.
import sys

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version

from gnome.config import ConfigError, format_notes, load_config

min_version("9.0")


configfile: "config.yaml"


# Checked against workflow/schemas/config.schema.yaml, completed from its defaults, and
# what a short session config leaves out derived (gnome.config); every problem one line.
try:
    SESSION_CONFIG = load_config(config)
except ConfigError as error:
    raise WorkflowError("\n".join(error.problems)) from None
config.update(SESSION_CONFIG)
if SESSION_CONFIG.notes and workflow.is_main_process:
    print(format_notes(SESSION_CONFIG.notes), end="", file=sys.stderr)


include: "workflow/rules/common.smk"
include: "workflow/rules/session.smk"
include: "workflow/rules/corpus.smk"
include: "workflow/rules/clean.smk"
include: "workflow/rules/align.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/guides.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/animate.smk"
include: "workflow/rules/audit.smk"
include: "workflow/rules/explore.smk"
include: "workflow/rules/designer.smk"
include: "workflow/rules/export.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/cleanup.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
