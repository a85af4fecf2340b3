#!/bin/sh
# install_verify_test.sh BUILD_DIR PROGRAM...: `cmake --install BUILD_DIR --prefix T` into a fresh
# temporary prefix T, then checks what an installed system relies on:
#   - every PROGRAM in T/bin, and its --version line "<program> <version> (git <revision>)";
#   - the settings (gazestab.toml, sim.toml, robots/) in T/etc/gazestab, the unit in
#     T/lib/systemd/system, the udev rule, the docs and the drop-in example in T/share/doc/gazestab;
#   - the installed daemon's default settings file is T/etc/gazestab/gazestab.toml (never the build
#     tree's) and `T/bin/gazestab check-config T/etc/gazestab/gazestab.toml` accepts it (its robot
#     description found relative to it), as a copy elsewhere (the robot found in T/etc/gazestab/robots);
#   - the unit's ExecStart names T/bin/gazestab and T/etc/gazestab/gazestab.toml, and
#     `systemd-analyze verify` accepts the installed unit (which also checks that the ExecStart and
#     ExecStartPre binaries exist), alone and with the CPUAffinity= drop-in, printing nothing.
# Fails (never skips) without systemd-analyze.
set -u
build=$1
shift
fail() { echo "FAIL: $*"; status=1; }
status=0
T=$(mktemp -d "${TMPDIR:-/tmp}/gazestab-install.XXXXXX")
trap 'rm -rf "$T"' EXIT

cmake --install "$build" --prefix "$T" >"$T.log" 2>&1 || { cat "$T.log"; rm -f "$T.log"; echo "FAIL: cmake --install"; exit 1; }
rm -f "$T.log"

for program in "$@"; do
  [ -x "$T/bin/$program" ] || { fail "$T/bin/$program not installed"; continue; }
  line=$("$T/bin/$program" --version 2>&1)
  echo "$line" | grep -Eq "^$program [0-9]+\.[0-9]+\.[0-9]+ \(git [^ )]+\)$" || fail "$program --version printed: $line"
done
for f in etc/gazestab/gazestab.toml etc/gazestab/sim.toml etc/gazestab/robots/icub-v2.toml \
         etc/gazestab/robots/icub-v1.toml lib/systemd/system/gazestab.service \
         lib/udev/rules.d/60-gazestab-ftdi-latency.rules lib/udev/rules.d/61-gazestab-cpu-latency.rules \
         share/doc/gazestab/deployment.md \
         share/doc/gazestab/examples/cpu-affinity.conf; do
  [ -f "$T/$f" ] || fail "$T/$f not installed"
done

help=$("$T/bin/gazestab" run --help 2>&1)
echo "$help" | grep -q "$T/etc/gazestab/gazestab.toml" || fail "the default settings file is not $T/etc/gazestab/gazestab.toml: $help"
# stdout only: a missing /var/log/gazestab is a warning on stderr (the unit's LogsDirectory= makes it).
out=$("$T/bin/gazestab" check-config "$T/etc/gazestab/gazestab.toml" 2>"$T/check.err") || fail "check-config: $out $(cat "$T/check.err")"
[ "$out" = "$T/etc/gazestab/gazestab.toml: ok" ] || fail "check-config printed: $out"
# A settings file elsewhere naming robots/icub-v2.toml: the installed robots/ serves it.
mkdir "$T/elsewhere"
cp "$T/etc/gazestab/gazestab.toml" "$T/elsewhere/mine.toml"
out=$("$T/bin/gazestab" check-config "$T/elsewhere/mine.toml" 2>&1) || fail "the installed robots/ not found: $out"

unit="$T/lib/systemd/system/gazestab.service"
grep -qx "ExecStart=$T/bin/gazestab run --config $T/etc/gazestab/gazestab.toml" "$unit" ||
  fail "ExecStart of the installed unit: $(grep ExecStart= "$unit")"
analyze=/usr/bin/systemd-analyze
[ -x "$analyze" ] || { echo "FAIL: $analyze missing (apt-get install systemd)"; exit 1; }
out=$("$analyze" verify "$unit" 2>&1) || fail "systemd-analyze verify: $out"
[ -z "$out" ] || fail "systemd-analyze verify said: $out"
mkdir -p "$T/lib/systemd/system/gazestab.service.d"
cp "$T/share/doc/gazestab/examples/cpu-affinity.conf" "$T/lib/systemd/system/gazestab.service.d/"
out=$("$analyze" verify "$unit" 2>&1) || fail "systemd-analyze verify with the drop-in: $out"
[ -z "$out" ] || fail "systemd-analyze verify with the drop-in said: $out"

[ $status -eq 0 ] && echo "installed to a temporary prefix: programs, settings, unit verified"
exit $status
