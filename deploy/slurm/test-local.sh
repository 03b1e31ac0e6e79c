#!/usr/bin/env bash
# The single-node Slurm test: a real slurmctld and slurmd (Debian's slurm-wlm) and munged
# started on this machine with a generated slurm.conf (private ports, state, spool and munge
# socket under a scratch folder), a 4-shard campaign submitted with the shipped
# deploy/slurm/submit.sh (campaign.sbatch as a 1-4 job array, merge.sbatch after it with
# --dependency=afterok), and its merged products compared byte for byte with the same
# campaign run locally.
#
#   deploy/slurm/test-local.sh [PADNAV]     (default target/debug/padnav; needs root)
#
# Passes (exit 0) only if every array task and the merge job COMPLETED with exit code 0,
# the merge started after the last shard ended, and runs.csv, stats.json and
# montecarlo.html equal the local campaign's. Anything else — Slurm not installed, a daemon
# that does not come up, a job that fails or hangs — fails the test, saying why; the
# scratch folder with every log is kept then.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
padnav=$(realpath "${1:-$root/target/debug/padnav}")
fail() { echo "slurm test FAILED: $*" >&2; exit 1; }
for exe in slurmctld slurmd sbatch squeue scontrol sinfo munged; do
    command -v "$exe" >/dev/null || fail "$exe not found: install Debian's slurm-wlm and munge (apt-get install slurm-wlm munge)"
done
[ "$(id -u)" = 0 ] || fail "slurmd must run as root to start jobs (run this as root)"
[ -x "$padnav" ] || fail "$padnav: no padnav binary (cargo build first)"
t_start=$(date +%s)
work=$(mktemp -d /tmp/padnav-slurm-XXXXXX)
chmod 711 "$work"
pids=()
ok=0
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    if [ "$ok" = 1 ]; then
        rm -rf "$work"
    else
        echo "--- kept $work; last lines of the daemons' logs:" >&2
        tail -n 15 "$work"/*.log >&2 2>/dev/null || true
    fi
}
trap cleanup EXIT

# munge: a private key and socket
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
munged --force --foreground --socket="$work/munge.sock" --key-file="$work/munge.key" \
    --pid-file="$work/munged.pid" --log-file="$work/munged.log" --seed-file="$work/munge.seed" 2>"$work/munged.stderr" &
pids+=($!)
for _ in $(seq 50); do [ -S "$work/munge.sock" ] && break; sleep 0.1; done
[ -S "$work/munge.sock" ] || fail "munged did not come up"

# slurm.conf for this host: its hardware as slurmd sees it, two free ports
ports=$(python3 -c 'import socket
s=[socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1",0)) for x in s]
print(*[x.getsockname()[1] for x in s])')
read -r ctld_port d_port <<<"$ports"
hw=$(slurmd -C | head -n 1 | sed -e 's/^NodeName=[^ ]* //' -e 's/ UpTime=.*//')
host=$(hostname -s)
mkdir -p "$work/state" "$work/spool"
: > "$work/plugstack.conf"
cat > "$work/slurm.conf" <<CONF
ClusterName=padnavtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
PlugStackConfig=$work/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=localnode NodeAddr=127.0.0.1 NodeHostname=$host $hw State=UNKNOWN
PartitionName=test Nodes=localnode Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -D -c -f "$SLURM_CONF" >"$work/slurmctld.stderr" 2>&1 &
pids+=($!)
slurmd -D -N localnode -f "$SLURM_CONF" >"$work/slurmd.stderr" 2>&1 &
pids+=($!)
state=
for _ in $(seq 100); do
    state=$(sinfo -h -n localnode -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.3
done
[ "$state" = idle ] || fail "the node did not come up idle (state '$state')"
echo "slurm $(slurmctld -V | cut -d' ' -f2): slurmctld :$ctld_port and slurmd :$d_port up on $host ($hw) in $(($(date +%s) - t_start)) s"

# the campaign: a short pad and flight, 24 runs in 4 shards
scen=$work/short.toml
# noisy sensors, and a datasheet that says so (the world may not be noisier than its datasheet)
printf '[run]\npad_duration_s = 60.0\nflight_duration_s = 20.0\n[pad.sway]\nkind = "translation"\n[imu]\ngyro_arw_deg_per_rthr = 0.005\naccel_vrw_mps_per_rthr = 0.01\n[datasheet]\ngyro_arw_deg_per_rthr = 0.005\naccel_vrw_mps_per_rthr = 0.01\n' > "$scen"
"$padnav" montecarlo --scenario "$scen" --runs 1 --pad-only --out "$work/check" >/dev/null || fail "padnav refuses the test's scenario $scen (above)"
campaign=(montecarlo --scenario "$scen" --runs 24 --seed 19)
out=$work/cluster
sub=$("$root/deploy/slurm/submit.sh" -p "$padnav" -o "$out" -n 4 -c 1 -s --mem-per-cpu=300M -- "${campaign[@]}") || fail "submit.sh could not submit the jobs"
echo "$sub"
array=$(sed -n 's/^array job \([0-9]*\) .*/\1/p' <<<"$sub")
merge=$(sed -n 's/.*merge job \([0-9]*\) .*/\1/p' <<<"$sub")
[ -n "$array" ] && [ -n "$merge" ] || fail "submit.sh did not print the job ids"
echo "merge job at submission: $(scontrol -o show job "$merge" | grep -o 'JobState=[^ ]*\|Reason=[^ ]*\|Dependency=[^ ]*' | tr '\n' ' ')"
for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$array,$merge" -o %i 2>/dev/null)" ] && break
    # a failed shard leaves the merge pending for ever: say so at once
    if scontrol -o show job "$merge" 2>/dev/null | grep -q 'Reason=DependencyNeverSatisfied'; then
        scancel "$merge" 2>/dev/null
        fail "a shard failed, so the merge job $merge can never run: $(for f in "$out"/slurm-"${array}"_*.out; do tail -n 1 "$f"; done)"
    fi
    sleep 0.5
done
[ -z "$(squeue -h -j "$array,$merge" -o %i)" ] || fail "jobs still queued or running after 300 s: $(squeue -h -j "$array,$merge")"
field() { grep -o "$1=[^ ]*" | cut -d= -f2-; }
tasks=$(scontrol -o show job "$array")
[ "$(grep -c 'ArrayTaskId=' <<<"$tasks")" = 4 ] || fail "the array job has not 4 tasks: $tasks"
last_end=0
while read -r line; do
    k=$(field ArrayTaskId <<<"$line"); st=$(field JobState <<<"$line"); ec=$(field ExitCode <<<"$line")
    [ "$st" = COMPLETED ] && [ "$ec" = 0:0 ] || fail "array task $k: $st, exit $ec (see $out/slurm-${array}_$k.out)"
    e=$(date -d "$(field EndTime <<<"$line")" +%s)
    [ "$e" -gt "$last_end" ] && last_end=$e
    [ -f "$out/shard-$k/shard.json" ] || fail "array task $k wrote no shard"
done <<<"$tasks"
mline=$(scontrol -o show job "$merge")
st=$(field JobState <<<"$mline"); ec=$(field ExitCode <<<"$mline")
[ "$st" = COMPLETED ] && [ "$ec" = 0:0 ] || fail "merge job $merge: $st, exit $ec: $(cat "$out"/slurm-merge-*.out)"
mstart=$(date -d "$(field StartTime <<<"$mline")" +%s)
[ "$mstart" -ge "$last_end" ] || fail "the merge started ($mstart) before the last shard ended ($last_end)"
echo "array job $array: 4 tasks COMPLETED (last ended $(date -d @"$last_end" +%T)); merge job $merge COMPLETED, started $(date -d @"$mstart" +%T)"
for k in 1 2 3 4; do grep -h "^shard $k/4" "$out/slurm-${array}_$k.out" || fail "task $k's output lacks its shard line"; done

# the same campaign on this machine
"$padnav" "${campaign[@]}" --out "$work/local" >/dev/null
for f in runs.csv stats.json montecarlo.html; do
    cmp "$work/local/$f" "$out/merged/$f" || fail "$f of the Slurm campaign differs from the local campaign's"
done
rows=$(($(wc -l <"$out/merged/runs.csv") - 1))
[ "$rows" = 24 ] || fail "merged runs.csv has $rows rows, not 24"
ok=1
echo "slurm test PASSED in $(($(date +%s) - t_start)) s: the merged runs.csv ($rows runs), stats.json and montecarlo.html equal the local campaign's byte for byte"
