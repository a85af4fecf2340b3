#!/usr/bin/env bash
# tools/check-layers.py on a copy of the tree: passes as shipped, and fails, naming the file or
# the target, on each planted violation (an include pointing up, the control path including the
# simulated world, a core library linking toml++).
set -euo pipefail
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$src"/{CMakeLists.txt,cmake,hal,drivers,src,tools,config} "$work"/
check="python3 $src/tools/check-layers.py --root"

expect_violation() {  # what, pattern, command...
  local what=$1 pattern=$2 out
  shift 2
  if out=$("$@" 2>&1); then echo "FAIL: $what was not refused"; exit 1; fi
  grep -q -- "$pattern" <<<"$out" || { echo "FAIL: $what: no '$pattern' in:"; echo "$out"; exit 1; }
  echo "ok: $what refused"
}
graph() {  # configures the copy, prints the path of its link graph
  cmake -S "$work" -B "$work/build" -DGAZESTAB_BUILD_TESTS=OFF --graphviz="$work/build/graph.dot" >/dev/null
  echo "$work/build/graph.dot"
}

$check "$work" --graph "$(graph)"
echo "ok: the shipped tree passes"

cp "$work/hal/os/clock.hpp" "$work/clock.hpp.orig"
echo '#include "config/toml_reader.hpp"' >>"$work/hal/os/clock.hpp"
expect_violation "hal including src/config" "hal/os/clock.hpp:.*hal/ must not include src/" $check "$work"
cp "$work/clock.hpp.orig" "$work/hal/os/clock.hpp"

echo '#include "robot/robot_description.hpp"' >>"$work/drivers/xsens_mt/mt_frame.hpp"
expect_violation "drivers including src" "drivers/xsens_mt/mt_frame.hpp:.*drivers/ must not include src/" $check "$work"
sed -i '$d' "$work/drivers/xsens_mt/mt_frame.hpp"

echo '#include "sim/sim_head.hpp"' >>"$work/src/estimation/kff.hpp"
expect_violation "the control path including the simulation" "control path (src/estimation) must not include src/sim" \
  $check "$work"
sed -i '$d' "$work/src/estimation/kff.hpp"

echo 'target_link_libraries(gazestab_kinematics PUBLIC tomlplusplus::tomlplusplus)' >>"$work/src/kinematics/CMakeLists.txt"
expect_violation "a core library linking toml++" "gazestab_kinematics (src/kinematics) links tomlplusplus" \
  $check "$work" --graph "$(graph)"
