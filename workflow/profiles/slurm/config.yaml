# Settings for a Slurm cluster, through snakemake-executor-plugin-slurm:
#   snakemake --executor slurm --workflow-profile workflow/profiles/slurm sweep
# Run it on the login node, in a folder on the file system the compute nodes share. Each rule
# declares its threads, mem_mb and runtime (minutes); plotting, summary and report rules are
# local rules and run beside Snakemake, the others are submitted with sbatch.
#
# For your site, change slurm_partition and slurm_account below (or give a rule its own with
# --set-resources RULE:slurm_partition=NAME), and the group sizes at the end.
default-resources:
  slurm_partition: "main"
  slurm_account: "gnome"
  mem_mb: 1000
  runtime: 15
# At most this many submissions queued or running at once.
jobs: 100
# Local rules (plots, summaries) on at most this many cores of the login node.
local-cores: 1
# The most cores one submission asks for: the fits of a group run this many side by side.
cores: 2
# The many small fits of a sweep go to the cluster 24 at a time, as one submission each.
groups:
  - evaluate_sweep_model=sweep_fits
group-components:
  - sweep_fits=24
# A shared file system may show a job's outputs on the login node a little late.
latency-wait: 60
printshellcmds: true
show-failed-logs: true
keep-going: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
# squeue knows finished jobs for MinJobAge (300 s by default), longer than the status checks
# here take, and works without slurmdbd; where MinJobAge is shorter than 3 x the first check,
# the plugin falls back to sacct by itself.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 10
