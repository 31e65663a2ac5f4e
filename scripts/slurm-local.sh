#!/usr/bin/env bash
# A one-node Slurm on this machine, for testing `nsbsim sweep slurm --submit`.
#
#   scripts/slurm-local.sh start   # install slurm-wlm + munge (Debian), write the
#                                  # config, start munged, slurmctld, slurmd, wait
#                                  # until `sinfo` shows the node idle
#   scripts/slurm-local.sh stop    # stop the daemons started by `start` (pid files)
#   scripts/slurm-local.sh install # only install the packages (CI does it early,
#                                  # beside the build)
#
# Needs root and apt (Debian bookworm ships Slurm 22.05). Everything it writes
# lives under $SLURM_LOCAL (default /tmp/nsbsim-slurm) plus /etc/slurm/slurm.conf
# and /etc/munge/munge.key. Process tracking is proctrack/linuxproc and task/none,
# so no cgroups are needed (works in a container).
set -euo pipefail

STATE=${SLURM_LOCAL:-/tmp/nsbsim-slurm}
CONF=/etc/slurm/slurm.conf

log() { echo "slurm-local: $*" >&2; }

install() {
  if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    return
  fi
  log "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  # No init system to start services in: keep the packages from trying.
  printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d
  chmod +x /usr/sbin/policy-rc.d
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
  rm -f /usr/sbin/policy-rc.d
}

write_config() {
  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  # Leave some memory to the machine; slurmd refuses a node claiming more than it has.
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  mkdir -p /etc/slurm "$STATE"/{ctld,d,log}
  cat > "$CONF" <<CONFIG
# Written by scripts/slurm-local.sh: one node, this machine, controller and compute.
ClusterName=nsbsim-local
SlurmctldHost=${host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=${STATE}/ctld
SlurmdSpoolDir=${STATE}/d
SlurmctldPidFile=${STATE}/slurmctld.pid
SlurmdPidFile=${STATE}/slurmd.pid
SlurmctldLogFile=${STATE}/log/slurmctld.log
SlurmdLogFile=${STATE}/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
# sbatch --wait polls every 2 s only while 2 < MinJobAge/2 fails; with the
# default (300) it sleeps 2, then 8 s, so a 3 s job took 10 s to be seen done.
MinJobAge=5
KillWait=5
Waittime=0
NodeName=${host} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONFIG
  # No cgroups are used for jobs (proctrack/linuxproc, task/none). Slurm 22.05
  # has no `CgroupPlugin=disabled` (23.02 added it) and slurmd loads the cgroup
  # plugin regardless, so let it autodetect the machine's hierarchy.
  cat > /etc/slurm/cgroup.conf <<'CGROUP'
CgroupPlugin=autodetect
CGROUP
}

start_munge() {
  if [ -f "$STATE/munged.pid" ] && kill -0 "$(cat "$STATE/munged.pid")" 2>/dev/null; then
    return
  fi
  if [ ! -s /etc/munge/munge.key ]; then
    if command -v mungekey >/dev/null; then
      mungekey --create --keyfile=/etc/munge/munge.key --force
    else
      dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    fi
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  rm -f /run/munge/munged.pid
  runuser -u munge -- /usr/sbin/munged
  # munged writes /run/munge/munged.pid once it has daemonised; keep a copy with ours.
  for _ in $(seq 50); do
    [ -s /run/munge/munged.pid ] && [ -S /run/munge/munge.socket.2 ] && break
    sleep 0.1
  done
  cp /run/munge/munged.pid "$STATE/munged.pid"
  munge -n | unmunge >/dev/null
  log "munged running (pid $(cat "$STATE/munged.pid"))"
}

start() {
  install
  write_config
  start_munge
  if ! { [ -f "$STATE/slurmctld.pid" ] && kill -0 "$(cat "$STATE/slurmctld.pid")" 2>/dev/null; }; then
    slurmctld -c   # -c: a clean start, no state from an earlier run
  fi
  if ! { [ -f "$STATE/slurmd.pid" ] && kill -0 "$(cat "$STATE/slurmd.pid")" 2>/dev/null; }; then
    slurmd
  fi
  log "waiting for the node to be idle"
  for _ in $(seq 60); do
    state=$(sinfo -h -N -o '%t' 2>/dev/null | head -n1 || true)
    case "$state" in
      idle|mix) log "node $(hostname -s) is $state"; sinfo; return 0 ;;
      down*|drain*|unk*) scontrol update nodename="$(hostname -s)" state=resume 2>/dev/null || true ;;
    esac
    sleep 1
  done
  log "the node never became idle; logs in $STATE/log"
  sinfo -N -l || true
  tail -n 20 "$STATE"/log/*.log >&2 || true
  return 1
}

stop_one() {
  local name=$1 pidfile=$STATE/$1.pid
  if [ -f "$pidfile" ]; then
    local pid
    pid=$(cat "$pidfile")
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill "$pid"
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      log "stopped $name (pid $pid)"
    fi
    rm -f "$pidfile"
  fi
}

stop() {
  stop_one slurmd
  stop_one slurmctld
  stop_one munged
}

case "${1:-start}" in
  start) start ;;
  install) install ;;
  stop) stop ;;
  *) echo "usage: $0 start|install|stop" >&2; exit 2 ;;
esac
