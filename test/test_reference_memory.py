"""A reference stream must not grow the publisher's memory (issue 10's soak: 1,000,000 samples).

pin 4.1.0 leaks 80 bytes every time a pin.Quaternion is built from a 3x3 matrix; the reference
publisher converted each sample's R_d that way, 81 bytes a lockstep step in the soak. The
conversion now goes through SE3ToXYZQUAT, which gives the same coefficients to the bit.
"""

from __future__ import annotations

import gc

import numpy as np
import pinocchio as pin

from ros_adapters.messages import quaternion_from_rotation

CALLS = 50_000
LEAK_PER_CALL = 80  # [bytes] what pin.Quaternion(R) lost per call in pin 4.1.0


def resident_bytes() -> int:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096


def test_the_quaternion_of_a_rotation_is_pinocchios_to_the_bit() -> None:
    rng = np.random.default_rng(3)
    for _ in range(2000):
        rotation = pin.exp3(rng.normal(size=3) * rng.uniform(0.0, 3.2))
        q = quaternion_from_rotation(rotation)
        assert [q.x, q.y, q.z, q.w] == pin.Quaternion(rotation).coeffs().tolist()


def test_converting_many_rotations_does_not_grow_the_process() -> None:
    rotation = pin.exp3(np.array([0.3, -0.2, 1.0]))
    for _ in range(CALLS // 10):  # the allocator's first pages
        quaternion_from_rotation(rotation)
    gc.collect()
    before = resident_bytes()
    for _ in range(CALLS):
        quaternion_from_rotation(rotation)
    gc.collect()
    growth = resident_bytes() - before
    # the leak would add CALLS * 80 B = 4 MB; a tenth of it is the allowance for the allocator
    assert growth < CALLS * LEAK_PER_CALL / 10, f"{growth} bytes after {CALLS} conversions"
