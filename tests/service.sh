# Sourced by the host scripts (tests/python/run.sh, tests/c/run.sh): a service of their
# own for the hosts, stopped on every exit path, and the hosts printed in docs/protocol.md.
#
# Needs `root` (the repository) set; sets `service_pid`, and kills `host_pid` too when
# the caller sets it.

service_pid=""
host_pid=""

# start_service BINARY NAME: `BINARY serve --service NAME` in the background.
start_service() {
    "$1" serve --service "$2" &
    service_pid=$!
}

# Stops the host (if running) and the service: SIGTERM ends the service's WaitSet; it
# gets 5 s, then SIGKILL.
stop_service() {
    if [ -n "$host_pid" ]; then
        kill -TERM "$host_pid" 2>/dev/null
        wait "$host_pid" 2>/dev/null
        host_pid=""
    fi
    [ -n "$service_pid" ] || return 0
    kill -TERM "$service_pid" 2>/dev/null
    for _ in $(seq 50); do
        kill -0 "$service_pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$service_pid" 2>/dev/null; then
        echo "run.sh: the service ignored SIGTERM for 5 s; killing it" >&2
        kill -KILL "$service_pid" 2>/dev/null
    fi
    wait "$service_pid" 2>/dev/null
    service_pid=""
}

# doc_block MARKER: the fenced code block after `<!-- MARKER -->` in docs/protocol.md,
# exactly as printed there.
doc_block() {
    sed -n "/<!-- $1 -->/,/^\`\`\`\$/p" "$root/docs/protocol.md" | sed '1,2d;$d'
}
