#!/usr/bin/env bash
# Runs every gazestab test on a fresh Debian 12 machine: installs missing packages, builds into
# build/ (warnings as errors), checks the layering (tools/check-layers.py), runs the unit and pty
# tests with ctest, then the vcan tests with
# ctest inside user-mode Linux (tools/vcan-uml.sh), where real SocketCAN and vcan0 exist.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build="${GAZESTAB_BUILD_DIR:-$root/build}"
jobs="$(nproc)"

tools/install-deps.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DGAZESTAB_WERROR=ON \
  --graphviz="$build/graph/gazestab.dot" >/dev/null
cmake --build "$build" -j"$jobs"

status=0
echo "== layering (include lines and link graph)"
tools/check-layers.py --graph "$build/graph/gazestab.dot" || status=1

echo "== unit and pty tests"
ctest --test-dir "$build" -LE vcan -j"$jobs" --output-on-failure || status=1

echo "== vcan tests (real SocketCAN inside user-mode Linux)"
vcan_count=$(ctest --test-dir "$build" -N -L vcan | sed -n 's/^Total Tests: //p')
if [ "${vcan_count:-0}" -eq 0 ]; then
  echo "test.sh: no vcan tests were found; refusing to pass without them" >&2
  status=1
else
  tools/vcan-uml.sh ctest --test-dir "$build" -L vcan --output-on-failure || status=1
fi
exit "$status"
