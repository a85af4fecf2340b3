#!/bin/bash
# PID 1 of a tools/vcan.sh guest: run by user-mode Linux directly, or by the QEMU guest's
# initramfs once it has mounted the host's root. vcan_dir (from the kernel command line) is the
# run's directory on the host, seen at the same path here; its files say what to do (cmd, env,
# cwd, path, modules) and receive the results (ready, stdout, stderr, rc). Messages go to the
# guest log, which tools/vcan.sh shows only on failure.
T=$vcan_dir
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
path=$(<"$T/path")

say() { echo "vcan-guest: $*"; }

power_off() {
  sync
  busybox poweroff -f
}

fail() {
  say "FAILED: $*"
  echo "$*" >"$T/setup-failed"
  power_off
}

mounted() {
  local dev mnt rest
  while read -r dev mnt rest; do [[ $mnt == "$1" ]] && return 0; done </proc/mounts
  return 1
}

# Over the host's tree, never over /tmp or home: the command shares those with the host.
mount_kernel_filesystems() {
  mount -t proc proc /proc || fail "mount /proc"  # until then /proc is the host's, seen through the share
  mounted /sys || mount -t sysfs sysfs /sys || fail "mount /sys"
  mounted /dev || mount -t devtmpfs devtmpfs /dev || fail "mount /dev"
  mkdir -p /dev/pts /dev/shm
  mounted /dev/pts || mount -t devpts -o gid=5,mode=620,ptmxmode=666 devpts /dev/pts || fail "mount /dev/pts"
  mounted /dev/shm || mount -t tmpfs -o mode=1777 tmpfs /dev/shm || fail "mount /dev/shm"
}

# With busybox (static, so cheap to start in a guest): the /dev links devtmpfs lacks, the modules.
link_dev_and_load_modules() {
  local link module
  for link in fd:/proc/self/fd stdin:/proc/self/fd/0 stdout:/proc/self/fd/1 stderr:/proc/self/fd/2; do
    [[ -e /dev/${link%%:*} ]] || busybox ln -s "${link#*:}" "/dev/${link%%:*}" || fail "linking /dev/${link%%:*}"
  done
  while read -r module; do
    busybox insmod "$module" || fail "loading $module"
  done <"$T/modules"
}

create_vcan() {
  ip -batch - <<'IP' || fail "creating vcan0 and vcan1"
link set lo up
link add dev vcan0 type vcan
link set up vcan0
link add dev vcan1 type vcan
link set up vcan1
IP
}

# The emulated RTC has whole seconds; a file created on the share carries the host's time.
set_wall_clock() {
  : >"$T/clock" && date -s "@$(stat -c %.9Y "$T/clock")" >/dev/null || fail "setting the clock"
}

run_command() {
  local cmd envv rc
  mapfile -d '' -t cmd <"$T/cmd"
  mapfile -d '' -t envv <"$T/env"
  cd "$(<"$T/cwd")" || fail "cd $(<"$T/cwd")"
  : >"$T/ready"
  env -i "${envv[@]}" GAZESTAB_VCAN_PATH="$path" "${cmd[@]}" </dev/null >"$T/stdout" 2>"$T/stderr"
  rc=$?
  echo "$rc" >"$T/rc"
  say "command exited with $rc"
}

mount_kernel_filesystems
link_dev_and_load_modules
create_vcan
[[ $path == uml ]] || set_wall_clock
run_command
power_off
