#!/usr/bin/env bash
# tools/vcan-demo.sh [SECONDS]: gazestab against virtual CAN, to watch. On vcan0 (inside
# tools/vcan.sh's guest where the host has no vcan) it starts the board mock gazestab-boards, the
# virtual MTx gazestab-mtx and `gazestab run --config config/vcan.toml` for SECONDS (default 10),
# moves the torso yaw back and forth at 10 deg/s as another host would (cangen), and prints the
# bus in candump's -L format beside the daemon's lines. While it runs, the daemon answers
# `gazestab ctl /dev/shm/gazestab-vcan-demo/ctl.sock status` (docs/control.md) inside the same
# machine, e.g. tools/vcan.sh sh -c 'tools/vcan-demo.sh 20 & sleep 8;
#   build/bin/gazestab ctl /dev/shm/gazestab-vcan-demo/ctl.sock status; wait'
# Exit status: the daemon's.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${GAZESTAB_BIN:-$root/build/bin}"
seconds="${1:-10}"
if [ -z "${GAZESTAB_VCAN_PATH:-}" ]; then exec "$root/tools/vcan.sh" "$0" "$@"; fi

dir=/dev/shm/gazestab-vcan-demo
robot="$root/config/robots/icub-v2.toml"
rm -rf "$dir" && mkdir -p "$dir"
pids=()
trap 'kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT

candump -L vcan0 &
pids+=($!)
"$bin/gazestab-boards" --robot "$robot" --iface vcan0 2>"$dir/boards.err" &
pids+=($!)
"$bin/gazestab-mtx" --gyro 0 0 0 --link "$dir/imu" >"$dir/mtx.out" &
pids+=($!)
for _ in $(seq 50); do [ -e "$dir/imu" ] && break; sleep 0.1; done

torso_host() {  # torso yaw in velocity mode, then +-10 deg/s for 2 s each, a frame every 20 ms
  cansend vcan0 "$("$bin/gazestab-can" mode --robot "$robot" torso_yaw velocity)"
  local speed=10 frame data
  while true; do
    frame="$("$bin/gazestab-can" velocity --robot "$robot" torso_yaw "$speed")"
    data="${frame#*#}"
    # One cangen per leg: a cansend per frame forks too slowly in a guest, and the board's
    # velocity watchdog would stop the torso between frames.
    cangen vcan0 -g 20 -n 100 -I "${frame%%#*}" -D "$data" -L $((${#data} / 2))
    speed=$((-speed))
  done
}
torso_host &
pids+=($!)
"$bin/gazestab" run --config "$root/config/vcan.toml" --duration "$seconds"
