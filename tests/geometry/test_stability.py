"""Stability twists, the ZMP and the support polygon (pure geometry)."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from stc_drake.geometry.support_polygon import (
    SupportPolygon,
    normalised_variance_matrix,
    stability_twists,
    variance_matrix,
    zero_moment_point,
)

REFERENCE = [[0.07, -0.12, -0.1], [-0.14, 0.0, -0.1], [0.07, 0.12, -0.1]]


@st.composite
def convex_polygons(draw):
    """Vertices on an ellipse, in clockwise order: always strictly convex."""
    n = draw(st.integers(3, 8))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    angles = -np.cumsum(gaps / gaps.sum() * 2 * np.pi)  # decreasing: clockwise
    a, b = draw(st.floats(0.1, 0.5)), draw(st.floats(0.1, 0.5))
    cx, cy, z = draw(st.floats(-0.2, 0.2)), draw(st.floats(-0.2, 0.2)), draw(st.floats(-0.3, 0.0))
    vertices = np.column_stack([cx + a * np.cos(angles), cy + b * np.sin(angles), np.full(n, z)])
    assume(min(gaps / gaps.sum() * 2 * np.pi) > 0.05)
    return vertices


wrench_parts = st.lists(st.floats(-50.0, 50.0), min_size=5, max_size=5)


@pytest.mark.slow
@settings(max_examples=300)
@given(convex_polygons(), wrench_parts, st.floats(1.0, 400.0))
def test_twists_are_non_positive_exactly_when_the_zmp_is_inside(vertices, parts, fz):
    polygon = SupportPolygon(vertices)
    force = np.array([parts[0], parts[1], fz])
    moment = np.array(parts[2:5])
    u = stability_twists(polygon, force, moment)
    zmp = zero_moment_point(force, moment, polygon.height)

    # Independent: signed distance of the ZMP from each edge line, by the 2D cross product.
    p = vertices[:, :2]
    e = np.roll(p, -1, axis=0) - p
    cross = e[:, 0] * (zmp[1] - p[:, 1]) - e[:, 1] * (zmp[0] - p[:, 0])
    distance = -cross / np.linalg.norm(e, axis=1)  # clockwise: inside is to the right
    np.testing.assert_allclose(u, -fz * distance, atol=1e-9 * (1 + np.abs(u).max()))

    assume(np.min(np.abs(distance)) > 1e-9)
    inside = Path(p).contains_point(zmp)
    assert bool(np.all(u <= 0)) == inside
    assert (polygon.margin(zmp) > 0) == inside


@settings(max_examples=100)
@given(wrench_parts, st.floats(1.0, 400.0), st.floats(-0.5, 0.0))
def test_zmp_has_no_horizontal_moment(parts, fz, height):
    force = np.array([parts[0], parts[1], fz])
    moment = np.array(parts[2:5])
    x, y = zero_moment_point(force, moment, height)
    about_zmp = moment - np.cross([x, y, height], force)
    np.testing.assert_allclose(about_zmp[:2], 0.0, atol=1e-9 * (1 + np.abs(moment).max()))


def test_static_weight_gives_the_centre_of_mass_projection():
    """Ground reaction of weight mg at c: u_i = −mg · distance of c from edge i."""
    polygon = SupportPolygon(REFERENCE)
    mg, c = 180.0, np.array([0.01, -0.02, 0.3])
    force = np.array([0.0, 0.0, mg])
    moment = np.cross(c, force)
    np.testing.assert_allclose(zero_moment_point(force, moment, polygon.height), c[:2])
    np.testing.assert_allclose(stability_twists(polygon, force, moment),
                               -mg * polygon.edge_distances(c[:2]))


def test_reference_polygon_incentre():
    """docs/reference_robot.md: the optimum of the variance cost is the incentre, about (0.0004, 0)."""
    polygon = SupportPolygon(REFERENCE)
    centre = polygon.chebyshev_centre()
    distances = polygon.edge_distances(centre)
    np.testing.assert_allclose(distances, distances[0], rtol=1e-12)
    assert centre == pytest.approx([0.0004, 0.0], abs=5e-5)
    # Area / semi-perimeter = inradius.
    area = 0.5 * 0.21 * 0.24
    semi_perimeter = (2 * np.hypot(0.21, 0.12) + 0.24) / 2
    assert distances[0] == pytest.approx(area / semi_perimeter)


def test_chebyshev_centre_of_a_square_by_linear_program():
    polygon = SupportPolygon([[0, 0, 0], [0, 1, 0], [2, 1, 0], [2, 0, 0]])
    centre = polygon.chebyshev_centre()
    assert centre[1] == pytest.approx(0.5, abs=1e-6)
    assert polygon.margin(centre) == pytest.approx(0.5, abs=1e-6)


@given(st.lists(st.floats(-100, 100), min_size=3, max_size=8))
def test_variance_matrix_is_n_times_the_sum_of_squared_deviations(u):
    u = np.array(u)
    value = u @ variance_matrix(u.size) @ u
    assert value == pytest.approx(u.size * np.sum((u - u.mean()) ** 2), rel=1e-9, abs=1e-6)


@given(st.lists(st.floats(-100, 100), min_size=3, max_size=64))
def test_normalised_variance_is_nine_times_the_variance_for_any_vertex_count(u):
    u = np.array(u)
    value = u @ normalised_variance_matrix(u.size) @ u
    assert value == pytest.approx(9 * np.var(u), rel=1e-9, abs=1e-6)
    if u.size == 3:  # the paper's triangle keeps its ūᵀAū
        assert value == pytest.approx(u @ variance_matrix(3) @ u, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("vertices, message", [
    (REFERENCE[::-1], "counter-clockwise"),
    ([[0, 0, 0], [0, 1, 0], [0.5, 0.4, 0], [1, 1, 0], [1, 0, 0]], "convex"),
    ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], "convex"),
    ([[0, 0, 0], [0, 1, 0], [1, 0, 0.1]], "one height"),
    ([[0, 0, 0], [0, 1, 0]], "at least 3"),
    ([[0, 0, 0], [0, 1, 0], [1, 0, np.nan]], "finite"),
])
def test_polygon_rejects_bad_vertices(vertices, message):
    with pytest.raises(ValueError, match=message):
        SupportPolygon(vertices)


def test_zmp_is_undefined_without_ground_pressure():
    with pytest.raises(ValueError, match="f_z"):
        zero_moment_point([0, 0, -1.0], [0, 0, 0], -0.1)
