"""Keep DDS on this machine and on a domain of one's own (tests, demo, benchmarks).

`isolate_ros()` sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and reserves a ROS_DOMAIN_ID
that no other process on this machine holds (an flock on a file per id), so parallel runs
cannot hear each other. Ids stay within 1-101: DDS derives its UDP ports from the id, and
higher ids can run into Linux's ephemeral port range.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO

FIRST_DOMAIN, LAST_DOMAIN = 1, 101
_held: list[IO[str]] = []


def reserve_domain_ids(count: int = 1) -> list[int]:
    """`count` domain ids held by this process until it exits."""
    directory = Path(tempfile.gettempdir()) / "kinematic_control_ros_domains"
    directory.mkdir(exist_ok=True)
    span = LAST_DOMAIN - FIRST_DOMAIN + 1
    start = os.getpid() % span
    reserved = []
    for offset in range(span):
        domain = FIRST_DOMAIN + (start + offset) % span
        handle = open(directory / f"{domain}.lock", "w")  # noqa: SIM115 - held for the process's life
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held.append(handle)
        reserved.append(domain)
        if len(reserved) == count:
            return reserved
    raise RuntimeError(f"no free ROS domain id in {FIRST_DOMAIN}-{LAST_DOMAIN} on this machine")


def isolate_ros() -> int:
    """Localhost-only discovery and a reserved domain id, in os.environ; returns the id."""
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = reserve_domain_ids()[0]
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    return domain
