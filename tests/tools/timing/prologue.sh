# Sourced by this directory's tests (ARGS: GAZESTAB SOURCE_DIR): $gazestab, $src, fail (records
# a failure in $status), and a temporary directory $T removed at exit.
set -u
gazestab=$1
src=$2
status=0
fail() { echo "FAIL: $*"; status=1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/gazestab-timing-test.XXXXXX")
trap 'rm -rf "$T"' EXIT
