# Cluster runs through SLURM: `snakemake --workflow-profile workflow/profiles/slurm`
# (needs `pip install -e '.[slurm]'`, i.e. snakemake-executor-plugin-slurm 2.8).
# Each non-local rule becomes one sbatch job; the cheap rules marked `localrule` in
# workflow/rules/ (plant_settings, box, sample, periodic_schedule, verify) run in this process.
# What to edit for a site: the partition and account under default-resources, and the runtimes
# and memory below if the site's limits differ (README, "Running on a cluster").
executor: slurm
jobs: 100                 # at most this many jobs queued or running at once
latency-wait: 60          # seconds to wait for outputs to appear on the shared file system
retries: 2                # resubmit a failed job twice (a node failure, a time-out)
keep-going: true          # one failed simulation does not stop the others
rerun-incomplete: true    # outputs of jobs killed mid-way are rebuilt on the next run
show-failed-logs: true
# The same quiet console as the default profile (the per-job lines are in
# .snakemake/log/ and, per job, in .snakemake/slurm_logs/); the plugin's lines
# "Job N has been submitted with SLURM jobid M" still show.
quiet: [rules, progress]
scheduler: greedy
# Job status by squeue, not sacct: sacct exits 1 on a SLURM without accounting storage
# (slurmdbd), and the jobs would never be seen to finish. The plugin itself switches back to
# sacct if the site's MinJobAge is shorter than 3 x init-seconds-before-status-checks (120 s).
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 40
# Memory in MB and runtime in minutes, per sbatch job (they include the ~200 MB of the
# Snakemake process that runs the rule inside the job); cpus_per_task follows the rules' threads (1; with
# model.order_search_jobs or optimisation.parallel_starts above 1, set cpus_per_task of fit / optimise).
# Measured here: one FE cycle of the default bilayer takes 9 s with a 135 MB peak, and a main-job
# simulation has warmup_cycles + cycles_per_simulation = 11 cycles (about 2 min); a swimmer
# simulation takes seconds. The runtimes leave room for slow nodes and stiff cycles.
default-resources:
  mem_mb: 1000
  runtime: 15
  cpus_per_task: 1
  # slurm_partition: "<partition>"   # else the site's default partition
  # slurm_account: "<account>"       # else the plugin guesses it from your jobs in sacct
# One sbatch job for each iteration's fit and optimisation (seconds each; apart they would wait
# in the queue twice). A group asks for the larger memory and the summed runtime of its rules.
groups:
  fit: model
  optimise: model
set-resources:
  simulate:           # one simulation (FE: a few minutes) + its schedule and features
    mem_mb: 2000
    runtime: 60
  simulate_check:     # the same, for an optimum or the box centre
    mem_mb: 2000
    runtime: 60
  fit:
    mem_mb: 1000
    runtime: 15
  optimise:
    mem_mb: 1000
    runtime: 15
  acquire:            # a Gaussian-process fit and the model's predictions: seconds
    mem_mb: 1000
    runtime: 15
  plots:
    mem_mb: 1500
    runtime: 15
