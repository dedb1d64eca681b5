#!/usr/bin/env bash
# Builds the C client library (crate protocol/c), compiles the minimal C host printed in
# docs/protocol.md ("Writing a host") against docs/easd_client.h with warnings as errors,
# and runs it against a fresh `easd serve`.
#
#   EASD_BIN=path/to/easd tests/c/run.sh      (default: target/debug/host-example)
#
# Exits with the host's status; stops the service on every exit path.
set -u

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${EASD_BIN:-$root/target/debug/host-example}"
cc="${CC:-cc}"
name="c-$$"
work="$(mktemp -d)"

# shellcheck source=../service.sh
. "$root/tests/service.sh"
finish() {
    stop_service
    rm -rf "$work"
}
trap finish EXIT

if [ ! -x "$bin" ]; then
    echo "run.sh: no service binary at $bin (cargo build -p host-example, or set EASD_BIN)" >&2
    exit 2
fi
(cd "$root" && cargo build -q -p easd-c) || exit 1
library="$root/target/debug/libeasd_c.a"

doc_block minimal-c-host >"$work/host.c"
# The system libraries of Rust's standard library on Linux (see docs/easd_client.h).
"$cc" -std=c11 -Wall -Wextra -Werror -I"$root/docs" "$work/host.c" "$library" \
    -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc -o "$work/host" || exit 1

start_service "$bin" "$name"
timeout "${EASD_HOST_TIMEOUT:-120}" "$work/host" "$name"
status=$?
[ "$status" -eq 124 ] && echo "run.sh: the C host did not finish within ${EASD_HOST_TIMEOUT:-120} s" >&2
exit "$status"
