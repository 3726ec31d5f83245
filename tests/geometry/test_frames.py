"""The trunk frame's rotation against independent constructions."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.math import RollPitchYaw, RotationMatrix

from stc_drake.geometry.frames import cross_matrix, world_to_trunk


@settings(max_examples=50, deadline=None)
@given(st.floats(-20.0, 20.0))
def test_world_to_trunk_is_the_inverse_of_the_trunks_yaw(heading):
    """R_TW takes a world vector into a trunk yawed by `heading`: Drake's R_WT, inverted."""
    expected = RotationMatrix(RollPitchYaw(0.0, 0.0, heading)).inverse().matrix()
    np.testing.assert_allclose(world_to_trunk(heading), expected, atol=1e-15)


def test_the_trunks_forward_axis_is_its_x():
    """A world vector along the heading is the trunk's +x; one to its left the trunk's +y."""
    heading = 0.7
    forward = np.array([np.cos(heading), np.sin(heading), 0.0])
    left = np.array([-np.sin(heading), np.cos(heading), 0.0])
    np.testing.assert_allclose(world_to_trunk(heading) @ forward, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(world_to_trunk(heading) @ left, [0.0, 1.0, 0.0], atol=1e-15)


def test_the_cross_matrix_is_the_cross_product():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(cross_matrix(a) @ b, np.cross(a, b), atol=1e-15)
        np.testing.assert_allclose(cross_matrix(a), -cross_matrix(a).T, atol=0)
