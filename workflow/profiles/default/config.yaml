# Settings for a run on one machine: `snakemake --workflow-profile workflow/profiles/default`.
# The HTML report is asked for on the command line (--report-after-run --report FILE); with
# -n the same command plans the run and makes no report (workflow/rules/summary.smk), since
# the files the report shows are not there yet.
cores: 2
printshellcmds: true
show-failed-logs: true
keep-going: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
