#!/usr/bin/env bash
# soak.sh MINUTES [SEED] [KINDS]
#
# The soak of issue 12 (Deliver 8): inside tools/vcan.sh (vcan0), `gazestab run` at 1 kHz
# (command divider 10: VELOCITY_MOVE at 100 Hz, the bus load checked) against gazestab-boards
# and gazestab-mtx, driven by `gazestab-faults soak` (tools/faults): the torso host sways torso
# yaw +-10 deg/s, and faults drawn from the list (bus-off, error-passive, random burst, boards
# killed and restarted with and without firmware defaults, garbage encoder broadcasts, another
# host commanding eyes version, NaN and absurd gyro) are injected 2-6 s apart, each once the
# previous has recovered (or 15 s passed). At the end the daemon gets SIGTERM, SIGINT or SIGHUP.
# Prints each fault with its time to the safe state (every head VELOCITY_MOVE zero, from the
# bus) and to recovery (a non-zero command again), the daemon's event lines, then the report:
# RSS at start and end (/proc), cycles and overruns, the counters, per fault kind the count
# injected and detected (a daemon log line while it lasted), the longest times.
#   SEED   the draw's seed (default: from the clock; printed, so a run replays)
#   KINDS  comma-separated subset of the kinds (default: all), e.g. bus_off,boards_killed
# Environment: GAZESTAB_BUILD_DIR (default build/). Exit: the driver's (0 pass, 1 fail, 2 set-up),
# or tools/vcan.sh's (125: no vcan on this host).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GAZESTAB_BUILD_DIR:-$root/build}"
[ $# -ge 1 ] || { sed -n '2,/^set -e/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//' >&2; exit 2; }
minutes="$1"
seed="${2:-$(( $(date +%s) % 100000 ))}"
kinds="${3:-}"
for exe in gazestab gazestab-boards gazestab-mtx gazestab-faults; do
  [ -x "$build/bin/$exe" ] || { echo "soak.sh: $build/bin/$exe not built (cmake --build $build)" >&2; exit 2; }
done
work="$(mktemp -d "${TMPDIR:-/tmp}/gazestab-soak-XXXXXX")"
echo "soak.sh: $minutes min, seed $seed, work dir $work"
status=0
VCAN_TIMEOUT=$(( ${minutes%.*} * 60 + 600 )) "$root/tools/vcan.sh" "$build/bin/gazestab-faults" soak \
  --minutes "$minutes" --seed "$seed" ${kinds:+--kinds "$kinds"} \
  --daemon "$build/bin/gazestab" --boards "$build/bin/gazestab-boards" --mtx "$build/bin/gazestab-mtx" \
  --robot "$root/config/robots/icub-v2.toml" --config "$root/config/gazestab.toml" \
  --work-dir "$work" || status=$?
exit "$status"
