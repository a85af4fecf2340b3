#!/usr/bin/env bash
# Sets gazestab up on a fresh Debian 12 machine (as root or with sudo): installs the Debian
# packages it needs, builds into build/, then runs the main job: the stabilizer in real time
# against the in-process simulated head (config/sim.toml) for 10 seconds.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
echo "== gazestab run --config config/sim.toml --duration 10"
exec build/bin/gazestab run --config config/sim.toml --duration 10
