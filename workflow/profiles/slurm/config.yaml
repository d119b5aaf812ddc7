# Snakemake 7 profile for a Slurm cluster:
#   snakemake -s workflow/Snakefile --profile workflow/profiles/slurm fig2
# Each job is submitted with sbatch, asking for the threads, mem_mb and runtime (minutes) its
# rule declares (measured on a 2-core machine, docs/workflow.md). Set the partition and account
# of your site here or with --default-resources on the command line.
slurm: true
jobs: 50
latency-wait: 60
rerun-incomplete: true
default-resources:
  - slurm_partition=compute
  - slurm_account=none
  - mem_mb=2000
  - runtime=60
