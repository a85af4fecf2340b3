#!/usr/bin/env bash
# tools/deploy/check-package.sh BUILD_DIR: makes BUILD_DIR's Debian package with cpack (the tree's
# architecture: amd64 from build/, arm64 from build-aarch64/), then checks it without installing it:
#   - `dpkg-deb -c` lists every program in /usr/bin, the settings and robot descriptions in
#     /etc/gazestab (and the control archive names them as conffiles), the unit and the udev rule;
#   - `dpkg-deb -f` Depends names the shared libraries' packages (shlibdeps: libc6, libfmt9) and
#     iproute2 and passwd, and nothing of the simulator (OpenCV) in a cross package;
#   - the extracted daemon (under qemu-user for another architecture) prints its --version and
#     accepts the extracted /etc/gazestab/gazestab.toml with check-config.
# Prints the package's path and size. `dpkg -i` is left to the person deploying (it changes the
# machine: docs/deployment.md).
set -euo pipefail
build="$(cd "${1:?usage: tools/deploy/check-package.sh BUILD_DIR}" && pwd)"
status=0
fail() { echo "check-package: FAIL: $*" >&2; status=1; }

arch="$(sed -n 's/^set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE "\(.*\)")$/\1/p' "$build/CPackConfig.cmake")"
version="$(sed -n 's/^set(CPACK_PACKAGE_VERSION "\(.*\)")$/\1/p' "$build/CPackConfig.cmake")"
deb="$build/packages/gazestab_${version}_${arch}.deb"
emulator=""  # another architecture's daemon runs under qemu-user (tools/cross-setup.sh installs it)
if [ "$arch" != "$(dpkg --print-architecture)" ]; then
  case "$arch" in
    arm64) emulator=qemu-aarch64 ;;
    armhf) emulator=qemu-arm ;;
    *) echo "check-package: no qemu-user known for $arch" >&2; exit 1 ;;
  esac
fi

# dpkg-shlibdeps looks the libraries up for DEB_HOST_ARCH (the multiarch paths of cross-setup.sh).
rm -f "$deb"
DEB_HOST_ARCH="$arch" cpack --config "$build/CPackConfig.cmake" -B "$build/packages" >"$build/packages.log" 2>&1 ||
  { cat "$build/packages.log" >&2; echo "check-package: cpack failed" >&2; exit 1; }
[ -f "$deb" ] || { echo "check-package: cpack made no $deb" >&2; exit 1; }

contents="$(dpkg-deb -c "$deb" | awk '{print $NF}' | sed 's|^\./|/|')"
for program in $(cat "$build/programs.txt"); do  # cmake/Install.cmake writes the list
  grep -qx "/usr/bin/$program" <<<"$contents" || fail "/usr/bin/$program not in the package"
done
for f in /etc/gazestab/gazestab.toml /etc/gazestab/sim.toml /etc/gazestab/robots/icub-v2.toml \
         /usr/lib/systemd/system/gazestab.service /usr/lib/udev/rules.d/60-gazestab-ftdi-latency.rules \
         /usr/lib/udev/rules.d/61-gazestab-cpu-latency.rules \
         /usr/share/doc/gazestab/deployment.md; do
  grep -qx "$f" <<<"$contents" || fail "$f not in the package"
done
control="$(mktemp -d /tmp/gazestab-package-XXXXXX)"
trap 'rm -rf "$control"' EXIT
dpkg-deb -e "$deb" "$control/DEBIAN"
grep -qx /etc/gazestab/gazestab.toml "$control/DEBIAN/conffiles" || fail "gazestab.toml is not a conffile"

depends="$(dpkg-deb -f "$deb" Depends)"
for package in libc6 libfmt9 iproute2 passwd; do
  grep -q "\b$package\b" <<<"$depends" || fail "Depends lacks $package: $depends"
done
if [ -n "$emulator" ] && grep -q opencv <<<"$depends"; then fail "the cross package depends on OpenCV: $depends"; fi

root="$control/root"
dpkg-deb -x "$deb" "$root"
line="$($emulator "$root/usr/bin/gazestab" --version 2>&1)" || fail "gazestab --version: $line"
grep -Eq '^gazestab [0-9]+\.[0-9]+\.[0-9]+ \(git [^ )]+\)$' <<<"$line" || fail "gazestab --version printed: $line"
out="$($emulator "$root/usr/bin/gazestab" check-config "$root/etc/gazestab/gazestab.toml" 2>&1)" ||
  fail "check-config of the packaged settings: $out"

echo "check-package: $deb ($(stat -c %s "$deb") bytes, $(wc -l <<<"$contents") entries; Depends: $depends)"
exit "$status"
