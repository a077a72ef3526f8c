"""Planar geometry of convex polygons and discs, shared by the simulator and the planners.

Polygons are arrays of vertices ``(..., V, 2)`` in counter-clockwise order. A batch of polygons with different
vertex counts is padded by repeating each polygon's last vertex: the padding adds edges of zero length, which
every function here tolerates. All lengths are in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PolygonEdges",
    "first_contact_fraction",
    "pad_polygons",
    "point_polygon_distance",
    "point_turned_polygon_distances",
    "polygon_centroids",
    "polygons_overlap",
    "rotate",
    "to_frame",
    "turned_polygons",
]

FloatArray = NDArray[np.float64]


def pad_polygons(polygons: list[FloatArray], n_vertices: int) -> FloatArray:
    """Return the polygons stacked as one ``(N, n_vertices, 2)`` array, each padded with its last vertex."""
    out = np.empty((len(polygons), n_vertices, 2))
    for i, polygon in enumerate(polygons):
        k = len(polygon)
        if k > n_vertices:
            raise ValueError(f"polygon {i} has {k} vertices, more than the {n_vertices} slots")
        out[i, :k] = polygon
        out[i, k:] = polygon[-1]
    return out


def polygon_centroids(polygons: FloatArray) -> FloatArray:
    """Return the centroids ``(..., 2)`` [m] of ``(..., V, 2)`` polygons: the centres of their areas (the shoelace
    sums; padding adds nothing), or for a polygon of no area (a point or a segment) its bounding box's centre.

    A polygon's centroid is a point of its body: it moves with it as it turns, and stays where it is in a frame that
    turns, where the centre of its bounding box does neither."""
    x, y = polygons[..., 0], polygons[..., 1]
    x_next, y_next = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    cross = x * y_next - x_next * y
    area = 0.5 * cross.sum(axis=-1)
    box = 0.5 * (polygons.min(axis=-2) + polygons.max(axis=-2))
    # Below this area [m^2] (a millimetre square) the sums lose their digits: the polygon is a point or a segment.
    solid = np.abs(area) > 1e-6
    safe = np.where(solid, 6.0 * area, 1.0)
    centroid = np.stack([((x + x_next) * cross).sum(axis=-1), ((y + y_next) * cross).sum(axis=-1)], axis=-1)
    return np.where(solid[..., None], centroid / safe[..., None], box)


@dataclass(frozen=True)
class PolygonEdges:
    """The edges of a batch of polygons, computed once for repeated distance queries.

    Attributes:
        vectors: ``(..., V, 2)`` edge i from vertex i to vertex i + 1 (cyclically) [m].
        inverse_length_sq: ``(..., V)`` 1 / |edge|^2, 0 for the zero-length edges of padding [1/m^2].
    """

    vectors: FloatArray
    inverse_length_sq: FloatArray

    @classmethod
    def of(cls, polygons: FloatArray) -> PolygonEdges:
        """Return the edges of ``(..., V, 2)`` polygons."""
        vectors = np.roll(polygons, -1, axis=-2) - polygons
        length_sq = np.einsum("...i,...i->...", vectors, vectors)
        inverse = np.divide(1.0, length_sq, out=np.zeros_like(length_sq), where=length_sq > 0.0)
        return cls(vectors, inverse)


def point_polygon_distance(points: FloatArray, polygons: FloatArray, edges: PolygonEdges | None = None) -> FloatArray:
    """Return the distance [m] from each point to its convex polygon, 0 for a point inside.

    Args:
        points: ``(..., 2)`` points.
        polygons: ``(..., V, 2)`` counter-clockwise convex polygons, broadcast against ``points``.
        edges: the polygons' edges, if already computed (`PolygonEdges.of`).
    """
    ox, oy, inside = _edge_offsets(points, polygons, edges)
    distance = np.sqrt((ox * ox + oy * oy).min(axis=-1))
    return np.where(inside, 0.0, distance)


def _edge_offsets(
    points: FloatArray, polygons: FloatArray, edges: PolygonEdges | None
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Return, per point and edge, the offset (x, y) [m] from the edge's nearest point to the point, ``(..., V)``
    each, and whether the point is inside its polygon, ``(...)``."""
    if edges is None:
        edges = PolygonEdges.of(polygons)
    ex, ey = edges.vectors[..., 0], edges.vectors[..., 1]
    rx = points[..., None, 0] - polygons[..., 0]
    ry = points[..., None, 1] - polygons[..., 1]
    # Component arithmetic: on the small arrays of one step this is several times faster than einsum.
    along = (rx * ex + ry * ey) * edges.inverse_length_sq
    np.minimum(np.maximum(along, 0.0, out=along), 1.0, out=along)
    ox = rx - along * ex
    oy = ry - along * ey
    # Inside a counter-clockwise polygon every edge has the point on its left (cross >= 0).
    inside = np.asarray((ex * ry >= ey * rx).all(axis=-1))
    return ox, oy, inside


def polygons_overlap(a: FloatArray, b: FloatArray, gap: float = 0.0) -> bool:
    """Return whether two convex polygons come closer than ``gap`` [m] (or intersect, for ``gap = 0``).

    For a positive gap this tests the polygons' distance exactly: it is the smallest vertex-to-polygon
    distance in either direction whenever they do not intersect.
    """
    if _separating_axis_exists(a, b) is False:
        return True
    if gap <= 0.0:
        return False
    distance = min(point_polygon_distance(a, b[None]).min(), point_polygon_distance(b, a[None]).min())
    return bool(distance < gap)


def _separating_axis_exists(a: FloatArray, b: FloatArray) -> bool:
    """Return whether an edge normal of either convex polygon separates them (then they do not intersect)."""
    for polygon in (a, b):
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for counter-clockwise order
        proj_a = a @ normals.T
        proj_b = b @ normals.T
        if np.any((proj_a.max(axis=0) < proj_b.min(axis=0)) | (proj_b.max(axis=0) < proj_a.min(axis=0))):
            return True
    return False


def first_contact_fraction(q0: FloatArray, q1: FloatArray, polygon: FloatArray, radius: float) -> FloatArray:
    """Return, for each segment, the first fraction s in [0, 1] at which a disc moving along it touches a convex
    polygon, inf where it stays clear.

    The disc's centre moves on ``q0 + s (q1 - q0)``; it touches the polygon where its centre enters the polygon
    grown by ``radius``: the exact Minkowski sum, whose boundary is the edges offset outward by ``radius`` joined
    by circular arcs around the vertices.

    Args:
        q0, q1: ``(K, 2)`` starts and ends of the centre's motions, relative to the polygon [m].
        polygon: ``(V, 2)`` counter-clockwise convex polygon (padding with repeated vertices allowed) [m].
        radius: the disc's radius [m].
    """
    d = q1 - q0
    # Vertex circles: |q0 + s d - p|^2 = r^2, the smaller root.
    rel = q0[:, None, :] - polygon[None]
    a = np.einsum("ki,ki->k", d, d)[:, None]
    b = np.einsum("kvi,ki->kv", rel, d)
    c = np.einsum("kvi,kvi->kv", rel, rel) - radius * radius
    disc = b * b - a * c
    moving = (disc >= 0.0) & (a > 0.0)
    root = np.divide(-b - np.sqrt(np.maximum(disc, 0.0)), a, out=np.full(b.shape, np.inf), where=moving)
    best = np.where((root >= 0.0) & (root <= 1.0), root, np.inf).min(axis=1)
    # Offset edges: crossing the line n . q = n . p + r inward, within the edge's extent.
    edges = np.roll(polygon, -1, axis=0) - polygon
    length = np.hypot(edges[:, 0], edges[:, 1])
    real = length > 0.0
    e = edges[real] / length[real, None]
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward normals of a counter-clockwise polygon
    p = polygon[real]
    height0 = np.einsum("kei,ei->ke", q0[:, None, :] - p[None], n)
    rate = d @ n.T
    approaching = rate < 0.0
    crossing = np.divide(radius - height0, rate, out=np.full(rate.shape, np.inf), where=approaching)
    foot = q0[:, None, :] + np.where(approaching, crossing, 0.0)[..., None] * d[:, None, :] - radius * n[None]
    along = np.einsum("kei,ei->ke", foot - p[None], e)
    valid = approaching & (crossing >= 0.0) & (crossing <= 1.0) & (along >= 0.0) & (along <= length[real])
    best = np.minimum(best, np.where(valid, crossing, np.inf).min(axis=1, initial=np.inf))
    # A start already in contact touches at once.
    return np.where(point_polygon_distance(q0, polygon) <= radius, 0.0, best)


def to_frame(points: FloatArray, origin: tuple[float, float], heading: float) -> FloatArray:
    """Return points ``(..., 2)`` expressed in the frame at ``origin`` [m] rotated by ``heading`` [rad]."""
    c, s = np.cos(heading), np.sin(heading)
    dx = points[..., 0] - origin[0]
    dy = points[..., 1] - origin[1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


def rotate(points: FloatArray, angles: FloatArray | float) -> FloatArray:
    """Return points ``(..., 2)`` [m] turned counter-clockwise about the origin by ``angles`` [rad] (broadcast
    against the points' leading axes)."""
    c, s = np.cos(angles), np.sin(angles)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


@numba.njit(cache=True)
def turned_polygons(polygons: FloatArray, angles: FloatArray) -> FloatArray:
    """Return ``(N, V, 2)`` polygons [m] each turned counter-clockwise about the origin by its angle ``(N,)``
    [rad] (compiled: one step's obstacles in about a microsecond)."""
    out = np.empty_like(polygons)
    for i in range(polygons.shape[0]):
        c, s = math.cos(angles[i]), math.sin(angles[i])
        for j in range(polygons.shape[1]):
            x, y = polygons[i, j, 0], polygons[i, j, 1]
            out[i, j, 0] = c * x - s * y
            out[i, j, 1] = s * x + c * y
    return out


@numba.njit(cache=True)
def point_turned_polygon_distances(
    point: FloatArray,
    positions: FloatArray,
    angles: FloatArray,
    polygons: FloatArray,
    edge_vectors: FloatArray,
    inverse_length_sq: FloatArray,
) -> FloatArray:
    """Return ``(N,)`` the distance [m] from ``point`` (2,) to each convex polygon ``(N, V, 2)`` (around its
    reference point, with its `PolygonEdges`) placed at ``positions`` (N, 2) and turned by ``angles`` (N,) [rad],
    0 inside. Compiled; where an angle is 0 the arithmetic is `point_polygon_distance`'s, bit for bit."""
    n, v = polygons.shape[0], polygons.shape[1]
    out = np.empty(n)
    for i in range(n):
        px, py = point[0] - positions[i, 0], point[1] - positions[i, 1]
        if angles[i] != 0.0:
            c, s = math.cos(angles[i]), math.sin(angles[i])
            px, py = c * px + s * py, -s * px + c * py
        nearest = math.inf
        inside = True
        for j in range(v):
            ex, ey = edge_vectors[i, j, 0], edge_vectors[i, j, 1]
            rx, ry = px - polygons[i, j, 0], py - polygons[i, j, 1]
            along = (rx * ex + ry * ey) * inverse_length_sq[i, j]
            along = min(max(along, 0.0), 1.0)
            ox, oy = rx - along * ex, ry - along * ey
            nearest = min(nearest, ox * ox + oy * oy)
            inside = inside and ex * ry >= ey * rx
        out[i] = 0.0 if inside else math.sqrt(nearest)
    return out
