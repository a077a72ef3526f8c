"""The shared polygon geometry against pymunk's queries and dense sampling."""

from __future__ import annotations

import numpy as np
import pymunk
from hypothesis import given, settings
from hypothesis import strategies as st

from dovs_gym.geometry import (
    first_contact_fraction,
    pad_polygons,
    point_polygon_distance,
    polygon_centroids,
    polygons_overlap,
    rotate,
    to_frame,
)
from dovs_gym.scenarios import ScenarioConfig, random_polygon

CONFIG = ScenarioConfig()


def test_point_polygon_distance_matches_pymunk() -> None:
    rng = np.random.default_rng(0)
    polygons = [random_polygon(rng, CONFIG) + rng.uniform(-2, 2, 2) for _ in range(200)]
    padded = pad_polygons(polygons, 8)
    points = rng.uniform(-3, 3, (200, 2))
    ours = point_polygon_distance(points, padded)
    for polygon, point, distance in zip(polygons, points, ours, strict=True):
        shape = pymunk.Poly(None, polygon.tolist())
        shape.update(pymunk.Transform.identity())
        assert distance == max(shape.point_query(tuple(point)).distance, 0.0) or np.isclose(
            distance, max(shape.point_query(tuple(point)).distance, 0.0), atol=1e-12
        )
    assert np.any(ours == 0.0) and np.any(ours > 1.0)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_first_contact_fraction_against_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(seed)
    polygon = random_polygon(rng, CONFIG)
    q0, q1 = rng.uniform(-1.5, 1.5, (2, 8, 2))
    radius = 0.3
    s = np.linspace(0.0, 1.0, 20001)
    found = first_contact_fraction(q0, q1, polygon, radius)
    for k in range(len(q0)):
        gaps = point_polygon_distance(q0[k] + s[:, None] * (q1[k] - q0[k]), polygon[None]) - radius
        if np.isinf(found[k]):
            assert gaps.min() > -1e-6
        else:
            gap_there = point_polygon_distance(q0[k] + found[k] * (q1[k] - q0[k]), polygon) - radius
            assert abs(gap_there) < 1e-9 or (found[k] == 0.0 and gap_there <= 0.0)
            assert np.all(gaps[s < found[k] - 1e-4] > -1e-6)


def test_polygons_overlap_with_gap() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polygons_overlap(square, square + 0.5)
    assert not polygons_overlap(square, square + np.array([1.1, 0.0]))
    assert polygons_overlap(square, square + np.array([1.1, 0.0]), gap=0.2)
    assert not polygons_overlap(square, square + np.array([1.1, 0.0]), gap=0.05)


def test_to_frame() -> None:
    points = np.array([[1.0, 1.0], [2.0, 1.0]])
    np.testing.assert_allclose(to_frame(points, (1.0, 1.0), np.pi / 2), [[0.0, 0.0], [0.0, -1.0]], atol=1e-15)


def test_polygon_centroids_are_points_of_the_body() -> None:
    """The centroid is pymunk's centre of area, unmoved by padding, and turns with its polygon; a segment's and a
    point's are their bounding boxes' centres."""
    rng = np.random.default_rng(1)
    polygons = [random_polygon(rng, CONFIG) + rng.uniform(-2, 2, 2) for _ in range(50)]
    padded = pad_polygons(polygons, 8)
    centroids = polygon_centroids(padded)
    for polygon, centroid in zip(polygons, centroids, strict=True):
        np.testing.assert_allclose(centroid, pymunk.Poly(None, polygon.tolist()).center_of_gravity, atol=1e-12)
    angle = 0.7
    turned = rotate(padded, angle)  # about the origin
    np.testing.assert_allclose(polygon_centroids(turned), rotate(centroids, angle), atol=1e-12)

    def boxes(polygons: np.ndarray) -> np.ndarray:
        return 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))

    assert np.abs(boxes(turned) - rotate(boxes(padded), angle)).max() > 0.01
    degenerate = np.array([[[0.0, 0.0], [2.0, 1.0], [2.0, 1.0]], [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]])
    np.testing.assert_allclose(polygon_centroids(degenerate), [[1.0, 0.5], [1.0, 1.0]])
