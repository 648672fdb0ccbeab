"""A reference point's R_d: the rotation of its normalized quaternion, kept across points that repeat it."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ros_adapters.codecs import MultiDOFPoint, Stamp
from ros_adapters.messages import MessageRejected, pose_samples

# Quaternion coefficients with signed zeros among them; normalized (within the tolerance) below.
COEFFICIENT = st.floats(-1.0, 1.0) | st.sampled_from([0.0, -0.0])


def point(quaternion: list[float]) -> MultiDOFPoint:
    transform = np.array([[0.1, 0.2, 0.3, *quaternion]])
    return MultiDOFPoint(transform, np.zeros((1, 6)), np.zeros((1, 6)), Stamp(0, 0))


def unit(coefficients: list[float]) -> list[float]:
    norm = math.hypot(*coefficients)
    return [c / norm for c in coefficients]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(COEFFICIENT, min_size=4, max_size=4).filter(lambda c: math.hypot(*c) > 0.1), min_size=1))
def test_each_points_rotation_is_its_own_quaternions_to_the_bit(quaternions):
    """Every R_d equals pinocchio's rotation of q / |q| computed afresh (repeated q, -0.0 and 0.0 apart),
    and scipy's rotation of q within rounding."""
    quaternions = [unit(q) for q in quaternions]
    points = [point(q) for q in quaternions + quaternions[::-1]]
    for (_, sample), source in zip(pose_samples(0, points), points, strict=True):
        coefficients = source.transforms[0, 3:7]
        fresh = pin.Quaternion(coefficients / math.hypot(*coefficients.tolist())).toRotationMatrix()
        assert sample.rotation.tobytes() == fresh.tobytes(), f"R_d of {coefficients.tolist()}"
        np.testing.assert_allclose(sample.rotation, Rotation.from_quat(coefficients).as_matrix(), atol=1e-12)


def test_changing_one_samples_rotation_changes_no_other():
    first, second = pose_samples(0, [point([0.0, 0.0, 0.0, 1.0]), point([0.0, 0.0, 0.0, 1.0])])
    first[1].rotation[0, 0] = 5.0
    assert second[1].rotation[0, 0] == 1.0
    assert pose_samples(0, [point([0.0, 0.0, 0.0, 1.0])])[0][1].rotation[0, 0] == 1.0


def test_a_quaternion_off_unit_is_refused_each_time_it_comes():
    for _ in range(2):
        with pytest.raises(MessageRejected, match=r"not unit \(norm 2\)"):
            pose_samples(0, [point([0.0, 0.0, 0.0, 2.0])])
