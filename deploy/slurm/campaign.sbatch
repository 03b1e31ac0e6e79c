#!/usr/bin/env bash
# One shard of a padnav campaign per array task.
#
#   sbatch --array=1-N [resources] deploy/slurm/campaign.sbatch PADNAV OUTDIR CAMPAIGN-ARGS…
#
# PADNAV        the release binary (target/release/padnav), on a path every node sees
# OUTDIR        a folder every node sees; task K writes OUTDIR/shard-K (of N)
# CAMPAIGN-ARGS the campaign, exactly as on one machine:
#                 montecarlo --scenario FILE --runs R --seed S [--pad-only]
#                 faults campaign --scenario FILE --seeds M [--fault-time-s T …] [--seed S]
#
# The array must be 1-N (one task per shard): task K runs `--shard K/N`, whose run indices
# and seeds depend only on the campaign seed and the index, so the merge
# (deploy/slurm/merge.sbatch, --dependency=afterok) equals the single-machine campaign.
# Resources per task are the defaults below; override them on the sbatch command line
# (--cpus-per-task sets the shard's worker threads; a pad run takes ~20 MB, a pad-and-flight
# run ~100 MB).
#SBATCH --job-name=padnav-campaign
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=500M
#SBATCH --time=02:00:00
#SBATCH --output=padnav-campaign-%A_%a.out
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: sbatch --array=1-N campaign.sbatch PADNAV OUTDIR montecarlo|faults … (the campaign's arguments)" >&2
    exit 2
fi
padnav=$1 outdir=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}"
k=$SLURM_ARRAY_TASK_ID
n=${SLURM_ARRAY_TASK_COUNT:?}
if [ "${SLURM_ARRAY_TASK_MIN:-}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-}" != "$n" ]; then
    echo "the array must be 1-N with one task per shard (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}, $n tasks)" >&2
    exit 2
fi
if [ ! -x "$padnav" ]; then
    echo "$padnav: not an executable (give the release binary's path, seen from the nodes)" >&2
    exit 2
fi
mkdir -p "$outdir"
echo "padnav campaign shard $k/$n on $(hostname) with ${SLURM_CPUS_PER_TASK:-1} CPUs: $padnav $*"
exec "$padnav" "$@" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$outdir/shard-$k"
