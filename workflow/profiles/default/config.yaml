# Execution settings for `snakemake --workflow-profile workflow/profiles/default`.
# Threads and resources live here and in the rules, never in config/.
cores: 2
keep-going: true          # one failed simulation does not stop the others
rerun-incomplete: true    # outputs of jobs killed mid-way are rebuilt on the next run
printshellcmds: false
show-failed-logs: true
# Quiet console: no per-job block (rule, output, reason lists); one progress line per
# optimisation iteration instead (rule verify), plus errors and Snakemake's start and end lines.
quiet: [rules, progress]
# The greedy scheduler: the default ILP scheduler solves a MILP (a CBC subprocess) at
# every scheduling round, which costs more than most of these jobs.
scheduler: greedy
default-resources:
  mem_mb: 1000
