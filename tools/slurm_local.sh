#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for the SLURM sweep test and for trying
# `cavg sweep --slurm` without a cluster: munge, slurmctld and slurmd on localhost, one node with
# every core of this machine, Debian's slurm-wlm 22.05. Needs root (it writes /etc/slurm and
# starts system daemons).
#   tools/slurm_local.sh start    installs slurm-wlm and munge if missing, writes the config,
#                                 starts the daemons and waits until the node is idle
#   tools/slurm_local.sh stop     stops the daemons
#   tools/slurm_local.sh status   exit 0 when sinfo answers and the node is up
set -euo pipefail

conf_dir=/etc/slurm
spool=/var/spool/cavg-slurm
log_dir=/var/log/cavg-slurm

node_up() {
  command -v sinfo > /dev/null 2>&1 || return 1
  local state
  state=$(timeout 10 sinfo -h -N -o '%T' 2> /dev/null | head -n 1) || return 1
  case "$state" in idle*|mixed*|allocated*|completing*) return 0 ;; *) return 1 ;; esac
}

start() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "tools/slurm_local.sh: needs root (writes $conf_dir, starts munged, slurmctld, slurmd)" >&2
    exit 1
  fi
  if node_up; then
    echo "slurm: already up"
    return 0
  fi
  local missing=()
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi

  # munge: a key, then the daemon (it refuses keys and directories that others can write).
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge 2> /dev/null || true
  chmod 0700 /etc/munge /var/lib/munge /var/log/munge
  chmod 0755 /run/munge
  chmod 0400 /etc/munge/munge.key
  if ! pgrep -x munged > /dev/null; then
    if id munge > /dev/null 2>&1; then
      su -s /bin/sh munge -c "/usr/sbin/munged" 2> /dev/null || /usr/sbin/munged --force
    else
      /usr/sbin/munged --force
    fi
  fi

  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$conf_dir" "$spool/ctld" "$spool/d" "$log_dir"
  cat > "$conf_dir/slurm.conf" << EOF
# Written by tools/slurm_local.sh: a one-node cluster on localhost.
ClusterName=cavg-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
StateSaveLocation=$spool/ctld
SlurmdSpoolDir=$spool/d
SlurmctldPidFile=/run/cavg-slurmctld.pid
SlurmdPidFile=/run/cavg-slurmd.pid
SlurmctldLogFile=$log_dir/slurmctld.log
SlurmdLogFile=$log_dir/slurmd.log
ReturnToService=2
MaxArraySize=10001
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  pgrep -x slurmctld > /dev/null || /usr/sbin/slurmctld
  pgrep -x slurmd > /dev/null || /usr/sbin/slurmd
  for _ in $(seq 1 60); do
    if node_up; then
      echo "slurm: up (node $host, $cpus CPUs)"
      return 0
    fi
    scontrol update nodename="$host" state=resume > /dev/null 2>&1 || true
    sleep 1
  done
  echo "tools/slurm_local.sh: the node did not come up; logs in $log_dir" >&2
  tail -n 20 "$log_dir"/*.log >&2 || true
  exit 1
}

stop() {
  pkill -x slurmd 2> /dev/null || true
  pkill -x slurmctld 2> /dev/null || true
  pkill -x munged 2> /dev/null || true
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) node_up ;;
  *)
    echo "usage: tools/slurm_local.sh start|stop|status" >&2
    exit 2
    ;;
esac
