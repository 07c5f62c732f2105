#!/usr/bin/env bash
# A real Slurm test of `twinrig sweep --slurm` and `twinrig dataset --slurm`: installs Debian's slurm-wlm,
# munge and jq when missing, starts a private single-node cluster on localhost (munged with a generated
# key, slurmctld and slurmd with a generated slurm.conf, everything in a temporary folder, ports of its
# own), submits a small sweep as a job array, waits, merges, and checks that the merged runs equal a local
# run of the same sweep exactly; then a small dataset as an array and its assembly job, checked against the
# same dataset made locally. Stops the daemons it started on exit, also on failure. Every wait has a timeout.
# Usage: slurm_test.sh <twinrig binary> <source dir>        Exit 77 (skipped): no root to install.
set -euo pipefail
twinrig=$(readlink -f "$1")
src=$(readlink -f "$2")
say() { echo "slurm_test: $*" >&2; }

# 1. Packages, quietly and only when missing.
missing=()
for p in slurm-wlm munge jq; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then say "SKIP: need root to install ${missing[*]}"; exit 77; fi
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null 2>&1 ||
    { timeout 300 apt-get update -qq >/dev/null 2>&1; timeout 600 apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; }
fi
if [ "$(id -u)" -ne 0 ]; then say "SKIP: the private cluster runs its daemons as root (SlurmUser=root)"; exit 77; fi

# 2. The cluster, in a temporary folder, stopped on exit.
tmp=$(mktemp -d /tmp/twinrig_slurm.XXXXXX)
pids=()
cleanup() {
  local status=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ $status -ne 0 ]; then
    for f in "$tmp"/*.log "$tmp"/slurm_out/slurm/*.log "$tmp"/slurm\ dataset/slurm/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }; done >&2
  fi
  rm -rf "$tmp"
  exit $status
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# munged with its own key and socket.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge.key"
mkdir -p "$tmp/munge" && chmod 700 "$tmp/munge"
munged --foreground --force --key-file="$tmp/munge.key" --socket="$tmp/munge/munge.socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munge/munge.seed" >"$tmp/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -S "$tmp/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$tmp/munge/munge.socket" ] || { say "munged did not start"; exit 1; }

# Ports of our own (another cluster on the machine must not answer).
port=$((20000 + ($$ % 20000)))
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<EOF
ClusterName=twinrigtest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
SchedulerParameters=sched_interval=1
MessageTimeout=20
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" >"$tmp/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 120); do
  state=$(timeout 5 sinfo -h -n localhost -o %t 2>/dev/null || true)
  case "$state" in idle*|mix*|alloc*) up=1; break ;; esac
  sleep 0.5
done
[ $up -eq 1 ] || { say "the node did not come up (state '${state:-none}')"; exit 1; }
say "cluster up (ports $port, $((port + 1)))"

# 3. A small sweep of the fast manipulator scenario: 2 gains x 3 seeds = 6 runs.
cat >"$tmp/sweep.yaml" <<EOF
name: slurm_test
scenario: $src/scenarios/manipulator_tracking.yaml
grid:
  task.gains.kp: [220, 280]
seeds: 3
timeout: 120
EOF
cd "$tmp"
timeout 300 "$twinrig" sweep "$tmp/sweep.yaml" --jobs 2 --out "$tmp/local_out" --quiet >/dev/null
start=$(date +%s.%N)
timeout 600 "$twinrig" sweep "$tmp/sweep.yaml" --slurm --array-tasks 3 --jobs 1 --wait --wait-timeout 300 --out "$tmp/slurm_out" >"$tmp/submit.out"
end=$(date +%s.%N)
cat "$tmp/submit.out" >&2

# 4. The merged report equals the local run: same runs, statuses, metrics, criteria, bit for bit.
runs() { jq -S '[.runs[] | {id, seed, settings, parameters, status, reason, metrics, criteria}]' "$1"; }
[ "$(jq '.runs_total' "$tmp/slurm_out/summary.json")" = 6 ] || { say "expected 6 runs in the merged summary"; exit 1; }
[ "$(jq '.counts.missing' "$tmp/slurm_out/summary.json")" = 0 ] || { say "runs missing after the array"; exit 1; }
[ "$(jq '[.runs[] | select(.status == "passed")] | length' "$tmp/local_out/summary.json")" -ge 4 ] || { say "the local sweep did not pass"; exit 1; }
if ! diff <(runs "$tmp/local_out/summary.json") <(runs "$tmp/slurm_out/summary.json") >"$tmp/diff.txt"; then
  head -n 40 "$tmp/diff.txt" >&2
  say "the merged Slurm runs differ from the local run"
  exit 1
fi
# Every array task ran its shard on the node, and merge measured it.
[ "$(jq '.timing.slurm.tasks | length' "$tmp/slurm_out/summary.json")" = 3 ] || { say "expected 3 array tasks in the timing"; exit 1; }
[ "$(jq '[.timing.shards[] | select(.count == 3)] | map(.executed) | add' "$tmp/slurm_out/summary.json")" = 6 ] ||
  { say "the shards did not run 6 runs in all"; exit 1; }
grep -q "<testcase" "$tmp/slurm_out/junit.xml"
grep -q "<svg" "$tmp/slurm_out/report.html"
jq -r --arg wall "$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')" '"slurm_test: array wall \($wall) s; per task: " +
  ([.timing.slurm.tasks[] | "task \(.task) started \(.start_after_submit_s | . * 100 | round / 100) s after submit, wall \(.task_wall_s | . * 100 | round / 100) s, runs \(.run_wall_s | . * 100 | round / 100) s"] | join("; "))' \
  "$tmp/slurm_out/summary.json" >&2
say "merged Slurm array equals the local sweep"

# 5. A dataset on Slurm: 3 camera_table runs of 7 frames recorded by a 2-task array, then the assembly job
# (after the array) makes the dataset, in a folder with a space in its name; it equals the same dataset made
# locally.
cat >"$tmp/dataset.yaml" <<EOF
name: slurm_dataset
scenario: $src/scenarios/camera_table.yaml
set:
  duration: 0.2
seeds: 4
timeout: 120
EOF
timeout 300 "$twinrig" dataset "$tmp/dataset.yaml" --frames 20 --val-fraction 0.5 --jobs 2 --out "$tmp/local_dataset" --quiet >/dev/null
timeout 600 "$twinrig" dataset "$tmp/dataset.yaml" --frames 20 --val-fraction 0.5 --slurm --array-tasks 2 --jobs 1 --wait --wait-timeout 300 \
  --out "$tmp/slurm dataset" >"$tmp/dataset_submit.out"
cat "$tmp/dataset_submit.out" >&2
[ "$(jq '.frames' "$tmp/slurm dataset/manifest.json")" = 21 ] || { say "expected 21 frames in the Slurm dataset's manifest"; exit 1; }
[ "$(jq -r '.assemble_job_id' "$tmp/slurm dataset/slurm/submit.json")" != null ] || { say "no assembly job in submit.json"; exit 1; }
[ -f "$tmp/slurm dataset/slurm/task_0.log" ] && [ -f "$tmp/slurm dataset/slurm/task_1.log" ] && [ -f "$tmp/slurm dataset/slurm/assemble.log" ] ||
  { say "the array tasks' or the assembly's log is missing"; exit 1; }
runs_of() { jq -S '[.runs[] | {id, seed, split, bop_scene, frames, parameters}]' "$1/manifest.json"; }
diff <(runs_of "$tmp/local_dataset") <(runs_of "$tmp/slurm dataset") >&2 || { say "the Slurm dataset's runs differ from the local one's"; exit 1; }
for f in coco_train.json coco_val.json bop/models/models_info.json bop/models/obj_000003.ply; do
  cmp -s "$tmp/local_dataset/$f" "$tmp/slurm dataset/$f" || { say "$f differs between the Slurm and the local dataset"; exit 1; }
done
say "PASS: merged Slurm array equals the local sweep; the Slurm dataset equals the local one"
