#!/usr/bin/env bash
# The merge of a padnav campaign's shards, after every array task succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID deploy/slurm/merge.sbatch PADNAV OUTDIR N
#
# reads OUTDIR/shard-1 … OUTDIR/shard-N (campaign.sbatch's folders) and writes the
# single-machine products into OUTDIR/merged (runs.csv, stats.json, montecarlo.html; or a
# fault campaign's faults-campaign.json/.html). Streaming: its memory does not grow with the
# number of runs. A missing, duplicate or foreign shard fails the job, named in its output.
#SBATCH --job-name=padnav-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=200M
#SBATCH --time=01:00:00
#SBATCH --output=padnav-merge-%j.out
set -euo pipefail
if [ $# -ne 3 ]; then
    echo "usage: sbatch --dependency=afterok:JOBID merge.sbatch PADNAV OUTDIR N" >&2
    exit 2
fi
padnav=$1 outdir=$2 n=$3
shards=()
for k in $(seq 1 "$n"); do shards+=("$outdir/shard-$k"); done
exec "$padnav" campaign merge "${shards[@]}" --out "$outdir/merged"
