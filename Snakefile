# gnoME: guided non-linear articulatory models of speech motion capture.
# Stages: recordings -> clean -> align -> fit -> evaluate -> figures and report.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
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


rule all:
    default_target: True
    input:
        final_outputs(),
