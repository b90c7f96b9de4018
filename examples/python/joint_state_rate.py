"""Subscribes to the joint states of a running SCARA process set and prints their rate.

    python examples/python/joint_state_rate.py --system scara --seconds 5

Uses the official iceoryx2 Python bindings (pip install iceoryx2==0.10.0; scripts/setup.sh puts
them in .venv). The message layout, type name and service settings are those of docs/messages.md:
a client in another language must match them exactly.
"""

import argparse
import ctypes
import json
import sys
import time

import iceoryx2 as iox2

LAYOUT_VERSION = 1


class JointState(ctypes.Structure):
    """scara::JointState, #[repr(C)], 80 bytes, 8-byte aligned (bus/src/messages.rs)."""

    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("status", ctypes.c_uint32),
        ("tick", ctypes.c_uint64),
        ("t_sample_ns", ctypes.c_uint64),
        ("t_deadline_ns", ctypes.c_uint64),
        ("q_rad", ctypes.c_double * 2),
        ("qd_rad_s", ctypes.c_double * 2),
        ("applied_u_v", ctypes.c_double * 2),
    ]

    @staticmethod
    def type_name() -> str:
        # Must equal the Rust side's #[type_name("scara::JointState")].
        return "scara::JointState"


assert ctypes.sizeof(JointState) == 80 and ctypes.alignment(JointState) == 8


def open_services(node, system: str, wait_s: float):
    """The joint-state service and its event, once the set has created them."""
    name = f"scara/{system}/joint_state"
    deadline = time.monotonic() + wait_s
    while True:
        try:
            pubsub = (
                node.service_builder(iox2.ServiceName.new(name))
                .publish_subscribe(JointState)
                .open()
            )
            event = node.service_builder(iox2.ServiceName.new(name + "/event")).event().open()
            return pubsub, event
        except Exception as e:  # the set is not up yet
            if time.monotonic() > deadline:
                sys.exit(f"error: no service {name} after {wait_s} s (is the set running?): {e}")
            time.sleep(0.1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--system", default="scara", help="the set's system name")
    ap.add_argument("--seconds", type=float, default=5.0, help="how long to listen")
    ap.add_argument("--wait", type=float, default=10.0, help="how long to wait for the set")
    ap.add_argument("--json", action="store_true", help="print one JSON object at the end")
    args = ap.parse_args()

    iox2.set_log_level(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    pubsub, event = open_services(node, args.system, args.wait)
    subscriber = pubsub.subscriber_builder().buffer_size(64).create()
    listener = event.listener_builder().create()
    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    guard = waitset.attach_deadline(listener, iox2.Duration.from_millis(100))

    received, lost, last_tick = 0, 0, None
    first_tick = None
    # The clock starts at the first joint state, so a set still coming up does not lower the rate.
    start = None
    report_at = time.monotonic()
    in_window = 0
    give_up = time.monotonic() + args.wait
    while (start is None and time.monotonic() < give_up) or (
        start is not None and time.monotonic() - start < args.seconds
    ):
        ids, result = waitset.wait_and_process_with_timeout(iox2.Duration.from_millis(200))
        if result in (iox2.WaitSetRunResult.Interrupt, iox2.WaitSetRunResult.TerminationRequest):
            break
        for attachment in ids:
            if attachment.has_event_from(guard):
                listener.try_wait()  # drain every notification, or the next wait returns at once
                while (sample := subscriber.receive()) is not None:
                    msg = sample.payload().contents
                    if msg.layout_version == LAYOUT_VERSION:
                        if last_tick is not None and msg.tick > last_tick + 1:
                            lost += msg.tick - last_tick - 1
                        last_tick = msg.tick
                        if first_tick is None:
                            first_tick = msg.tick
                            start = report_at = time.monotonic()
                        else:
                            received += 1
                        in_window += 1
                    del sample  # hand the shared-memory sample back at once
        now = time.monotonic()
        if now - report_at >= 1.0:
            if not args.json:
                print(f"joint states: {in_window / (now - report_at):7.1f} Hz  tick {last_tick}  lost {lost}")
            in_window, report_at = 0, now
    if start is None:
        sys.exit(f"error: no joint state from system {args.system} in {args.wait} s")
    elapsed = time.monotonic() - start
    # Samples after the first, over the time since the first: the rate the set publishes at.
    rate = received / elapsed if elapsed > 0 else 0.0
    if args.json:
        print(json.dumps({"received": received, "seconds": elapsed, "rate_hz": rate, "lost": lost,
                          "first_tick": first_tick, "last_tick": last_tick}))
    else:
        print(f"{received} joint states in {elapsed:.2f} s: {rate:.1f} Hz, {lost} lost")


if __name__ == "__main__":
    main()
