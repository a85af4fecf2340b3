#!/usr/bin/env bash
# vcan.sh CMD [ARGS...]
#
# Runs CMD where the SocketCAN interfaces vcan0 and vcan1 exist and exits with CMD's status,
# taking the first of these paths that works on this host:
#   native  the host's own vcan: vcan0 and vcan1 exist (a workstation, or already inside one of
#           these guests), or this is root and `ip link add type vcan` creates them;
#   uml     Debian's user-mode Linux with the host's tree as root (hostfs); on hosts whose XSAVE
#           area is larger than UML's 2696 bytes (AMX) with the padding shim tools/vcan/xstate_pad.c;
#   kvm     QEMU with KVM, if /dev/kvm boots a guest within 10 s (a failure is remembered until
#           the host reboots, so a hanging nested KVM costs once);
#   tcg     QEMU with software emulation: needs nothing from the host kernel.
# The QEMU guests boot Debian's linux-image-amd64 kernel, unpacked once from its .deb into the
# cache, with a busybox initramfs, and share the host's root over virtio-9p.
# CMD gets the caller's working directory and environment plus GAZESTAB_VCAN_PATH=native|uml|
# kvm|tcg; its stdin is /dev/null; its stdout and stderr arrive on this script's, apart and
# complete. One line on stderr, before CMD's own, names the path and how long the boot took.
# Guests see the host's files at the same paths, but not its /dev (/dev/shm is the guest's own).
#
# Examples:
#   tools/vcan.sh ctest --test-dir build -L vcan --output-on-failure
#   tools/vcan.sh candump -n 1 vcan0
#   VCAN_PATH=tcg tools/vcan.sh false; echo $?   # prints 1
#
# Environment:
#   VCAN_PATH=native|uml|kvm|tcg  take only this path (default: the first that works)
#   VCAN_TIMEOUT=S    stop CMD (and the guest) after S seconds, exit 124 (default 3600; 0 = none)
#   VCAN_MEM=SIZE     guest memory (default 1G)
#   VCAN_KEEP=1       keep the run's directory (guest log, init, CMD's output) and say where
#   VCAN_UML_SHIM=auto|on|off  load the XSAVE padding shim into UML: where needed (default), always
#                     (to test it on hosts that do not need it), never
#   VCAN_CACHE=DIR    kernel, shim and KVM verdicts (default ${XDG_CACHE_HOME:-~/.cache}/gazestab-vcan)
#
# Exit status: CMD's; 128+N when CMD was killed by signal N; 124 on VCAN_TIMEOUT; 125 when no
# path could be set up (one line with each path's reason, then the tail of the last guest's log).
set -u -o pipefail

prog=vcan
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cache="${VCAN_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/gazestab-vcan}"
uml_xstate_size=2696 # UML 6.1's fixed NT_X86_XSTATE buffer: x87, SSE, AVX, AVX-512, PKRU
kvm_boot_timeout=10
boot_timeout=60
deadline=0
vm_pid=""
run_dir=""
exec {sleeper}<> <(:) # read -t on this pipe sleeps without starting a process

note() { echo "$prog: $*" >&2; }
pause() { read -r -t "$1" -u "$sleeper"; }
now() { echo "${EPOCHREALTIME/,/.}"; }
timed_out() { [[ $deadline != 0 ]] && (($(printf '%.0f' "$(now)") >= deadline)); }

usage() {
  sed -n '2,/^set -u/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//' >&2
  exit 2
}

cleanup() {
  stop_vm
  [[ -z $run_dir ]] || discard_run
}

stop_vm() {
  [[ -n $vm_pid ]] || return
  kill -KILL -- "-$vm_pid" 2>/dev/null
  wait "$vm_pid" 2>/dev/null
  vm_pid=""
}

# ---- native ---------------------------------------------------------------------------------

host_has_vcan() { ip link show vcan0 >/dev/null 2>&1 && ip link show vcan1 >/dev/null 2>&1; }

create_host_vcan() {
  [[ $(id -u) == 0 ]] || return 1
  modprobe vcan 2>/dev/null
  local n
  for n in 0 1; do
    ip link show "vcan$n" >/dev/null 2>&1 || ip link add dev "vcan$n" type vcan 2>/dev/null || return 1
    ip link set up "vcan$n" || return 1
  done
}

try_native() {
  if ! host_has_vcan && ! create_host_vcan; then
    reason="no vcan0/vcan1 on the host and \`ip link add type vcan\` does not work here"
    return 1
  fi
  # Inside one of our guests, keep the path the guest reported.
  export GAZESTAB_VCAN_PATH="${GAZESTAB_VCAN_PATH:-native}"
  note "native (the host's vcan0/vcan1), boot 0.0 s"
  local limit=()
  [[ ${VCAN_TIMEOUT:-3600} != 0 ]] && limit=(timeout -k 5 "${VCAN_TIMEOUT:-3600}")
  "${limit[@]}" "$@" &
  wait $!
  exit $?
}

# ---- what every guest needs -----------------------------------------------------------------

# module_files DIR MODULE...: the .ko files of a modules directory (with modules.dep) that
# MODULE... need, dependencies first; modules built into the kernel are left out.
module_files() {
  local dir=$1
  shift
  awk -v want="$*" -v dir="$dir" '
    FILENAME ~ /builtin$/ { name = $0; sub(/.*\//, "", name); sub(/\.ko$/, "", name); builtin[name] = 1; next }
    { sub(":", "", $1); name = $1; sub(/.*\//, "", name); sub(/\.ko.*$/, "", name); gsub("-", "_", name); dep[name] = $0 }
    END {
      n = split(want, w, " ")
      for (i = 1; i <= n; i++) {
        m = w[i]; gsub("-", "_", m)
        if (m in builtin) continue
        if (!(m in dep)) { print "no module " m " in " dir > "/dev/stderr"; exit 1 }
        k = split(dep[m], f, " ")
        for (j = k; j >= 1; j--) if (!seen[f[j]]++) print dir "/" f[j]
      }
    }' <(sed 's/-/_/g' "$dir/modules.builtin") "$dir/modules.dep"
}

# prepare_run PATH: a fresh run directory holding what guest-init.sh reads.
prepare_run() {
  run_dir=$(mktemp -d /tmp/vcan.XXXXXXXX) || return 1
  printf '%s\0' "${cmd[@]}" >"$run_dir/cmd"
  env -u VCAN_PATH -0 >"$run_dir/env" # inside, the native path is the one to take
  printf '%s' "$PWD" >"$run_dir/cwd"
  printf '%s' "$1" >"$run_dir/path"
  cp "$here/vcan/guest-init.sh" "$run_dir/init"
  : >"$run_dir/stdout"
  : >"$run_dir/stderr"
}

discard_run() {
  stop_vm
  if [[ ${VCAN_KEEP:-0} == 1 ]]; then note "kept $run_dir"; else rm -rf "$run_dir"; fi
  run_dir=""
}

# launch_vm PROGRAM ARGS...: starts the guest in its own process group, console to the guest log.
launch_vm() {
  boot_start=$(now)
  setsid "$@" </dev/null >"$run_dir/guest.log" 2>&1 &
  vm_pid=$!
}

# wait_for_ready SECONDS: 0 once the command has started in the guest; 1 with the reason if the
# guest stopped or did not get there in time; exits 124 on VCAN_TIMEOUT.
wait_for_ready() {
  local limit=$(($(printf '%.0f' "$boot_start") + $1))
  while [[ ! -e $run_dir/ready ]]; do
    if ! kill -0 "$vm_pid" 2>/dev/null; then
      wait "$vm_pid"
      reason="the guest stopped during boot (exit $?)"
      [[ -s $run_dir/setup-failed ]] && reason+=": $(<"$run_dir/setup-failed")"
      vm_pid=""
      return 1
    fi
    timed_out && give_up_on_timeout
    if (($(printf '%.0f' "$(now)") >= limit)); then
      reason="vcan0/vcan1 not up after $1 s"
      stop_vm
      return 1
    fi
    pause 0.05
  done
  return 0
}

give_up_on_timeout() {
  note "timed out after ${VCAN_TIMEOUT} s; tail of the guest log:"
  tail -n 30 "$run_dir/guest.log" >&2
  exit 124
}

# copy_new FILE FD: what the guest appended to FILE since the last call, exactly, to FD.
declare -A copied
copy_new() {
  local size
  # Never a word of our own on FD: it carries the command's bytes, which must arrive exactly.
  size=$(stat -c %s "$run_dir/$1" 2>/dev/null) || return 0
  ((size > ${copied[$1]:-0})) || return 0
  dd if="$run_dir/$1" iflag=skip_bytes,count_bytes skip="${copied[$1]:-0}" \
    count=$((size - ${copied[$1]:-0})) bs=1M status=none >&"$2"
  copied[$1]=$size
}

# finish_run LABEL: the guest is running the command: stream its output until the guest
# powers off, then exit with the command's status.
finish_run() {
  local ready
  ready=$(stat -c %.3Y "$run_dir/ready")
  note "$1, boot $(awk -v a="$ready" -v b="$boot_start" 'BEGIN { printf "%.1f", a - b }') s"
  while kill -0 "$vm_pid" 2>/dev/null; do
    timed_out && give_up_on_timeout
    copy_new stdout 1
    copy_new stderr 2
    pause 0.1
  done
  wait "$vm_pid"
  local vm_status=$?
  kill -KILL -- "-$vm_pid" 2>/dev/null # what the guest left behind on the host (UML's helpers)
  vm_pid=""
  copy_new stdout 1
  copy_new stderr 2
  [[ -s $run_dir/rc ]] && exit "$(<"$run_dir/rc")"
  note "the guest stopped before the command ended (exit $vm_status); tail of the guest log:"
  tail -n 30 "$run_dir/guest.log" >&2
  exit 125
}

# run_in_vm LABEL BOOT_TIMEOUT PROGRAM ARGS...: boots; runs the command (and exits) or returns 1
# with the reason.
run_in_vm() {
  local label=$1 limit=$2
  shift 2
  launch_vm "$@"
  wait_for_ready "$limit" || return 1
  finish_run "$label"
}

# ---- uml ------------------------------------------------------------------------------------

# compile OUTPUT SOURCE CFLAGS...: OUTPUT in the cache, rebuilt when SOURCE is newer.
compile() {
  local out=$cache/$1 src=$here/vcan/$2
  shift 2
  [[ $out -nt $src ]] && return 0
  command -v cc >/dev/null || { echo "no C compiler (cc) to build $src" >&2; return 1; }
  mkdir -p "$cache" && cc -O2 -Wall -Wextra -o "$out.new" "$src" "$@" && mv "$out.new" "$out"
}

# Sets shim (empty: none) and uml_label, or returns 1 with the reason.
choose_uml_shim() {
  local mode=${VCAN_UML_SHIM:-auto} size=""
  shim=""
  uml_label=uml
  if [[ $mode == auto ]]; then
    compile xstate_size xstate_size.c 2>"$cache/.compile.log" && size=$("$cache/xstate_size") ||
      { reason="cannot measure the host's XSAVE area: $(tail -n 1 "$cache/.compile.log")"; return 1; }
    ((size > uml_xstate_size)) || return 0
    uml_label="uml+shim (host XSAVE area $size > UML's $uml_xstate_size bytes)"
  elif [[ $mode == on ]]; then
    uml_label="uml+shim (VCAN_UML_SHIM=on)"
  else
    return 0
  fi
  compile xstate_pad.so xstate_pad.c -shared -fPIC -ldl 2>"$cache/.compile.log" ||
    { reason="cannot build the XSAVE padding shim: $(tail -n 1 "$cache/.compile.log")"; return 1; }
  shim=$cache/xstate_pad.so
}

try_uml() {
  local kernel version
  kernel=$(command -v linux) || { reason="no user-mode Linux ('linux' from Debian's user-mode-linux)"; return 1; }
  version=$("$kernel" --version </dev/null 2>/dev/null | tail -n 1 | tr -d '[:space:]')
  local moddir=/usr/lib/uml/modules/$version
  [[ -f $moddir/modules.dep ]] || { reason="no UML modules in $moddir"; return 1; }
  mkdir -p "$cache" || { reason="cannot create the cache $cache"; return 1; }
  choose_uml_shim || return 1
  prepare_run uml || { reason="mktemp failed"; return 1; }
  module_files "$moddir" can can-raw vcan >"$run_dir/modules" 2>"$run_dir/guest.log" ||
    { reason=$(<"$run_dir/guest.log"); return 1; }
  mkdir "$run_dir/uml"
  run_in_vm "$uml_label" "$boot_timeout" env ${shim:+LD_PRELOAD="$shim"} "$kernel" \
    "umid=vcan-${run_dir##*.}" "uml_dir=$run_dir/uml" "mem=${VCAN_MEM:-1G}" \
    rootfstype=hostfs rootflags=/ rw "init=$run_dir/init" "vcan_dir=$run_dir" \
    con=null ssl=null "con0=null,fd:1" console=tty0 loglevel=6
}

# ---- qemu: kvm and tcg ----------------------------------------------------------------------

# Sets kernel_dir to Debian's generic kernel unpacked in the cache (fetched with apt-get download
# once), with modules.dep and an uncompressed vmlinux (booting it saves the decompression).
fetch_kernel() {
  local version
  version=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/.*Depends: linux-image-//p' | head -n 1)
  [[ -n $version ]] || { reason="apt-cache knows no linux-image-amd64"; return 1; }
  kernel_dir=$cache/linux-$version
  kernel_version=$version
  [[ -s $kernel_dir/vmlinux ]] && return 0
  note "fetching Debian's kernel linux-image-$version into $kernel_dir (once)"
  local tmp="$kernel_dir.tmp"
  rm -rf "$tmp" && mkdir -p "$tmp" &&
    (cd "$tmp" && apt-get download -q "linux-image-$version" >download.log 2>&1) &&
    dpkg-deb -x "$tmp"/linux-image-*.deb "$tmp" && rm "$tmp"/linux-image-*.deb &&
    depmod -b "$tmp" "$version" &&
    extract_vmlinux "$tmp/boot/vmlinuz-$version" >"$tmp/vmlinux" &&
    rm -rf "$kernel_dir" && mv "$tmp" "$kernel_dir" ||
    { reason="cannot fetch and unpack linux-image-$version (see $tmp)"; return 1; }
}

# Debian's bzImage holds an xz stream: decompress from its magic (as scripts/extract-vmlinux).
extract_vmlinux() {
  local offset
  offset=$(grep -abo -m 1 $'\xfd7zXZ\x00' "$1" | cut -d: -f1) && [[ -n $offset ]] || return 1
  tail -c +$((offset + 1)) "$1" | xz -dc --single-stream
  [[ ${PIPESTATUS[1]} == 0 ]]
}

# An initramfs with busybox, the virtio and 9p modules and tools/vcan/initramfs-init.sh.
build_initramfs() {
  local root=$run_dir/initramfs m
  mkdir -p "$root/bin" "$root/lib/modules" && cp "$(command -v busybox)" "$root/bin/busybox" &&
    cp "$here/vcan/initramfs-init.sh" "$root/init" || return 1
  while read -r m; do
    cp "$m" "$root/lib/modules/" && echo "/lib/modules/${m##*/}" >>"$root/modules" || return 1
  done < <(module_files "$kernel_dir/lib/modules/$kernel_version" virtio_pci 9pnet_virtio 9p)
  (cd "$root" && find . | busybox cpio -o -H newc 2>/dev/null) >"$run_dir/initramfs.cpio"
}

# set_qemu_command ACCEL CPU VCPUS: the QEMU command line in qemu (needs kernel_dir and run_dir).
set_qemu_command() {
  local share="local,security_model=none"
  qemu=(qemu-system-x86_64 -machine "pc,accel=$1" -cpu "$2" -smp "$3" -m "${VCAN_MEM:-1G}"
    -nodefaults -no-reboot -display none -bios /usr/share/qemu/qboot.rom
    -kernel "$kernel_dir/vmlinux" -initrd "$run_dir/initramfs.cpio"
    -append "console=ttyS0 panic=-1 tsc=reliable vcan_dir=$run_dir"
    -serial "file:$run_dir/guest.log"
    -fsdev "$share,id=root,path=/,multidevs=remap" -device virtio-9p-pci,fsdev=root,mount_tag=root
    -fsdev "$share,id=usr,path=/usr,readonly=on" -device virtio-9p-pci,fsdev=usr,mount_tag=usr)
}

# prepare_qemu PATH: 1 with the reason if QEMU cannot run here.
prepare_qemu() {
  command -v qemu-system-x86_64 >/dev/null || { reason="no qemu-system-x86_64 (Debian's qemu-system-x86)"; return 1; }
  command -v busybox >/dev/null || { reason="no busybox (Debian's busybox-static)"; return 1; }
  mkdir -p "$cache" || { reason="cannot create the cache $cache"; return 1; }
  fetch_kernel || return 1
  prepare_run "$1" || { reason="mktemp failed"; return 1; }
  module_files "$kernel_dir/lib/modules/$kernel_version" can can-raw vcan >"$run_dir/modules" &&
    build_initramfs || { reason="cannot build the initramfs"; return 1; }
}

kvm_verdict_file() { echo "$cache/kvm-failed.$(cat /proc/sys/kernel/random/boot_id 2>/dev/null)"; }

try_kvm() {
  [[ -e /dev/kvm ]] || { reason="no /dev/kvm"; return 1; }
  [[ -r /dev/kvm && -w /dev/kvm ]] || { reason="/dev/kvm is not read-writable for $(id -un)"; return 1; }
  local verdict
  verdict=$(kvm_verdict_file)
  [[ -s $verdict ]] && { reason="$(<"$verdict") (remembered in $verdict until the host reboots)"; return 1; }
  prepare_qemu kvm || return 1
  local vcpus=2
  (($(nproc) < 2)) && vcpus=1
  set_qemu_command kvm host "$vcpus"
  run_in_vm kvm "$kvm_boot_timeout" "${qemu[@]}"
  echo "did not boot: $reason" >"$verdict"
  return 1
}

try_tcg() {
  prepare_qemu tcg || return 1
  # More than one emulated CPU on a 2-core host makes the guest's timers unreliable.
  local vcpus=1
  (($(nproc) > 2)) && vcpus=2
  set_qemu_command tcg max "$vcpus"
  run_in_vm "tcg ($vcpus vCPU)" "$boot_timeout" "${qemu[@]}"
}

# ---- main -----------------------------------------------------------------------------------

[[ $# -gt 0 ]] || usage
cmd=("$@")
case ${VCAN_PATH:-} in
  "") paths=(native uml kvm tcg) ;;
  native | uml | kvm | tcg) paths=("$VCAN_PATH") ;;
  *) note "VCAN_PATH='$VCAN_PATH' is none of native, uml, kvm, tcg"; exit 125 ;;
esac
[[ ${VCAN_TIMEOUT:-3600} =~ ^[0-9]+$ ]] || { note "VCAN_TIMEOUT='$VCAN_TIMEOUT' is not a whole number of seconds"; exit 125; }
((${VCAN_TIMEOUT:-3600} > 0)) && deadline=$(($(printf '%.0f' "$(now)") + ${VCAN_TIMEOUT:-3600}))
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

reasons=""
last_log=""
for path in "${paths[@]}"; do
  reason=""
  "try_$path" "$@"
  reasons+="${reasons:+; }$path: $reason"
  if [[ -n $run_dir ]]; then
    last_log=$(tail -n 30 "$run_dir/guest.log" 2>/dev/null)
    discard_run
  fi
done
note "no path gives vcan here: $reasons"
[[ -n $last_log ]] && { note "tail of the last guest's log:"; echo "$last_log" >&2; }
exit 125
