"""Sends a move-to to a running SCARA process set and prints the planner's answer.

    python examples/python/move_to.py --system scara 0.3 0.2
    python examples/python/move_to.py --system scara 0.35 0.1 --duration 3
    python examples/python/move_to.py --system scara 0.45 0.1 --max-velocity 0.2 --json

Uses the official iceoryx2 Python bindings (pip install iceoryx2==0.10.0; scripts/setup.sh puts
them in .venv). The request and answer layouts, their type names and the operator service's
settings are those of docs/messages.md: a client in another language must match them exactly. The
service belongs to the set: this client opens it, never creates it. As `scara ctl move-to`: exit 0
when the move is accepted (the answer on standard output), 1 with the reason on standard error when
it is refused or no answer comes within --wait seconds.
"""

import argparse
import ctypes
import json
import math
import os
import re
import sys
import time

import iceoryx2 as iox2

LAYOUT_VERSION = 1

# bus/src/operator.rs: request_kind::MOVE_TO, verdict::{ACCEPTED, REFUSED}, REASON_BYTES.
MOVE_TO = 5
ACCEPTED, REFUSED = 1, 2
REASON_BYTES = 96

# bus/src/messages.rs: Role codes, named as their `scara` subcommands.
ROLES = {1: "planner", 2: "controller", 3: "plant", 4: "monitor", 5: "bridge"}

# The operator service's settings (docs/messages.md, "The operator service"): an opener asks for
# exactly these, so a service of other settings is not taken for the set's.
MAX_SERVERS = 4
MAX_CLIENTS = 8
MAX_NODES = 16
MAX_ACTIVE_REQUESTS_PER_CLIENT = 4
MAX_LOANED_REQUESTS = 4
MAX_RESPONSE_BUFFER = 4

# system.name as the set allows it (system-config/src/system.rs, SystemSection::check_name).
SYSTEM_NAME = re.compile(r"[A-Za-z0-9_-]{1,40}")


class OperatorRequest(ctypes.Structure):
    """scara::OperatorRequest, #[repr(C)], 56 bytes, 8-byte aligned (bus/src/operator.rs)."""

    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t_sent_ns", ctypes.c_uint64),
        ("args", ctypes.c_double * 4),
    ]

    @staticmethod
    def type_name() -> str:
        # Must equal the Rust side's #[type_name("scara::OperatorRequest")].
        return "scara::OperatorRequest"


class OperatorAnswer(ctypes.Structure):
    """scara::OperatorAnswer, #[repr(C)], 144 bytes, 8-byte aligned (bus/src/operator.rs)."""

    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("role", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("tick", ctypes.c_uint64),
        ("t_arrived_ns", ctypes.c_uint64),
        ("t_answered_ns", ctypes.c_uint64),
        ("verdict", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("reason", ctypes.c_uint8 * REASON_BYTES),
    ]

    @staticmethod
    def type_name() -> str:
        # Must equal the Rust side's #[type_name("scara::OperatorAnswer")].
        return "scara::OperatorAnswer"

    def reason_text(self) -> str:
        """The reason, UTF-8 up to the first zero byte."""
        raw = bytes(self.reason)
        end = raw.find(b"\0")
        try:
            return raw[: end if end >= 0 else len(raw)].decode("utf-8")
        except UnicodeDecodeError:
            return "(not UTF-8)"


assert ctypes.sizeof(OperatorRequest) == 56 and ctypes.alignment(OperatorRequest) == 8
assert OperatorRequest.args.offset == 24
assert ctypes.sizeof(OperatorAnswer) == 144 and ctypes.alignment(OperatorAnswer) == 8
assert OperatorAnswer.verdict.offset == 40 and OperatorAnswer.reason.offset == 48


def system_name(s: str) -> str:
    if not SYSTEM_NAME.fullmatch(s):
        raise argparse.ArgumentTypeError(
            f"must be 1 to 40 characters of A-Z, a-z, 0-9, '-' or '_' (got {s!r})")
    return s


def wait_s(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds (got {s!r})") from None
    if not 0.0 <= v <= 600.0:
        raise argparse.ArgumentTypeError("must be a number of seconds in [0, 600]")
    return v


def open_service(node, system: str):
    """The set's operator service, or None when no set of that name has it."""
    name = f"scara/{system}/operator"
    try:
        return (
            node.service_builder(iox2.ServiceName.new(name))
            .request_response(OperatorRequest, OperatorAnswer)
            .max_servers(MAX_SERVERS)
            .max_clients(MAX_CLIENTS)
            .max_nodes(MAX_NODES)
            .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
            .max_loaned_requests(MAX_LOANED_REQUESTS)
            .max_response_buffer_size(MAX_RESPONSE_BUFFER)
            .enable_safe_overflow_for_requests(True)
            .enable_safe_overflow_for_responses(True)
            .open()
        )
    except iox2.RequestResponseOpenError as e:
        if e.args and e.args[0] == "DoesNotExist":
            return None
        sys.exit(f"error: move-to to system {system}: cannot open {name}: {e!r}")


def take_answer(pending, seq: int, deadline: float):
    """The first answer of this layout that carries `seq`, or None at `deadline`."""
    while True:
        while (response := pending.receive()) is not None:
            a = response.payload().contents
            mine = a.layout_version == LAYOUT_VERSION and a.seq == seq
            answer = OperatorAnswer.from_buffer_copy(a) if mine else None
            del response  # hand the shared-memory sample back at once
            if answer is not None:
                return answer
        if time.monotonic() >= deadline:
            return None
        time.sleep(0.0005)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("x", type=float, help="x of the target, metres in the base frame")
    ap.add_argument("y", type=float, help="y of the target, metres")
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--duration", type=float, metavar="S",
                     help="the move's duration (s); otherwise timed by the tip's limits")
    how.add_argument("--max-velocity", type=float, metavar="V",
                     help="the tip's speed limit for this move (m/s); otherwise the set's")
    ap.add_argument("--system", default="scara", type=system_name, help="the set's system name")
    ap.add_argument("--wait", type=wait_s, default=2.0,
                    help="how long to wait for the answer (s, 0 to 600)")
    ap.add_argument("--json", action="store_true", help="print the answer as one JSON object")
    args = ap.parse_args()

    iox2.set_log_level(iox2.LogLevel.Error)
    node = (
        iox2.NodeBuilder.new()
        .name(iox2.NodeName.new(f"{args.system}-move-to-py-{os.getpid()}"))
        .create(iox2.ServiceType.Ipc)
    )
    service_name = f"scara/{args.system}/operator"
    no_server = f"error: move-to to system {args.system}: no process of the set serves {service_name}"
    service = open_service(node, args.system)
    if service is None:
        sys.exit(f"{no_server} (no such service: is the set running?)")
    client = service.client_builder().create()

    # NaN for an option not given (bus/src/operator.rs, request_kind::MOVE_TO).
    nan = math.nan
    request = OperatorRequest(
        layout_version=LAYOUT_VERSION,
        kind=MOVE_TO,
        seq=1,
        t_sent_ns=time.monotonic_ns(),  # CLOCK_MONOTONIC, as the set's stamps
        args=(ctypes.c_double * 4)(
            args.x, args.y,
            nan if args.duration is None else args.duration,
            nan if args.max_velocity is None else args.max_velocity,
        ),
    )
    pending = client.send_copy(request)
    if pending.number_of_server_connections == 0:
        sys.exit(f"{no_server} (the service has no server)")

    # Every server of the service gets the request; the planner answers a move-to and the others
    # stay silent: the first answer that carries this request's seq is the one.
    answer = take_answer(pending, request.seq, time.monotonic() + args.wait)
    if answer is None:
        sys.exit(f"error: move-to to system {args.system}: no answer within {args.wait} s")

    accepted = answer.verdict == ACCEPTED
    who = ROLES.get(answer.role, "?")
    line = (f"move-to: {'accepted' if accepted else 'refused'} by the {who} of system "
            f"{args.system} at tick {answer.tick}: {answer.reason_text()}")
    if args.json:
        print(json.dumps({
            "accepted": accepted, "role": who, "tick": answer.tick, "reason": answer.reason_text(),
            "target_m": [args.x, args.y], "seq": answer.seq, "t_sent_ns": request.t_sent_ns,
            "t_arrived_ns": answer.t_arrived_ns, "t_answered_ns": answer.t_answered_ns,
        }))
    elif accepted:
        print(line)
    if not accepted:
        print(f"error: {line}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
