#!/usr/bin/env bash
# A thumbnail farm on a real Slurm cluster: one node on localhost (Debian's
# slurm-wlm and munge, run as root), a folder of models rendered as a job
# array of 4 tasks (`phong batch --size …` picks its slice from
# SLURM_ARRAY_TASK_ID/COUNT), and the union of the tasks' images checked
# against a one-machine `phong batch` of the same folder, byte for byte,
# no image rendered twice. Stops the daemons it started.
#   cargo build --release && sudo scripts/slurm-test.sh [target/release/phong]
# Needs root and the packages slurm-wlm and munge (`.ci/run` installs them).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
phong="$(realpath "${1:-$here/target/release/phong}")"
[ "$(id -u)" = 0 ] || { echo "slurm-test: needs root (it starts munged, slurmctld and slurmd)"; exit 1; }
for tool in munged slurmctld slurmd sbatch; do
    command -v "$tool" > /dev/null || { echo "slurm-test: $tool missing: apt-get install slurm-wlm munge"; exit 1; }
done
tmp="$(mktemp -d /tmp/phong-slurm.XXXXXX)"
chmod 755 "$tmp"
started=()
stop() {
    for pid in "${started[@]}"; do kill "$pid" 2> /dev/null || true; done
    sleep 1
    for pid in "${started[@]}"; do kill -9 "$pid" 2> /dev/null || true; done
    if [ "${keep:-0}" != 1 ]; then rm -rf "$tmp"; fi
}
trap stop EXIT

# munge: a key if the package made none, the daemon on its own socket
if [ ! -s /etc/munge/munge.key ]; then mungekey -c -f -k /etc/munge/munge.key; fi
chown munge:munge /etc/munge/munge.key
chmod 600 /etc/munge/munge.key
mkdir -p "$tmp/munge"
chown munge:munge "$tmp/munge"
socket="$tmp/munge/munge.socket"
runuser -u munge -- munged --socket="$socket" --pid-file="$tmp/munge/munged.pid" \
    --log-file="$tmp/munge/munged.log" --seed-file="$tmp/munge/munged.seed"
for _ in $(seq 50); do [ -s "$tmp/munge/munged.pid" ] && break; sleep 0.1; done
started+=("$(cat "$tmp/munge/munged.pid")")

# slurm: one node, this machine, all its CPUs
node="$(hostname -s)"
mkdir -p "$tmp/spool/ctld" "$tmp/spool/d" "$tmp/out"
cat > "$tmp/slurm.conf" << EOF
ClusterName=phong
SlurmctldHost=$node
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$tmp/spool/ctld
SlurmdSpoolDir=$tmp/spool/d
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$node CPUs=$(nproc) State=UNKNOWN
PartitionName=render Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -i
for _ in $(seq 50); do [ -s "$tmp/slurmctld.pid" ] && break; sleep 0.1; done
started+=("$(cat "$tmp/slurmctld.pid")")
slurmd
for _ in $(seq 50); do [ -s "$tmp/slurmd.pid" ] && break; sleep 0.1; done
started+=("$(cat "$tmp/slurmd.pid")")
for _ in $(seq 100); do
    sinfo -h -o %t 2> /dev/null | grep -q -E '^(idle|mix|alloc)' && break
    sleep 0.2
done
sinfo -h -o '%P %D %t %c' || { tail -20 "$tmp/slurmctld.log" "$tmp/slurmd.log"; exit 1; }

# the models: every format, in subfolders
models="$tmp/models"
mkdir -p "$models/a" "$models/b/c"
cube='v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6'
for i in 1 2 3; do printf '%s\n' "$cube" > "$models/a/cube$i.obj"; done
printf 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n' > "$models/b/tri.stl"
printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n' > "$models/b/c/tetra.ply"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' > "$models/b/tetra.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$models/tri.obj"

# the job array: 4 tasks, each its slice of the sorted inputs
cat > "$tmp/job.sh" << EOF
#!/usr/bin/env bash
#SBATCH --job-name=phong-thumbs
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=$tmp/out/task-%a.log
exec "$phong" batch "$models" -o "$tmp/farm" --size 96x72 --jobs 1 --manifest "$tmp/out/manifest-\$SLURM_ARRAY_TASK_ID.jsonl"
EOF
chmod +x "$tmp/job.sh"
start=$(date +%s.%N)
if ! sbatch --wait --quiet "$tmp/job.sh"; then
    keep=1
    echo "slurm-test: the job array failed (logs in $tmp)"
    tail -5 "$tmp"/out/task-*.log || true
    exit 1
fi
echo "slurm-test: 4 array tasks in $(echo "$(date +%s.%N) - $start" | bc) s"
for k in 0 1 2 3; do
    grep -q "shard $k/4 (from SLURM_ARRAY_TASK_ID)" "$tmp/out/task-$k.log" ||
        { echo "slurm-test: task $k did not take its slice:"; cat "$tmp/out/task-$k.log"; exit 1; }
done

# the same folder on one machine, then the two compared
"$phong" batch "$models" -o "$tmp/one" --size 96x72 2> /dev/null
rendered=$(cat "$tmp"/out/manifest-*.jsonl | grep -c '"status":"rendered"')
expected=$(find "$tmp/one" -type f | wc -l)
if [ "$rendered" != "$expected" ]; then
    echo "slurm-test: the tasks rendered $rendered images, one machine $expected (an image rendered twice or never)"
    exit 1
fi
if ! diff <(cd "$tmp/farm" && find . -type f -exec sha256sum {} + | sort -k2) \
    <(cd "$tmp/one" && find . -type f -exec sha256sum {} + | sort -k2); then
    echo "slurm-test: the job array's images differ from one machine's"
    exit 1
fi
echo "slurm-test: $expected images from 4 array tasks equal one machine's batch, byte for byte, each rendered once"
