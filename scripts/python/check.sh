#!/usr/bin/env bash
# The Python module's check: the wheel built once with maturin (the dev profile, in the
# workspace's target dir, so `cargo test`'s compiled dependencies are reused), installed
# into a venv, then pytest on python/tests: the API on the simulator, bad input, ate
# against evo's APE in process, FilterPy's EKF on ekf's filter model against estimate in
# process, a campaign's shards on a Dask LocalCluster. The venv is the evo check's (evo,
# numpy and scipy installed once; $ODOCAB_PY_VENV for another).
# Prints one `test result:` line with pytest's counts; the wheel's build time and
# pytest's on stderr.
#
#   bash scripts/python/check.sh [PYTEST ARGS...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${ODOCAB_PY_VENV:-$target/evo-venv}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-python.XXXXXX")"
reported=0
finish() {
    status=$?
    if [ "$reported" = 0 ]; then
        echo "test result: FAILED. 0 passed; 1 failed (python module: setup or wheel build)"
    fi
    rm -rf "$work"
    exit "$status"
}
trap finish EXIT

# Made again when its pip cannot run (a venv moved or half made: its scripts' #! lines
# name the old place).
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
    python3 -m venv --clear "$venv"
fi
# Pinned: the versions this check was written against (evo, numpy, scipy as the evo check;
# filterpy 1.4.5 is FilterPy's last release).
"$venv/bin/pip" install --quiet --disable-pip-version-check \
    evo==1.38.1 numpy==2.4.6 scipy==1.17.1 filterpy==1.4.5 \
    maturin==1.16.0 pytest==9.2.0 "dask[distributed]==2026.11.0"

cd "$root"
start=$(date +%s.%N)
rm -rf "$work/wheels"
"$venv/bin/maturin" build --quiet --profile dev --manifest-path python/Cargo.toml \
    --interpreter "$venv/bin/python" --out "$work/wheels" >&2
built=$(date +%s.%N)
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps --force-reinstall \
    "$work"/wheels/odocab-*.whl
# evo keeps its settings in ~/.evo and matplotlib its cache under ~: a home of the check's
# own, as the evo check does.
mkdir -p "$venv/home"
status=0
(cd "$work" && HOME="$venv/home" MPLBACKEND=Agg "$venv/bin/python" -m pytest -q \
    -p no:cacheprovider --junitxml="$work/junit.xml" "$root/python/tests" "$@") >&2 \
    || status=$?
done_at=$(date +%s.%N)
awk -v a="$start" -v b="$built" -v c="$done_at" \
    'BEGIN { printf "python: wheel built in %.1f s, pytest %.1f s\n", b - a, c - b }' >&2
"$venv/bin/python" - "$work/junit.xml" "$status" <<'PY'
import sys
import xml.etree.ElementTree as ET

status = int(sys.argv[2])
try:
    root = ET.parse(sys.argv[1]).getroot()
    suite = root if root.tag == "testsuite" else root.find("testsuite")
    tests, skipped = int(suite.get("tests")), int(suite.get("skipped"))
    failed = int(suite.get("failures")) + int(suite.get("errors"))
except (OSError, ET.ParseError, AttributeError, TypeError):
    tests, skipped, failed = 0, 0, 1
# A skipped test is not a pass: the check installs everything the tests import.
failed += skipped
if status != 0 and failed == 0:
    failed = 1
passed = tests - failed
verdict = "ok" if failed == 0 and passed > 0 else "FAILED"
print(f"test result: {verdict}. {passed} passed; {failed} failed (python module: pytest)")
PY
reported=1
exit "$status"
