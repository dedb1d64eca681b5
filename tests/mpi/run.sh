#!/usr/bin/env bash
# The population-balance host across MPI ranks gives the single-process result.
#
#   SERIAL_BIN=path/to/host-example MPI_BIN=path/to/host-example-built-with-mpi tests/mpi/run.sh
#
# Runs one small `pbe` configuration (3 classes, 2 members each, 4 trajectories a pair)
# with the build without MPI, then with `mpirun -np 2` and the `mpi` build, each with a
# fresh kernel cache, and compares the kernel table and the distributions byte for byte,
# and the summary and the cache entry with their wall times and paths left out. Then one
# rank's service is made to fail (rank 1 gets EASD_BIN=/nonexistent): the job must end
# (no hang), non-zero, with one error line from rank 0 naming rank 1. Exit status 0 when
# all holds; the wall times of both runs are printed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
serial="${SERIAL_BIN:-$root/target/debug/host-example}"
parallel="${MPI_BIN:-$root/target/debug/host-example}"
for bin in "$serial" "$parallel"; do
    if [ ! -x "$bin" ]; then
        echo "run.sh: no host-example binary at $bin" >&2
        exit 2
    fi
done
mpirun_options=(--oversubscribe)
if [ "$(id -u)" = 0 ]; then
    mpirun_options+=(--allow-run-as-root)
fi
small=(--classes 2,4,8 --initial-sizes 2,4 --ensemble 2 --samples 4 --duration 300)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

run_timed() {
    local label="$1"
    shift
    local start end
    start=$(date +%s%N)
    "$@" >"$work/$label.json"
    end=$(date +%s%N)
    echo "$label: $(((end - start) / 1000000)) ms wall ($*)"
}

run_timed serial "$serial" pbe "${small[@]}" --out "$work/serial" --cache "$work/serial/cache"
run_timed mpi-np2 timeout 300 mpirun "${mpirun_options[@]}" -np 2 \
    "$parallel" pbe "${small[@]}" --out "$work/mpi" --cache "$work/mpi/cache"

status=0
for file in pbe-kernel.csv pbe-distribution.csv; do
    if cmp "$work/serial/$file" "$work/mpi/$file"; then
        echo "$file: identical"
    else
        echo "$file: the MPI run differs from the serial one" >&2
        status=1
    fi
done
python3 - "$work" <<'EOF' || status=1
import json, pathlib, sys

work = pathlib.Path(sys.argv[1])
# Wall times and the paths of the two output folders are the only fields allowed to differ.
varying = {"wall_s", "kernel_wall_s", "kernel_cache", "outputs"}

def without_varying(value):
    return {k: v for k, v in value.items() if k not in varying}

def cache_entry(run):
    entries = list((work / run / "cache").glob("kernel-*.json"))
    assert len(entries) == 1, f"{run}: {len(entries)} cache entries"
    return entries[0].name, without_varying(json.loads(entries[0].read_text()))

ok = True
serial, parallel = (json.loads((work / f"{r}.json").read_text()) for r in ("serial", "mpi-np2"))
if without_varying(serial) != without_varying(parallel):
    print("pbe summary: the MPI run differs from the serial one", file=sys.stderr)
    ok = False
else:
    print("pbe summary: identical but for wall times and paths")
if cache_entry("serial") != cache_entry("mpi"):
    print("kernel cache: the MPI run's entry differs from the serial one", file=sys.stderr)
    ok = False
else:
    print("kernel cache: same file name, identical but for the wall time")
sys.exit(0 if ok else 1)
EOF

# A rank whose service cannot start: rank 0 reports it in one line, the job ends non-zero.
set +e
timeout 300 mpirun "${mpirun_options[@]}" -np 1 "$parallel" pbe "${small[@]}" \
    --out "$work/fail" --cache "$work/fail/cache" : \
    -np 1 -x EASD_BIN=/nonexistent "$parallel" pbe "${small[@]}" \
    --out "$work/fail" --cache "$work/fail/cache" >"$work/fail.out" 2>"$work/fail.err"
code=$?
set -e
errors=$(grep -c '^host-example: error:' "$work/fail.err" || true)
if [ "$code" = 0 ] || [ "$code" = 124 ] || [ "$errors" != 1 ] ||
    ! grep -q '^host-example: error: rank 1: cannot start the service' "$work/fail.err"; then
    echo "failing rank: expected one error line naming rank 1 and a non-zero exit, got exit $code:" >&2
    cat "$work/fail.err" >&2
    status=1
else
    echo "failing rank: exit $code, one line: $(grep '^host-example: error:' "$work/fail.err")"
fi
if [ -e "$work/fail/cache" ] && [ -n "$(ls -A "$work/fail/cache")" ]; then
    echo "failing rank: a cache entry was written" >&2
    status=1
fi
exit $status
