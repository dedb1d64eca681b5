#!/usr/bin/env python3
"""A minimal eASD host in Python: the protocol of docs/easd_protocol.h over iceoryx2 0.10.

Usage: host.py [SERVICE]   (or EASD_SERVICE=SERVICE host.py)

Connects to the running `easd serve --service SERVICE` and checks, in order:

1. hello: status OK, protocol version 1, a service description;
2. mobility of a touching rigid doublet settling broadside (two spheres of radius a at
   x = -a and x = +a, one body, gravity along -y): the doublet translates along -y without
   rotating, both spheres move with the body, the hydrodynamic force balances the external
   one, and the drag factor lambda = 2F / (6 pi eta a U) matches the exact broadside value
   2 (Y^A_11 + Y^A_12) = 1.4493 at contact (Jeffrey & Onishi; docs/physics.md) within 1e-3;
3. a request with a NaN position: status Error (3), code NonFinite (6), no entries;
4. the doublet again: answered as before (the service went on after the error);
5. every golden vector of tests/conformance/golden (the rule of tests/kit/golden.rs).

Exit status 0 when every check passes; 1 with a message naming the failed check otherwise;
2 when the service cannot be reached or does not answer in time. Every wait is bounded
(EASD_TIMEOUT seconds, default 30). If EASD_SERVICE_PID is set, the host also stops waiting
as soon as that process is gone.
"""

import ctypes
import glob
import json
import math
import os
import sys
import time

import iceoryx2 as iox2

# ---- wire types (docs/easd_protocol.h) ------------------------------------------------

PROTOCOL_VERSION = 1
MAX_EVENTS = 16
MESSAGE_LEN = 256

ENTRY_SPHERE, ENTRY_BODY = 1, 2
REQUEST_HELLO, REQUEST_MOBILITY = 1, 2
STATUS_OK, STATUS_ERROR = 0, 3
ERROR_NONE, ERROR_NON_FINITE = 0, 6
MODEL_AUTO, MODEL_MP_L2 = 0, 7

Vec3 = ctypes.c_double * 3


class WireEntry(ctypes.Structure):
    """One sphere or one body (176 bytes), SI units."""

    _fields_ = [
        ("kind", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("id", ctypes.c_uint64),
        ("body", ctypes.c_uint64),
        ("position", Vec3),  # m
        ("orientation", ctypes.c_double * 4),  # unit quaternion [w, x, y, z]
        ("velocity", Vec3),  # m/s
        ("angular_velocity", Vec3),  # rad/s
        ("force", Vec3),  # N (request: external; response: hydrodynamic)
        ("torque", Vec3),  # N m
    ]

    @classmethod
    def type_name(cls):
        return "easd::WireEntry@1"


class RequestHeader(ctypes.Structure):
    """The request header (128 bytes)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
        ("model", ctypes.c_uint32),
        ("boundary", ctypes.c_uint32),
        ("radius", ctypes.c_double),  # m
        ("viscosity", ctypes.c_double),  # Pa s
        ("box_length", ctypes.c_double),  # m
        ("duration", ctypes.c_double),  # s
        ("dt", ctypes.c_double),  # s
        ("contact_distance", ctypes.c_double),  # m
        ("sticking_probability", ctypes.c_double),
        ("seed", ctypes.c_uint64),
        ("integrator", ctypes.c_uint32),
        ("on_contact", ctypes.c_uint32),
        ("tolerance", ctypes.c_double),
        ("reserved", ctypes.c_uint64 * 3),
    ]

    @classmethod
    def type_name(cls):
        return "easd::RequestHeader@1"


class WireContact(ctypes.Structure):
    """A contact event (56 bytes)."""

    _fields_ = [
        ("time", ctypes.c_double),
        ("sphere_a", ctypes.c_uint64),
        ("sphere_b", ctypes.c_uint64),
        ("body_a", ctypes.c_uint64),
        ("body_b", ctypes.c_uint64),
        ("gap", ctypes.c_double),
        ("merged", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @classmethod
    def type_name(cls):
        return "easd::WireContact@1"


class ResponseHeader(ctypes.Structure):
    """The response header (1248 bytes)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
        ("status", ctypes.c_uint32),
        ("code", ctypes.c_uint32),
        ("model", ctypes.c_uint32),
        ("n_events", ctypes.c_uint32),
        ("events_dropped", ctypes.c_uint32),
        ("max_spheres", ctypes.c_uint32),
        ("wall_ns", ctypes.c_uint64),
        ("time_reached", ctypes.c_double),
        ("steps", ctypes.c_uint64),
        ("events", WireContact * MAX_EVENTS),
        ("message", ctypes.c_uint8 * MESSAGE_LEN),
        ("estimated_error", ctypes.c_double),
        ("reserved", ctypes.c_uint64 * 3),
    ]

    @classmethod
    def type_name(cls):
        return "easd::ResponseHeader@1"

    def message_text(self):
        raw = bytes(self.message)
        return raw.split(b"\0", 1)[0].decode("utf-8", "replace")


for _t, _size in ((WireEntry, 176), (RequestHeader, 128), (WireContact, 56), (ResponseHeader, 1248)):
    assert ctypes.sizeof(_t) == _size and ctypes.alignment(_t) == 8, _t.__name__


# ---- transport --------------------------------------------------------------------------


class CheckFailed(Exception):
    """A protocol or physics check failed."""


class Unreachable(Exception):
    """The service could not be reached or did not answer in time."""


def check(condition, what):
    if not condition:
        raise CheckFailed(what)


class Host:
    """A connection to one eASD service (what protocol/src/client.rs does, in Python)."""

    POLL = iox2.Duration.from_millis(100)
    # A request not picked up this long after it was sent was dropped on arrival: send it
    # again (docs/protocol.md, 5).
    RESEND_AFTER = 2.0

    def __init__(self, name, timeout, service_pid=None):
        self.name = name
        self.timeout = timeout
        self.service_pid = service_pid
        self.next_id = 1
        self.node = (
            iox2.NodeBuilder.new()
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        deadline = time.monotonic() + timeout
        last_error = None
        while True:
            try:
                self._open()
                return
            except Exception as error:  # the service is still starting (or absent)
                last_error = error
            if not self._service_alive():
                raise Unreachable(f"the service process {service_pid} exited before it could be reached")
            if time.monotonic() >= deadline:
                raise Unreachable(
                    f"no eASD service {name!r} within {timeout} s "
                    f"(is `easd serve --service {name}` running?): {last_error!r}"
                )
            time.sleep(0.02)

    def _open(self):
        rpc = (
            self.node.service_builder(iox2.ServiceName.new(f"easd/{self.name}/rpc"))
            .request_response(iox2.Slice[WireEntry], iox2.Slice[WireEntry])
            .request_header(RequestHeader)
            .response_header(ResponseHeader)
            .open()
        )
        wake = self.node.service_builder(iox2.ServiceName.new(f"easd/{self.name}/wake")).event().open()
        answered = self.node.service_builder(iox2.ServiceName.new(f"easd/{self.name}/answered")).event().open()
        self.client = (
            rpc.client_builder()
            .initial_max_slice_len(64)
            .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
            .create()
        )
        self.wake = wake.notifier_builder().create()
        self.answered = answered.listener_builder().create()

    def _service_alive(self):
        if self.service_pid is None:
            return True
        try:
            os.kill(self.service_pid, 0)
            return True
        except ProcessLookupError:
            return False
        except PermissionError:
            return True

    def call(self, header, entries):
        """Sends `header` and `entries`; returns copies of the response header and entries."""
        header.request_id = self.next_id
        self.next_id += 1
        deadline = time.monotonic() + self.timeout
        pending = self._send(header, entries, deadline)
        sent = time.monotonic()
        # A request the service has not picked up yet is not connected either (the server
        # makes the response channel to a new client when it next looks for clients), so
        # only a request it held and let go counts as a disconnection.
        held = False
        try:
            while True:
                answer = self._take(pending)
                if answer is not None:
                    return answer
                connected = pending.is_connected
                held = held or connected
                if (held and not connected) or not self._service_alive():
                    # The server drops the request right after sending its response: look once more.
                    answer = self._take(pending)
                    if answer is not None:
                        return answer
                    raise Unreachable(f"the service disconnected while request {header.request_id} was pending")
                if time.monotonic() >= deadline:
                    raise Unreachable(f"the service did not answer request {header.request_id} within {self.timeout} s")
                if not held and time.monotonic() - sent >= self.RESEND_AFTER:
                    # Never picked up: dropped on arrival (docs/protocol.md, 5); send it again.
                    pending.delete()
                    pending = None
                    pending = self._send(header, entries, deadline)
                    sent = time.monotonic()
                    continue
                self.answered.timed_wait(self.POLL)
        finally:
            if pending is not None:
                pending.delete()

    def _send(self, header, entries, deadline):
        """Sends the request and wakes the service; returns its pending response."""
        while True:
            request = self.client.loan_slice_uninit(len(entries))
            ctypes.memmove(request.user_header_ptr, ctypes.byref(header), ctypes.sizeof(RequestHeader))
            payload = request.payload()
            for i, entry in enumerate(entries):
                payload[i] = entry
            pending = request.assume_init().send()
            # Right after connecting, a request can reach no server (the connection to the
            # request queue is made in the background): send it again (docs/protocol.md, 5).
            if pending.number_of_server_connections > 0:
                break
            pending.delete()
            if not self._service_alive() or time.monotonic() >= deadline:
                raise Unreachable(f"request {header.request_id} reached no eASD service")
            time.sleep(0.005)
        self.wake.notify()
        return pending

    @classmethod
    def _take(cls, pending):
        """The response to `pending` as copies (header, entries), or None if none has come."""
        response = pending.receive()
        if response is None:
            return None
        try:
            return cls._copy(response)
        finally:
            response.delete()

    @staticmethod
    def _copy(response):
        header = ResponseHeader()
        ctypes.memmove(ctypes.byref(header), response.user_header_ptr, ctypes.sizeof(ResponseHeader))
        payload = response.payload()
        # The element count is the sample header's number_of_elements: in iceoryx2 0.10's
        # Python binding `Slice.len()` of a slice of structs is its size in bytes
        # (3 entries: 528), not its length.
        count = response.header.number_of_elements
        entries = []
        for i in range(count):
            entry = WireEntry()
            ctypes.memmove(
                ctypes.byref(entry), payload.data_ptr + i * ctypes.sizeof(WireEntry), ctypes.sizeof(WireEntry)
            )
            entries.append(entry)
        return header, entries


# ---- the checks -------------------------------------------------------------------------

RADIUS = 1e-6  # a, m
VISCOSITY = 1e-3  # eta, Pa s
FORCE = 1e-12  # F per sphere, N
BROADSIDE_DRAG = 1.4493  # exact 2 (Y^A_11 + Y^A_12) of a touching non-rotating doublet
BODY_ID = 7


def request_header(kind):
    header = RequestHeader()
    header.version = PROTOCOL_VERSION
    header.kind = kind
    header.model = MODEL_AUTO
    header.radius = RADIUS
    header.viscosity = VISCOSITY
    header.sticking_probability = 1.0
    return header


def sphere(sphere_id, x):
    entry = WireEntry()
    entry.kind = ENTRY_SPHERE
    entry.id = sphere_id
    entry.body = BODY_ID
    entry.position[:] = [x, 0.0, 0.0]
    entry.force[:] = [0.0, -FORCE, 0.0]
    return entry


def doublet():
    body = WireEntry()
    body.kind = ENTRY_BODY
    body.id = BODY_ID
    body.orientation[:] = [1.0, 0.0, 0.0, 0.0]
    return [sphere(1, -RADIUS), sphere(2, RADIUS), body]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def expect_status(header, kind, request_id, status, code, what):
    message = header.message_text()
    check(
        header.status == status and header.code == code,
        f"{what}: status {header.status} code {header.code}, expected status {status} code {code} "
        f"(message: {message!r})",
    )
    check(header.version == PROTOCOL_VERSION, f"{what}: response version {header.version}")
    check(header.kind == kind, f"{what}: response kind {header.kind}, expected {kind}")
    check(header.request_id == request_id, f"{what}: request id {header.request_id}, expected {request_id}")


def hello(host):
    header = request_header(REQUEST_HELLO)
    response, entries = host.call(header, [])
    expect_status(response, REQUEST_HELLO, header.request_id, STATUS_OK, ERROR_NONE, "hello")
    check(response.max_spheres > 0, f"hello: max_spheres {response.max_spheres}")
    check(len(entries) == 0, f"hello: {len(entries)} entries in the response")
    message = response.message_text()
    check(message != "", "hello: empty service description")
    print(f"hello: version {response.version}, max_spheres {response.max_spheres}: {message}")


def mobility_doublet(host, what):
    header = request_header(REQUEST_MOBILITY)
    response, entries = host.call(header, doublet())
    expect_status(response, REQUEST_MOBILITY, header.request_id, STATUS_OK, ERROR_NONE, what)
    # auto on one rigid doublet: the multipole ladder agrees at once (two spheres are exact
    # at every order), so mp-l2 with an estimate at rounding level.
    check(response.model == MODEL_MP_L2, f"{what}: model {response.model}, expected mp-l2 ({MODEL_MP_L2})")
    check(
        0.0 <= response.estimated_error < 1e-5,
        f"{what}: estimated_error {response.estimated_error}, expected below 1e-5",
    )
    layout = [(e.kind, e.id) for e in entries]
    check(
        layout == [(ENTRY_SPHERE, 1), (ENTRY_SPHERE, 2), (ENTRY_BODY, BODY_ID)],
        f"{what}: response entries {layout}, expected the two spheres then the body",
    )
    s1, s2, body = entries
    u = list(body.velocity)
    speed = norm(u)
    check(speed > 0 and u[1] < 0, f"{what}: body velocity {u} does not point along -y")
    check(
        abs(u[0]) <= 1e-12 * speed and abs(u[2]) <= 1e-12 * speed,
        f"{what}: body velocity {u} not along -y",
    )
    for e, label in ((body, "body"), (s1, "sphere 1"), (s2, "sphere 2")):
        omega = norm(e.angular_velocity)
        check(
            omega * RADIUS <= 1e-12 * speed,
            f"{what}: {label} rotates: angular velocity {list(e.angular_velocity)} rad/s",
        )
    for e, label in ((s1, "sphere 1"), (s2, "sphere 2")):
        diff = norm([e.velocity[k] - u[k] for k in range(3)])
        check(
            diff <= 1e-12 * speed,
            f"{what}: {label} velocity {list(e.velocity)} differs from the body's {u}",
        )
    check(norm(body.position) <= 1e-12 * RADIUS, f"{what}: body centroid {list(body.position)}, expected 0")
    total = [s1.force[k] + s2.force[k] for k in range(3)]
    check(
        norm([total[0], total[1] - 2 * FORCE, total[2]]) <= 1e-9 * FORCE,
        f"{what}: hydrodynamic force {total} N does not balance the external {[0, -2 * FORCE, 0]} N",
    )
    check(
        norm([body.force[k] - total[k] for k in range(3)]) <= 1e-9 * FORCE,
        f"{what}: body force {list(body.force)} differs from the sum over its spheres {total}",
    )
    stokes = 6 * math.pi * VISCOSITY * RADIUS
    drag = 2 * FORCE / (stokes * speed)
    print(
        f"{what}: U = {speed:.6e} m/s along -y; drag factor 2F/(6 pi eta a U) = {drag:.6f} "
        f"(exact broadside {BROADSIDE_DRAG}); U / (F/(6 pi eta a)) = {speed * stokes / FORCE:.6f}"
    )
    check(
        abs(drag - BROADSIDE_DRAG) <= 1e-3,
        f"{what}: drag factor {drag:.6f}, exact broadside value {BROADSIDE_DRAG} (tolerance 1e-3)",
    )
    return u


def non_finite(host):
    header = request_header(REQUEST_MOBILITY)
    entries = doublet()
    entries[0].position[0] = math.nan
    response, out = host.call(header, entries)
    expect_status(response, REQUEST_MOBILITY, header.request_id, STATUS_ERROR, ERROR_NON_FINITE, "NaN position")
    check(len(out) == 0, f"NaN position: {len(out)} entries in an error response")
    print(f"NaN position: status {response.status} code {response.code}: {response.message_text()}")


GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "conformance", "golden")
VECTORS = ("position", "velocity", "angular_velocity", "force", "torque", "orientation")


def golden(host, path):
    """Replays one golden vector (tests/kit/golden.rs states the format and the rule)."""
    with open(path) as f:
        vector = json.load(f)
    name, request, expect = vector["name"], vector["request"], vector["expect"]
    header = request_header(request["kind"])
    header.sticking_probability = 1.0
    for key, value in request.items():
        setattr(header, key, value)
    entries = []
    for e in vector["entries"]:
        entry = WireEntry()
        for key, value in e.items():
            if key in VECTORS:
                getattr(entry, key)[:] = value
            else:
                setattr(entry, key, value)
        entries.append(entry)
    response, out = host.call(header, entries)
    check(
        response.status in expect.get("status", [0]),
        f"golden {name}: status {response.status} code {response.code}: {response.message_text()}",
    )
    for key in ("code", "model", "n_events"):
        if key in expect:
            check(getattr(response, key) == expect[key], f"golden {name}: {key} {getattr(response, key)}")
    wanted = expect["entries"]
    check(len(out) == len(wanted), f"golden {name}: {len(out)} response entries, expected {len(wanted)}")
    for got, want in zip(out, wanted):
        check(
            (got.kind, got.id, got.body) == (want["kind"], want["id"], want.get("body", got.body)),
            f"golden {name}: entry kind {got.kind} id {got.id} body {got.body}, expected {want}",
        )
    for field in VECTORS:
        pairs = [(list(getattr(g, field)), w[field]) for g, w in zip(out, wanted) if field in w]
        if not pairs:
            continue
        relative, absolute = expect.get("tolerance", {}).get(field, [0, 0])
        bound = relative * max(abs(x) for _, w in pairs for x in w) + absolute
        for g, w in pairs:
            check(
                all(abs(a - b) <= bound for a, b in zip(g, w)),
                f"golden {name}: {field} {g}, expected {w} (bound {bound:.2e})",
            )
    print(f"golden {name}: passed")


def main():
    name = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("EASD_SERVICE", "")
    if not name:
        print("usage: host.py SERVICE (or set EASD_SERVICE)", file=sys.stderr)
        return 2
    timeout = float(os.environ.get("EASD_TIMEOUT", "30"))
    pid = os.environ.get("EASD_SERVICE_PID")
    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    try:
        host = Host(name, timeout, int(pid) if pid else None)
        hello(host)
        first = mobility_doublet(host, "doublet")
        non_finite(host)
        again = mobility_doublet(host, "doublet after the error")
        diff = norm([again[k] - first[k] for k in range(3)])
        check(diff <= 1e-12 * norm(first), f"the doublet's velocity changed after the error: {first} -> {again}")
        for path in sorted(glob.glob(os.path.join(GOLDEN, "*.json"))):
            golden(host, path)
    except CheckFailed as failure:
        print(f"FAILED: {failure}", file=sys.stderr)
        return 1
    except Unreachable as failure:
        print(f"FAILED: {failure}", file=sys.stderr)
        return 2
    print("python host: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
