#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, for tests and for trying `voxnoise farm slurm`.
#   scripts/slurm-local.sh start DIR   # munged + slurmctld + slurmd with state in DIR; prints `export SLURM_CONF=...`
#   scripts/slurm-local.sh stop DIR    # stops the daemons by the pids in DIR
# Runs as root (through sudo for another user; SlurmUser=root), ProctrackType=proctrack/linuxproc, TaskPlugin=task/none, as tested in
# docs/ENVIRONMENT.md. Needs the Debian packages slurm-wlm and munge (scripts/setup.sh installs them).
set -euo pipefail
# The daemons run as root: a user with sudo starts them through it (jobs then run as that user).
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "slurm-local.sh: the Slurm daemons need root, and there is no sudo" >&2; exit 1; }
  exec sudo -n --preserve-env=PATH bash "$0" "$@"
fi
cmd=${1:?usage: slurm-local.sh start|stop DIR}
dir=$(mkdir -p "${2:?usage: slurm-local.sh start|stop DIR}" && cd "$2" && pwd)
host=$(hostname -s)

stop_pidfile() {
  local f=$1
  if [ -f "$f" ]; then
    local pid; pid=$(cat "$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$f"
  fi
}

case "$cmd" in
  start)
    for exe in munged slurmctld slurmd sbatch; do
      command -v "$exe" >/dev/null || { echo "slurm-local.sh: $exe is missing; run 'sudo apt-get install slurm-wlm munge' (or scripts/setup.sh)" >&2; exit 1; }
    done
    mkdir -p "$dir"/{munge,state,spool,log,run}
    chmod 755 "$dir"  # munged runs as the munge user and must reach its folder
    chown munge:munge "$dir/munge" 2>/dev/null || true
    chmod 700 "$dir/munge"
    if [ ! -f "$dir/munge/munge.key" ]; then
      dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
      chown munge:munge "$dir/munge/munge.key" 2>/dev/null || true
      chmod 400 "$dir/munge/munge.key"
    fi
    mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
    stop_pidfile "$dir/munge/munged.pid"
    # munged runs as the munge user, so its own files live in the munge-owned folder; --force accepts
    # a world-writable parent such as /tmp. The socket stays in /run/munge, where sbatch looks for it.
    runuser -u munge -- munged --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
      --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munge.seed" --force
    cat > "$dir/slurm.conf" <<CONF
ClusterName=voxnoise
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ReturnToService=2
MinJobAge=600
KillWait=5
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    stop_pidfile "$dir/run/slurmctld.pid"
    stop_pidfile "$dir/run/slurmd.pid"
    export SLURM_CONF="$dir/slurm.conf"
    slurmctld -f "$dir/slurm.conf" -c
    slurmd -f "$dir/slurm.conf" -c
    for _ in $(seq 100); do
      if sinfo -h -o %T 2>/dev/null | grep -qE "^(idle|mixed|allocated)"; then
        echo "export SLURM_CONF=$dir/slurm.conf"
        exit 0
      fi
      sleep 0.2
    done
    echo "slurm-local.sh: the node did not become idle; see $dir/log/" >&2
    sinfo >&2 || true
    exit 1
    ;;
  stop)
    stop_pidfile "$dir/run/slurmd.pid"
    stop_pidfile "$dir/run/slurmctld.pid"
    stop_pidfile "$dir/munge/munged.pid"
    ;;
  *)
    echo "usage: slurm-local.sh start|stop DIR" >&2
    exit 2
    ;;
esac
