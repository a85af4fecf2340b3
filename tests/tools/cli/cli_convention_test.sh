#!/usr/bin/env bash
# The command-line convention (docs/cli.md) through the real programs: --version and --help (with
# defaults) everywhere, exit 0/1/2, an option before or after the subcommand, the settings file
# positional or --config, non-finite and out-of-range numbers refused naming the option, angles
# outside the joint limits refused, deg/s for gazestab-mtx --gyro, loader errors naming the file,
# the line, the key (with a suggestion) and the errno text.
#   cli_convention_test.sh SOURCE_DIR NAME=PROGRAM...   (every program the build made)
set -u
src=$1
shift
declare -A exe
for pair in "$@"; do exe[${pair%%=*}]=${pair#*=}; done
status=0
fail() { echo "FAIL: $*"; status=1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gazestab-cli-test.XXXXXX")
trap 'rm -rf "$T"' EXIT
robot=$src/config/robots/icub-v2.toml

# expect STATUS REGEX PROGRAM ARGS...: PROGRAM's exit status is STATUS and its stdout+stderr
# match the extended REGEX.
expect() {
  local want=$1 pattern=$2 program=$3
  shift 3
  local out rc
  out=$(timeout 60 "${exe[$program]}" "$@" 2>&1 </dev/null)
  rc=$?
  [ "$rc" -eq "$want" ] || { fail "$program $*: exit $rc, not $want: $out"; return; }
  grep -Eq -- "$pattern" <<<"$out" || fail "$program $*: output lacks /$pattern/: $out"
}

for program in "${!exe[@]}"; do
  expect 0 "^$program [0-9]+\.[0-9]+\.[0-9]+ \(git " "$program" --version
  expect 0 "Usage: " "$program" --help
  expect 2 "." "$program" --bogus-option
done
# --help shows defaults and units.
expect 0 '--baud UINT=115200 +bit/s' gazestab-imu dump --help
expect 0 '--gyro FLOAT:FINITE=\[0,0,0\] x 3' gazestab-mtx --help
expect 0 'constant rate of turn X Y Z, deg/s' gazestab-mtx --help
expect 0 'run and check-system default to' gazestab run --help

# gazestab-can: --robot before or after the subcommand; speeds checked.
expect 0 '^002#1C03000100$' gazestab-can --robot "$robot" velocity neck_yaw 1
expect 0 '^002#1C03000100$' gazestab-can velocity --robot "$robot" neck_yaw 1
expect 0 '^002#1C03000100$' gazestab-can velocity neck_yaw 1 --robot "$robot"
expect 2 'DEG_PER_S: nan is not a finite number' gazestab-can velocity --robot "$robot" neck_yaw nan
expect 2 "DEG_PER_S: 1e\+09 deg/s is beyond neck_yaw's 200 deg/s \(max_vel_deg_s\)" \
  gazestab-can velocity --robot "$robot" neck_yaw 1e9
expect 2 "beyond eyes_version's 224.99.* deg/s \(what VELOCITY_MOVE carries\)" \
  gazestab-can velocity --robot "$robot" eyes_version 300
expect 2 '--accel: .*beyond what VELOCITY_MOVE carries' gazestab-can velocity --robot "$robot" eyes_version 10 --accel 1e6
expect 2 '--accel: -1 is outside \[0, 1e\+12\] deg/s\^2' gazestab-can velocity --robot "$robot" eyes_version 10 --accel -1
expect 2 '--robot is required' gazestab-can velocity neck_yaw 1
expect 2 "MODE: unknown control mode 'bogus'" gazestab-can --robot "$robot" mode neck_yaw bogus

# gazestab-kin: angles within the joints' limits.
expect 2 'refused: --head: eyes_vergence = 200 deg is outside its limits \[0, 50\] deg' \
  gazestab-kin --robot "$robot" --head 0 0 0 0 0 200
expect 2 'refused: --torso: torso_pitch = -30 deg is outside' gazestab-kin --robot "$robot" --torso 0 0 -30 --head 0 0 0 0 0 10
expect 2 '--head: inf is not a finite number' gazestab-kin --robot "$robot" --head 0 0 0 0 0 inf
expect 0 '"x_fp"' gazestab-kin --robot "$robot" --head 0 0 0 0 0 10

# gazestab-imu: --mode/--settings before or after the subcommand, refused layouts exit 2.
expect 2 '--mode/--settings: this MTData layout is not supported' gazestab-imu --mode 0xFFFF decode "$T/none.bin"
expect 2 '--mode/--settings: this MTData layout is not supported' gazestab-imu decode "$T/none.bin" --mode 0xFFFF

# gazestab-mtx: deg/s, finite.
expect 2 '--gyro: nan is not a finite number' gazestab-mtx --gyro 0 nan 0
expect 2 '--stop-after: -1 is outside' gazestab-mtx --stop-after -1

# gazestab-boards: --home within the limits.
expect 2 'refused: --home: neck_yaw = 90 deg is outside its limits \[-50, 50\] deg' \
  gazestab-boards --robot "$robot" --iface none0 --home neck_yaw=90
expect 2 "refused: --home: bad degrees in 'neck_yaw=fast'" gazestab-boards --robot "$robot" --iface none0 --home neck_yaw=fast

# gazestab: the settings file positional or --config, before or after the subcommand.
for args in "check-config $src/config/sim.toml" "check-config --config $src/config/sim.toml" \
            "--config $src/config/sim.toml check-config" "$src/config/sim.toml check-config"; do
  # shellcheck disable=SC2086
  expect 0 'sim.toml: ok' gazestab $args
done
expect 0 'stopped; velocity references zero' gazestab run "$src/config/sim.toml" --duration 0.2 --control-socket ""
expect 2 'check-config: a settings file is required \(CONFIG or --config CONFIG\)' gazestab check-config
expect 2 '--duration: nan is not a finite number above 0' gazestab run --duration nan
expect 2 '--rate: 1e6 is outside \[10, 4000\] Hz' gazestab bench-loop "$src/config/sim.toml" --rate 1e6 --duration 1 --json "$T/b.json"
expect 2 'gazestab: refused: .*icub-v2.toml: this is a robot description \(config/robots/\*.toml\), not settings' \
  gazestab check-config "$robot"
expect 2 "refused: $T/none.toml: cannot be opened for reading: No such file or directory" gazestab check-config "$T/none.toml"
# A typo'd key is named, with the closest known key, before the key it hides is missing; a range
# refusal carries its line. A full file of its own in a temporary directory (sim.toml includes
# gazestab.toml), the robot named by its absolute path.
sed "s|^robot = \"robots/icub-v2.toml\"|robot = \"$robot\"|; s|^rate_hz = |rate_hx = |" "$src/config/gazestab.toml" >"$T/typo.toml"
line=$(grep -n '^rate_hx = ' "$T/typo.toml" | cut -d: -f1)
expect 2 "$T/typo.toml:$line: loop.rate_hx: unknown key 'rate_hx' \(did you mean 'rate_hz'\?\)" gazestab check-config "$T/typo.toml"
sed "s|^robot = \"robots/icub-v2.toml\"|robot = \"$robot\"|; s|^rate_hz = [0-9.]*|rate_hz = 5000.0|" "$src/config/gazestab.toml" >"$T/range.toml"
expect 2 "$T/range.toml:$line: loop.rate_hz: 5000 is out of range \[10, 4000\]" gazestab check-config "$T/range.toml"
# ... and the robot description's loader likewise.
sed 's/^name = "icub-v2"/nme = "icub-v2"/' "$robot" >"$T/robot.toml"
expect 2 "$T/robot.toml:8: robot.nme: unknown key 'nme' \(did you mean 'name'\?\)" gazestab-kin --robot "$T/robot.toml" --head 0 0 0 0 0 10
expect 2 'this is a settings file, not a robot description' gazestab-can --robot "$src/config/gazestab.toml" velocity neck_yaw 1

# The other tools' numbers and usage.
expect 2 "refused: --seeds must be N or N-M" gazestab-identify-sweep --seeds abc
expect 2 '--minutes: nan is outside' gazestab-faults soak --minutes nan
if [ -n "${exe[gazestab-slip]:-}" ]; then
  expect 2 "--exp must be A, B or C, not 'Z'" gazestab-slip --exp Z
  expect 2 '--plant-spread: nan is outside \[0, 0.9\]' gazestab-slip --exp A --plant-spread nan
  expect 2 '--seconds: nan is outside \[0.1, 3600\] s' gazestab-adapt --seconds nan
  expect 2 '--yaw-deg: nan is outside' gazestab-render --yaw-deg nan --out "$T/r"
  expect 2 '--noise: -1 is outside' gazestab-sim --exp A --out "$T/s" --json "$T/s.json" --noise -1
fi

[ $status -eq 0 ] && echo "every program: --version, --help, exit 0/1/2, options around the subcommand, CONFIG or --config, numbers and angles checked, loader errors: ok"
exit $status
