#!/usr/bin/env bash
# Submit a sharded padnav campaign and its merge to Slurm:
#
#   deploy/slurm/submit.sh -p PADNAV -o OUTDIR -n N [-c CPUS] [-s SBATCH-OPTION]… -- CAMPAIGN-ARGS…
#
# e.g. deploy/slurm/submit.sh -p $PWD/target/release/padnav -o /scratch/mc -n 64 -c 4 \
#        -s --partition=batch -s --time=00:30:00 -- montecarlo --runs 100000 --seed 7
# The array job runs deploy/slurm/campaign.sbatch as tasks 1-N (shard K/N each, CPUS worker
# threads), the merge job deploy/slurm/merge.sbatch after them (--dependency=afterok: only
# if every shard succeeded). Prints both job ids; the products land in OUTDIR/merged.
# PADNAV and OUTDIR must be paths every node sees.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
usage() { sed -n '2,12p' "$0" >&2; exit 2; }
padnav= outdir= n= cpus=1
extra=()
while getopts "p:o:n:c:s:" opt; do
    case $opt in
        p) padnav=$OPTARG ;;
        o) outdir=$OPTARG ;;
        n) n=$OPTARG ;;
        c) cpus=$OPTARG ;;
        s) extra+=("$OPTARG") ;;
        *) usage ;;
    esac
done
[ "${*:OPTIND-1:1}" = "--" ] || usage
shift $((OPTIND - 1))
{ [ -n "$padnav" ] && [ -n "$outdir" ] && [ -n "$n" ] && [ $# -gt 0 ]; } || usage
[[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "-n $n: the number of shards is a whole number ≥ 1" >&2; exit 2; }
mkdir -p "$outdir"
array=$(sbatch --parsable --array="1-$n" --cpus-per-task="$cpus" "${extra[@]}" \
    --output="$outdir/slurm-%A_%a.out" "$here/campaign.sbatch" "$padnav" "$outdir" "$@")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" "${extra[@]}" \
    --output="$outdir/slurm-merge-%j.out" "$here/merge.sbatch" "$padnav" "$outdir" "$n")
merge=${merge%%;*}
echo "array job $array ($n shards), merge job $merge (after every shard succeeded)"
echo "products: $outdir/merged"
