# Execution settings for `snakemake --workflow-profile workflow/profiles/default`.
# Threads and resources live here and in the rules, never in config/.
cores: 2
keep-going: true          # one failed simulation does not stop the others
rerun-incomplete: true    # outputs of jobs killed mid-way are rebuilt on the next run
printshellcmds: false
show-failed-logs: true
default-resources:
  mem_mb: 1000
