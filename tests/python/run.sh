#!/usr/bin/env bash
# Runs the Python hosts (tests/python/host.py, then the minimal host printed in
# docs/protocol.md) against a fresh `easd serve`.
#
#   EASD_BIN=path/to/easd tests/python/run.sh      (default: target/release/easd)
#
# Starts the service under a name of its own (py-PID), runs the host against it, stops
# the service on every exit path and exits with the host's status. The service logs to
# stderr.
set -u

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${EASD_BIN:-$root/target/release/easd}"
python="${PYTHON:-python3}"
name="py-$$"

if [ ! -x "$bin" ]; then
    echo "run.sh: no easd binary at $bin (build it with cargo build --release -p easd, or set EASD_BIN)" >&2
    exit 2
fi

# shellcheck source=../service.sh
. "$root/tests/service.sh"
trap stop_service EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

start_service "$bin" "$name"

# The minimal host of docs/protocol.md ("Writing a host"), exactly as printed there.
minimal="$(mktemp)"
doc_block minimal-host >"$minimal"

status=0
for host in "$here/host.py" "$minimal"; do
    # In the background so that a signal to this script interrupts the wait at once.
    EASD_SERVICE_PID="$service_pid" timeout "${EASD_HOST_TIMEOUT:-300}" "$python" "$host" "$name" &
    host_pid=$!
    wait "$host_pid"
    status=$?
    host_pid=""
    if [ "$status" -eq 124 ]; then
        echo "run.sh: $host did not finish within ${EASD_HOST_TIMEOUT:-300} s" >&2
    fi
    [ "$status" -eq 0 ] || break
done
rm -f "$minimal"
stop_service
exit "$status"
