#!/usr/bin/env python3
"""Listen on /tscx/events through Cyclone DDS (PyPI `cyclonedds`), as an HMI would, and
print each event's JSON; end after `idle` seconds without one (once one has come).

    python3 cyclonedds_events.py [idle_seconds] > events.jsonl
"""

import os
import sys
import time
from dataclasses import dataclass

import loopback  # noqa: E402,F401  (sets CYCLONEDDS_URI before cyclonedds loads)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


def main(idle):
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    qos = Qos(
        Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1000),
    )
    reader = DataReader(dp, Topic(dp, "rt/tscx/events", String, qos=qos), qos=qos)
    last = None
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        got = reader.take(N=100)
        for s in got:
            # A writer that goes away leaves an invalid sample (its disposal): no event.
            if hasattr(s, "data"):
                print(s.data, flush=True)
                last = time.monotonic()
        if not got:
            if last is not None and time.monotonic() - last > idle:
                break
            time.sleep(0.01)


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0)
