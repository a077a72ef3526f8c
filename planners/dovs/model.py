"""The Dynamic Object Velocity Space (DOVS) model of Section IV, computed in the robot frame.

The robot, a disc of radius ``r``, holds a velocity (v, w) and so drives a circle of radius ``R = v / w`` through
the origin, tangent to its heading (centre (0, R); ``R > 0`` turns left, ``R = inf`` is the straight line). Each
such circle is a ray through the origin of the (w, v) plane, ``v = R * w``, named by its angle
``alpha = atan2(v, w)`` (``pi / 2`` straight ahead, 0 and ``pi`` turning on the spot).

An obstacle is a convex polygon moving at a constant velocity ``u``. Grown by the robot's radius (the exact
Minkowski sum with the disc: the polygon with rounded corners) it sweeps the collision band, the strip of the
points it ever covers. A point of the band at arc length ``s`` along the robot's circle is covered during one
interval of time ``[t_in(s), t_out(s)]``, so the speeds that meet the obstacle there are
``[s / t_out(s), s / t_in(s)]``, and only those that get there within the horizon, ``s / v <= horizon``, count.
Over one connected crossing of the band these intervals form one interval ``[v1, v2]``: ``v1`` the fastest
velocity that arrives everywhere after the obstacle has passed (at the point ``Pc1``, which it leaves at ``t1``),
``v2`` the slowest that crosses everywhere before it comes (at ``Pc2``, which it reaches at ``t2``). A circle may
cross a band several times (and its loops repeat), and the horizon can split a crossing, so each obstacle forbids
on each ray a union of such intervals, its Dynamic Object Velocity (DOV); their union over the obstacles, with the
free gaps between them kept, is the DOVS.

The model is exact up to a certified margin ``margin`` [m]: the grown polygons are grown by ``margin`` more and
each path is sampled at arc-length steps of at most ``2 * margin``, every sample standing for the stretch of path
within half a step of it. Any contact of the true robot is then caught (no velocity that collides is ever called
free), and a velocity called colliding comes within ``2 * margin`` of an obstacle on a line; of a turning one,
within ``2 * margin`` of the discs that hold it (`_cover`), which reach a little past the polygon (by at most what
`_excess` measures: a few centimetres for the env's octagons, up to about 0.15 m for elongated polygons).

Static obstacles (zero velocity) forbid every velocity that reaches them within the horizon; an obstacle whose
band already holds the robot, or one that will sweep over the robot where it stands, forbids even ``v = 0``.

How it is computed: each grown polygon becomes, in its own frame (a along its velocity, b across), a table of the
pieces of its chord along a: at each b both ends are an offset edge or a rounded corner, so ``t_in`` and
``t_out`` of any point are closed forms. The rays kept for plotting and for reading the model per path are
uniform in ``alpha`` plus the critical ones whose circles are tangent to a band's edge; the queries sample the
queried velocity's own circle, up to where it takes the robot within the horizon. Obstacles x samples are
measured in compiled loops (numba, each operation in numpy's order), after a coarse test of blocks of samples
against each obstacle's band. A turning obstacle is a disc, or an elongated one several smaller discs (`_cover`),
each on its orbit about the obstacle's pivot (about its centre for one that turns on the spot, without speed).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dovs_gym.robot import DifferentialDriveRobot
from planners.base import convex_polygons
from planners.velocity_space import alpha_of_curvature, arc_points, curvature_of_alpha, ray_speed
from planners.velocity_space import dynamic_window as shared_dynamic_window

__all__ = ["DOVS", "CollisionModel", "compute_collision_model", "compute_dovs"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

_KEY_STRIDE = 4.0  # spacing of the obstacles' blocks of normalised chord keys (each lies in [-1, 2])
_CREEP = 1e-9  # the speed a static obstacle is given [m/s], so that it needs no case apart (5 nm in 5 s)
_BLOCK = 8  # path samples per block, the unit of the first, coarse test against each obstacle
_QUERY_POINTS = 2_000_000  # obstacle x path-sample points evaluated at once by the queries
_SLACK = 1e-9  # [m], [rad] what the blocks' coarse tests allow for rounding
_GROUP = 4  # blocks of one circle that a turning disc's coarse test (`_near_blocks`) first takes as one


@dataclass(frozen=True)
class _Chords:
    """The chords of every grown obstacle along its velocity, as pieces over the across coordinate b.

    On each piece both ends of the chord are an offset edge or a rounded corner: the along coordinate of the
    front (largest a) is ``ca + slope * (b - cb) + sign * sqrt(radius^2 - (b - cb)^2)`` with ``params`` rows 0-3
    (``sign`` 0 on an edge, +1 on a corner), that of the back likewise with rows 4-7 (``sign`` -1 on a corner).
    ``keys`` holds each piece's first b, normalised to [0, 1] over its obstacle's band and shifted by
    ``_KEY_STRIDE`` per obstacle, sorted, for `np.searchsorted`.
    """

    keys: FloatArray
    params: FloatArray  # (8, pieces)


@dataclass(frozen=True)
class _Obstacles:
    """The real obstacles of an observation, each in its own frame (a along its velocity, b across, to the left).

    Attributes:
        slot: index of each obstacle in the observation [-].
        u_hat, n_hat: (n, 2) the unit vectors along each obstacle's velocity (x if static) and to its left.
        speed: |u| [m/s]; a static obstacle creeps along x at ``_CREEP``, covering what it covers from long
            before the horizon to long after.
        radius: the grown radius, robot radius + margin [m].
        back, front: the along extent of the grown polygon now, its back's smallest a and its front's largest [m].
        band_lo, band_hi: the collision band, the across extent of the grown polygon [m].
        inv_width: 1 / the band's width [1/m].
        chords: the grown polygons' chords along their velocities.
        linear: (n,) the obstacles that move on straight lines (or stand): the chords' obstacles.
        turning: the others, discs on circles (`_Turning`).
    """

    slot: IntArray
    u_hat: FloatArray
    n_hat: FloatArray
    speed: FloatArray
    radius: float
    back: FloatArray
    front: FloatArray
    band_lo: FloatArray
    band_hi: FloatArray
    inv_width: FloatArray
    chords: _Chords
    linear: BoolArray
    turning: _Turning


@dataclass(frozen=True)
class _Turning:
    """The obstacles that turn (a nonzero turn rate and speed), as discs that hold their grown polygons, whose
    centres run on circles: the velocity u, turning at w_o, is that of the centre c of the polygon's bounding box
    (the env's is its reference point's: the planner's tracked observation gives c's, `tracking.box_velocities`),
    so the pivot is ``c + (|u| / w_o) n_hat`` and c's orbit about it has the radius ``|u| / |w_o|``. The polygon
    turns with its heading about the same pivot, rigidly, so each of its points runs on its own circle about the
    pivot at w_o. A polygon is held by the disc about c, or, where that is much larger than the polygon is wide,
    by up to ``_COVER_DISCS`` smaller discs about points of the polygon (`_cover`), each on its own orbit.

    Attributes:
        index: (m,) the obstacle of each disc, among the obstacles [-] (an elongated one has several discs).
        position: (m, 2) the discs' centres now [m]; ``axis`` (m, 2) the unit vectors from the pivots to them.
        orbit: (m,) the radii of the circles the centres run on [m].
        turn_rate: (m,) their turn rates [rad/s], positive to the left.
        speed: (m,) their speeds [m/s].
        radius: (m,) the discs' radii, grown by the robot's radius and the margin [m].
    """

    index: IntArray
    position: FloatArray
    axis: FloatArray
    orbit: FloatArray
    turn_rate: FloatArray
    speed: FloatArray
    radius: FloatArray

    @staticmethod
    def of(
        polygons: FloatArray, velocities: FloatArray, turn_rates: FloatArray, radius: float
    ) -> tuple[BoolArray, _Turning]:
        """Return which obstacles move on lines, and the discs of the others, from their polygons (n, V, 2) [m],
        velocities (n, 2) [m/s] and turn rates (n,) [rad/s], grown by ``radius`` [m]."""
        speed = np.hypot(velocities[:, 0], velocities[:, 1])
        # One that turns on the spot (no speed, a turn rate: a bouncing obstacle's spin) is held by discs too, on
        # orbits about its centre (one disc of the whole polygon stands there: its swept disc).
        turning = turn_rates != 0.0
        if not turning.any():
            return ~turning, _NO_TURNING
        index = np.flatnonzero(turning)
        polygons, velocities, speed, turn_rate = polygons[index], velocities[index], speed[index], turn_rates[index]
        position = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))
        disc = np.linalg.norm(polygons - position[:, None, :], axis=-1).max(axis=1, initial=0.0)
        # From the pivot to the centre: to the right of the velocity when turning left, to its left when right.
        u_hat = velocities / np.maximum(speed, 1e-300)[:, None]
        axis = np.sign(turn_rate)[:, None] * np.stack([u_hat[:, 1], -u_hat[:, 0]], axis=1)
        orbit = speed / np.abs(turn_rate)
        owner, centre, cover, whole = _cover(polygons, position, disc)
        # A smaller disc's centre is fixed to the polygon: its arm from the pivot turns at w_o.
        arm = orbit[owner, None] * axis[owner] + (centre - position[owner])
        length = np.hypot(arm[:, 0], arm[:, 1])
        arm_axis = np.divide(arm, length[:, None], out=np.zeros_like(arm), where=length[:, None] > 0.0)
        return ~turning, _Turning(
            index[owner],
            centre,
            np.where(whole[:, None], axis[owner], arm_axis),
            np.where(whole, orbit[owner], length),
            turn_rate[owner],
            np.where(whole, speed[owner], length * np.abs(turn_rate[owner])),
            cover + radius,
        )


_COVER_DISCS = 4  # the most discs that hold one turning polygon
_COVER_SHRINK = 0.9  # more discs only where they reach this much less far past the polygon [-]
_COVER_DIRECTIONS = 64  # the directions in which how far the discs reach past the polygon is measured


@numba.njit(cache=True)
def _excess(centres: FloatArray, radii: FloatArray, directions: FloatArray, support: FloatArray) -> float:
    """Return how far [m] discs (centres (k, 2), radii (k,) [m]) that hold a convex polygon reach past it, at
    most over ``directions`` (d, 2): the largest excess of their support function over the polygon's
    (``support`` (d,), max over its vertices of p . u)."""
    excess = -np.inf
    for u in range(support.size):
        reach = -np.inf
        for j in range(radii.size):
            reach = max(reach, centres[j, 0] * directions[u, 0] + centres[j, 1] * directions[u, 1] + radii[j])
        excess = max(excess, reach - support[u])
    return excess


@numba.njit(cache=True)
def _cover(
    polygons: FloatArray, position: FloatArray, disc: FloatArray
) -> tuple[IntArray, FloatArray, FloatArray, BoolArray]:
    """Return discs that hold the convex polygons (m, V, 2) [m]: each disc's polygon, its centre (2,) [m], its
    radius [m], and whether it is the polygon's own disc (about its bounding box's centre ``position``, of radius
    ``disc``).

    An elongated polygon is cut along its length into k slabs of equal length (`_slab_discs`), each piece held by
    its smallest enclosing disc. Of the polygon's own disc and the k = 1 (its smallest enclosing disc) to
    ``_COVER_DISCS`` discs of slabs, the cover is the one that reaches least far past the polygon in any direction
    (`_excess`), each larger k only where it reaches less than ``_COVER_SHRINK`` times as far as the best before.
    A round polygon (the env's octagons, its discs) keeps its own disc.
    """
    m = polygons.shape[0]
    owner = np.empty(m * _COVER_DISCS, dtype=np.intp)
    centre = np.empty((m * _COVER_DISCS, 2))
    cover = np.empty(m * _COVER_DISCS)
    whole = np.zeros(m * _COVER_DISCS, dtype=np.bool_)
    angles = np.linspace(0.0, 2.0 * np.pi, _COVER_DIRECTIONS + 1)[:-1]
    directions = np.stack((np.cos(angles), np.sin(angles)), axis=1)
    count = 0
    for i in range(m):
        polygon = polygons[i]
        support = np.full(_COVER_DIRECTIONS, -np.inf)
        for u in range(_COVER_DIRECTIONS):
            for vertex in polygon:
                support[u] = max(support[u], vertex[0] * directions[u, 0] + vertex[1] * directions[u, 1])
        best = 0  # the polygon's own disc
        best_excess = _excess(position[i : i + 1], disc[i : i + 1], directions, support)
        best_centres, best_radii = np.empty((0, 2)), np.empty(0)
        d, a, b = _slab_axes(polygon)
        for k in range(1, _COVER_DISCS + 1):
            centres, radii = _slab_discs(d, a, b, k)
            excess = _excess(centres, radii, directions, support)
            if excess < _COVER_SHRINK * best_excess:
                best, best_excess, best_centres, best_radii = k, excess, centres, radii
        if best == 0:
            owner[count], centre[count], cover[count], whole[count] = i, position[i], disc[i], True
            count += 1
            continue
        for j in range(best):
            owner[count], centre[count], cover[count] = i, best_centres[j], best_radii[j]
            count += 1
    return owner[:count], centre[:count], cover[:count], whole[:count]


@numba.njit(cache=True)
def _slab_axes(polygon: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Return the unit vector d (2,) along the convex polygon (V, 2) [m] (along the edge across which it is
    narrowest: the least width of a convex polygon is across an edge) and its vertices' coordinates a along d and b
    across it (V,) [m], for `_slab_discs`."""
    V = polygon.shape[0]
    d, narrowest = np.array([1.0, 0.0]), np.inf
    for p in range(V):
        edge = polygon[(p + 1) % V] - polygon[p]
        length = math.hypot(edge[0], edge[1])
        if length <= 1e-12:
            continue
        across = (polygon[:, 1] * edge[0] - polygon[:, 0] * edge[1]) / length
        if across.max() - across.min() < narrowest:
            d, narrowest = edge / length, across.max() - across.min()
    a = polygon[:, 0] * d[0] + polygon[:, 1] * d[1]
    b = polygon[:, 1] * d[0] - polygon[:, 0] * d[1]
    return d, a, b


@numba.njit(cache=True)
def _slab_discs(d: FloatArray, a: FloatArray, b: FloatArray, k: int) -> tuple[FloatArray, FloatArray]:
    """Return the centres (k, 2) [m] and radii (k,) [m] of the discs that hold the pieces of a convex polygon in k
    slabs of equal length along it (its `_slab_axes`: the unit vector d along it, its vertices' a along d and b
    across, (V,) [m]): each the piece's smallest enclosing disc (`_enclosing_circle`)."""
    V = a.size
    start, step = a.min(), (a.max() - a.min()) / k
    centres, radii = np.empty((k, 2)), np.empty(k)
    pa, pb = np.empty(3 * V), np.empty(3 * V)  # a piece has at most the V vertices and two crossings per edge
    for j in range(k):
        lo, hi = start + j * step, a.max() if j == k - 1 else start + (j + 1) * step
        # The piece: the vertices within the slab and the edges' crossings of its two sides.
        count = 0
        for p in range(V):
            q = (p + 1) % V
            if lo <= a[p] <= hi:
                pa[count], pb[count] = a[p], b[p]
                count += 1
            for side in (lo, hi):
                if (a[p] - side) * (a[q] - side) < 0.0:
                    pa[count], pb[count] = side, b[p] + (side - a[p]) / (a[q] - a[p]) * (b[q] - b[p])
                    count += 1
        ca, cb, radii[j] = _enclosing_circle(pa[:count], pb[:count])
        centres[j, 0], centres[j, 1] = ca * d[0] - cb * d[1], ca * d[1] + cb * d[0]
    return centres, radii


@numba.njit(cache=True)
def _enclosing_circle(x: FloatArray, y: FloatArray) -> tuple[float, float, float]:
    """Return the centre (x, y) [m] and radius [m] of the smallest circle that holds the few points (x, y) [m]:
    the incremental construction (each point outside the circle so far lies on the next one, which goes through it
    and one or two of the points before it), its radius then the distance to the farthest point, so that rounding
    leaves none outside."""
    n = x.size
    cx, cy, r = x[0], y[0], 0.0
    for i in range(1, n):
        if math.hypot(x[i] - cx, y[i] - cy) <= r:
            continue
        cx, cy, r = x[i], y[i], 0.0
        for j in range(i):
            if math.hypot(x[j] - cx, y[j] - cy) <= r:
                continue
            cx, cy = 0.5 * (x[i] + x[j]), 0.5 * (y[i] + y[j])
            r = 0.5 * math.hypot(x[i] - x[j], y[i] - y[j])
            for k in range(j):
                if math.hypot(x[k] - cx, y[k] - cy) <= r:
                    continue
                bx, by, qx, qy = x[j] - x[i], y[j] - y[i], x[k] - x[i], y[k] - y[i]
                det = 2.0 * (bx * qy - by * qx)
                if abs(det) < 1e-12:  # collinear: the circle on the two farthest apart
                    continue
                cx = x[i] + (qy * (bx * bx + by * by) - by * (qx * qx + qy * qy)) / det
                cy = y[i] + (bx * (qx * qx + qy * qy) - qx * (bx * bx + by * by)) / det
                r = math.hypot(x[i] - cx, y[i] - cy)
    return cx, cy, np.sqrt(np.max((x - cx) ** 2 + (y - cy) ** 2))


_NO_TURNING = _Turning(np.empty(0, np.intp), *(np.empty((0, 2)),) * 2, *(np.empty(0),) * 4)
for _array in vars(_NO_TURNING).values():
    _array.setflags(write=False)


def _chords(A: FloatArray, B: FloatArray, radius: float) -> _Chords:
    """Return the chords of the polygons (A, B) [m] (n, V), counter-clockwise, grown by ``radius`` [m].

    The grown polygon's boundary alternates corner arcs (around each vertex, over the cone between its two edges'
    outward normals) and offset edges. Its front is the part whose outward normal points along +a (normal angle
    psi in (-pi/2, pi/2)), its back the part along -a; both run over the band from its lowest b to its highest.
    Each polygon's 4V pieces start wherever a piece of either side does (`_polygon_chords`).
    """
    keys, params = _chord_tables(A, B, radius)
    return _Chords(keys=keys.ravel(), params=params.reshape(8, -1))


@numba.njit(cache=True)
def _chord_tables(A: FloatArray, B: FloatArray, radius: float) -> tuple[FloatArray, FloatArray]:
    """Return `_chords`'s keys (n, 4V) and parameters (8, n, 4V)."""
    n, V = A.shape
    keys, params = np.empty((n, 4 * V)), np.empty((8, n, 4 * V))
    for i in range(n):
        _polygon_chords(A[i], B[i], radius, keys[i], params[:, i])
        keys[i] += _KEY_STRIDE * i
    return keys, params


@numba.njit(cache=True)
def _polygon_chords(A: FloatArray, B: FloatArray, radius: float, keys: FloatArray, params: FloatArray) -> None:
    """Write one polygon's chord pieces (`_Chords`, before the obstacle's shift) into ``keys`` (4V,) and
    ``params`` (8, 4V), from its vertices (A, B) [m] (V,), counter-clockwise, grown by ``radius`` [m].

    A repeated vertex (the padding of unused slots) gives a zero-length edge: it takes the normal of the next real
    edge, so its corner's cone is empty and the cone of the vertex before it is whole.
    """
    V = A.size
    dA, dB = np.roll(A, -1) - A, np.roll(B, -1) - B
    length = np.hypot(dA, dB)
    degenerate = length <= 1e-12
    following = np.zeros(V, dtype=np.intp)  # the next real edge, cyclically (the first if there is none)
    for j in range(V):
        for k in range(j, j + V):
            if not degenerate[k % V]:
                following[j] = k % V
                break
    n_a = (dB / np.maximum(length, 1e-300))[following]
    n_b = (-dA / np.maximum(length, 1e-300))[following]
    psi = np.arctan2(n_b, n_a)
    psi_prev = np.roll(psi, 1)
    cone = np.mod(psi - psi_prev, 2.0 * np.pi)
    cone = np.where(cone > 2.0 * np.pi - 1e-9, 0.0, cone)  # a hair's turn back: collinear vertices
    start = np.mod(psi_prev + 0.5 * np.pi, 2.0 * np.pi) - 0.5 * np.pi  # in [-pi/2, 3pi/2)
    end = start + cone
    band_lo = B.min() - radius
    inv_width = 1.0 / (B.max() + radius - band_lo)
    slope = np.where(degenerate, 0.0, dA / np.where(dB == 0.0, 1.0, dB))
    edge_ca, edge_cb = A + radius * n_a, B + radius * n_b

    # Front corner: [start, min(end, pi/2)] or, wrapping past 3pi/2, [3pi/2, end]; b = B + r sin(psi) rises.
    wraps = start >= 0.5 * np.pi
    f_lo = np.where(wraps, 1.5 * np.pi, start)
    f_hi = np.where(wraps, end, np.minimum(end, 0.5 * np.pi))
    front_arc = (f_hi > f_lo) & (~wraps | (end > 1.5 * np.pi))
    front_edge = (n_a > 0.0) & ~degenerate & (dB > 0.0)
    # Back corner: [max(start, pi/2), min(end, 3pi/2)]; b = B + r sin(psi) falls, so it starts at the far end.
    k_hi = np.minimum(end, 1.5 * np.pi)
    back_arc = k_hi > np.maximum(start, 0.5 * np.pi)
    back_edge = (n_a < 0.0) & ~degenerate & (dB < 0.0)
    # Each side's pieces, corners then edges: their first b (normalised over the band; 2 for none) and rows
    # (centre a, centre b, slope, sign), sorted by first b (stably: equal keys keep their order).
    sides = np.empty((2, 2 * V))
    rows = np.empty((2, 4, 2 * V))
    firsts = (B + radius * np.sin(f_lo), edge_cb, B + radius * np.sin(k_hi), np.roll(B, -1) + radius * n_b)
    pieces = (front_arc, front_edge, back_arc, back_edge)
    for side in range(2):
        sign = 1.0 if side == 0 else -1.0
        for j in range(V):
            for part in range(2):
                first = firsts[2 * side + part][j] if pieces[2 * side + part][j] else np.inf
                sides[side, part * V + j] = (first - band_lo) * inv_width if np.isfinite(first) else 2.0
            rows[side, :, j] = (A[j], B[j], 0.0, sign)
            rows[side, :, V + j] = (edge_ca[j], edge_cb[j], slope[j], 0.0)
        order = np.argsort(sides[side], kind="mergesort")
        sides[side] = sides[side][order]
        rows[side] = rows[side][:, order]
    # The pieces of the chord start wherever a piece of either side does; the first one from below the band,
    # so that rounding at its edge cannot fall into the obstacle before.
    keys[:] = np.sort(sides.ravel())
    keys[0] = -1.0
    for side in range(2):
        at = 0  # each side's last piece that starts at or below the chord's piece (its first, if none)
        for k in range(4 * V):
            while at + 1 < 2 * V and sides[side, at + 1] <= keys[k]:
                at += 1
            params[4 * side : 4 * side + 4, k] = rows[side, :, at]


@dataclass(frozen=True)
class _Paths:
    """Samples of K circles of the robot, each a whole number of blocks of ``_BLOCK`` samples, laid end to end.

    Each circle's samples run evenly from s = 0 to its end, at most ``2 * margin`` apart, and each stands for the
    stretch of circle within half a step of it.

    Attributes:
        s: arc length of each sample along its circle (P,) [m].
        x, y: the samples' points (P,) [m].
        path: the circle of each block (P / _BLOCK,) [-].
        half_step: half the step of each circle (K,) [m].
    """

    s: FloatArray
    x: FloatArray
    y: FloatArray
    path: IntArray
    half_step: FloatArray

    @staticmethod
    def sample(kappa: FloatArray, s_end: FloatArray, margin: float) -> _Paths:
        """Return the samples of the circles of curvature ``kappa`` [1/m] (K,) up to ``s_end`` [m] (K,)."""
        samples = _BLOCK * (np.ceil(s_end / (2.0 * margin)).astype(np.intp) // _BLOCK + 1)
        first = np.cumsum(samples) - samples
        of_point = np.repeat(np.arange(kappa.size), samples)
        step = s_end / (samples - 1)
        s = (np.arange(of_point.size) - first[of_point]) * step[of_point]
        x, y = arc_points(kappa[of_point], s)
        return _Paths(s, x, y, np.repeat(np.arange(kappa.size), samples // _BLOCK), 0.5 * step)

    def join(self, other: _Paths) -> _Paths:
        """Return these circles followed by ``other``'s."""
        return _Paths(
            np.concatenate([self.s, other.s]),
            np.concatenate([self.x, other.x]),
            np.concatenate([self.y, other.y]),
            np.concatenate([self.path, other.path + self.half_step.size]),
            np.concatenate([self.half_step, other.half_step]),
        )


@functools.lru_cache(maxsize=16)
def _uniform_rays(
    n_rays: int, robot: DifferentialDriveRobot, horizon: float, margin: float
) -> tuple[FloatArray, _Paths]:
    """Return the ``n_rays`` ray angles [rad] uniform over [0, pi] (and pi / 2) and their circles' samples.

    Each circle is sampled as far as the ray's largest admissible speed takes the robot within ``horizon`` [s].
    The same every call, so kept, read-only.
    """
    alpha = np.unique(np.append(np.linspace(0.0, np.pi, n_rays), 0.5 * np.pi))
    paths = _Paths.sample(curvature_of_alpha(alpha), ray_speed(alpha, robot) * horizon, margin)
    for array in (alpha, paths.s, paths.x, paths.y, paths.path, paths.half_step):
        array.setflags(write=False)
    return alpha, paths


_QUERY_PATHS: dict[tuple[bytes, bytes, float, float], _Paths] = {}
_QUERY_PATHS_KEPT = 8


def _query_paths(v: FloatArray, w: FloatArray, horizon: float, margin: float) -> _Paths:
    """Return the samples of the circles of the queried velocities (v [m/s], w [rad/s]) (K,), each as far as it
    takes the robot within ``horizon`` [s]. The last few sets asked for are kept, read-only: a grid of fixed cells
    (the DOVS observation's) asks for the same ones every step."""
    key = (v.tobytes(), w.tobytes(), horizon, margin)
    paths = _QUERY_PATHS.get(key)
    if paths is None:
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = np.where(v > 0.0, w / v, 0.0)
        paths = _Paths.sample(kappa, v * horizon, margin)
        for array in (paths.s, paths.x, paths.y, paths.path, paths.half_step):
            array.setflags(write=False)
        if len(_QUERY_PATHS) >= _QUERY_PATHS_KEPT:
            del _QUERY_PATHS[next(iter(_QUERY_PATHS))]
        _QUERY_PATHS[key] = paths
    return paths


def _occupancy(
    obstacles: _Obstacles, paths: _Paths, horizon: float, robot_speed: FloatArray | None = None
) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """Return when each obstacle covers the samples of the robot's circles: those on lines (`_line_occupancy`),
    and the turning ones (`_turn_occupancy`), sorted by obstacle, then by each one's passes over the sample, then
    by sample. The arguments and results are `_line_occupancy`'s; a turning obstacle may cover a sample more than
    once within the horizon, each time a pair of its own (the windows of an elongated one's discs joined where they
    overlap, `_join_windows`)."""
    lines = _line_occupancy(obstacles, paths, horizon, robot_speed)
    if not obstacles.turning.index.size:
        return lines
    obstacle, point, t_in, t_out, turn = _turn_occupancy(obstacles.turning, paths, horizon)
    if obstacles.turning.index.size > np.unique(obstacles.turning.index).size:
        order = _window_order(obstacle, point, t_in, paths.x.size)
        obstacle, point, t_in, t_out, turn = _join_windows(obstacle[order], point[order], t_in[order], t_out[order])
    obstacle = np.concatenate([lines[0], obstacle])
    point = np.concatenate([lines[1], point])
    turn = np.concatenate([np.zeros(lines[0].size, dtype=np.intp), turn])
    order = _pass_order(obstacle, turn, point, paths.x.size)
    return (
        obstacle[order],
        point[order],
        np.concatenate([lines[2], t_in])[order],
        np.concatenate([lines[3], t_out])[order],
    )


@numba.njit(cache=True)
def _stably_by(order: IntArray, key: IntArray, size: int) -> IntArray:
    """Return ``order`` re-sorted by ``key[order]`` (integers in [0, size)), stably: one counting pass."""
    starts = np.zeros(size + 1, dtype=np.intp)
    for i in order:
        starts[key[i] + 1] += 1
    for k in range(size):
        starts[k + 1] += starts[k]
    out = np.empty_like(order)
    for i in order:
        out[starts[key[i]]] = i
        starts[key[i]] += 1
    return out


@numba.njit(cache=True)
def _window_order(obstacle: IntArray, point: IntArray, t_in: FloatArray, points: int) -> IntArray:
    """Return ``np.lexsort((t_in, point, obstacle))`` of pairs of ``points`` samples (the same permutation, ties
    kept in their order): counting passes by sample and by obstacle, then each run of one obstacle and sample (a
    few passes of a few discs) sorted by ``t_in`` in place, by insertion."""
    order = np.arange(obstacle.size)
    if not obstacle.size:
        return order
    order = _stably_by(order, point, points)
    order = _stably_by(order, obstacle, obstacle.max() + 1)
    start = 0
    for end in range(1, obstacle.size + 1):
        if (
            end < obstacle.size
            and obstacle[order[end]] == obstacle[order[start]]
            and point[order[end]] == point[order[start]]
        ):
            continue
        for i in range(start + 1, end):  # insertion, stable: only a later start moves past
            j, moving = i, order[i]
            while j > start and t_in[order[j - 1]] > t_in[moving]:
                order[j] = order[j - 1]
                j -= 1
            order[j] = moving
        start = end
    return order


@numba.njit(cache=True)
def _pass_order(obstacle: IntArray, turn: IntArray, point: IntArray, points: int) -> IntArray:
    """Return ``np.lexsort((point, turn, obstacle))`` of pairs of ``points`` samples (the same permutation), in
    linear time: counting passes by sample, by pass and by obstacle."""
    order = np.arange(obstacle.size)
    if not obstacle.size:
        return order
    order = _stably_by(order, point, points)
    order = _stably_by(order, turn, turn.max() + 1)
    return _stably_by(order, obstacle, obstacle.max() + 1)


@numba.njit(cache=True)
def _join_windows(
    obstacle: IntArray, point: IntArray, t_in: FloatArray, t_out: FloatArray
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, IntArray]:
    """Return the windows [t_in, t_out] [s] of pairs sorted by obstacle, sample and t_in with those of one
    obstacle and sample that overlap joined into one (an elongated obstacle's discs cover a sample one after the
    other), and each window's pass: its rank among its sample's windows."""
    n = obstacle.size
    joined, rank = np.empty(n, dtype=np.intp), np.zeros(n, dtype=np.intp)
    t_end = t_out.copy()
    k = -1
    for i in range(n):
        same = k >= 0 and obstacle[i] == obstacle[joined[k]] and point[i] == point[joined[k]]
        if same and t_in[i] <= t_end[k]:
            t_end[k] = max(t_end[k], t_out[i])
            continue
        k += 1
        joined[k], t_end[k] = i, t_out[i]
        rank[k] = rank[k - 1] + 1 if same else 0
    first = joined[: k + 1]
    return obstacle[first], point[first], t_in[first], t_end[: k + 1], rank[: k + 1]


def _turn_occupancy(
    turning: _Turning, paths: _Paths, horizon: float
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, IntArray]:
    """Return when the turning obstacles' discs cover the samples of the robot's circles within ``horizon`` [s].

    A point p is covered while the disc's centre, at angle ``w_o t`` along its orbit of radius R about the pivot,
    is within the disc's radius r of it. With rho = |p - pivot| and delta the angle of p from the centre's start
    about the pivot (in the sense of the turn),
    ``|p - c(t)|^2 = (rho - R)^2 + 4 rho R sin^2((|w_o| t - delta) / 2)``, so p is covered while
    ``|w_o| t - delta`` is within ``beta = 2 asin(sqrt(q))`` of a whole turn, ``q = (r^2 - (rho - R)^2) / (4 rho R)``
    (never where q < 0, always where q >= 1). ``rho - R`` and delta are computed from p's offset d from the
    centre, ``rho^2 - R^2 = |d|^2 + 2 R d . axis``, so that a nearly straight orbit (R large) loses no precision.

    Returns:
        obstacle, point, t_in, t_out: as `_line_occupancy`'s, ``obstacle`` indexing all the obstacles.
        turn: the pass of each pair: 0 the first time the disc covers the sample, 1 the next turn, and so on.
    """
    return _turn_pairs(
        paths.x,
        paths.y,
        paths.path,
        paths.half_step,
        turning.index,
        turning.position,
        turning.axis,
        turning.orbit,
        turning.turn_rate,
        turning.speed,
        turning.radius,
        horizon,
        prune=True,
    )


@numba.njit(cache=True, error_model="numpy")
def _turn_pairs(
    x: FloatArray,
    y: FloatArray,
    path: IntArray,
    half_step: FloatArray,
    index: IntArray,
    position: FloatArray,
    axis: FloatArray,
    orbit: FloatArray,
    turn_rate: FloatArray,
    speed: FloatArray,
    radius: FloatArray,
    horizon: float,
    prune: bool,
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, IntArray]:
    """`_turn_occupancy`'s loops, over the `_Paths` fields and the `_Turning` fields: each disc against the blocks
    that it may cover (`_may_cover`; every block unless ``prune``), then against their samples."""
    blocks = path.size
    near = (
        _near_blocks(x, y, path, half_step, position, axis, orbit, turn_rate, speed, radius, horizon)
        if prune
        else np.ones((index.size, blocks), dtype=np.bool_)
    )
    rate_max = 0.0
    for disc in range(index.size):
        if near[disc].any():
            rate_max = max(rate_max, abs(turn_rate[disc]))
    passes = math.floor(rate_max * horizon / (2.0 * np.pi)) + 2
    capacity = passes * _BLOCK * int(near.sum())
    obstacle, point = np.empty(capacity, dtype=np.intp), np.empty(capacity, dtype=np.intp)
    t_in, t_out, turn = np.empty(capacity), np.empty(capacity), np.empty(capacity, dtype=np.intp)
    kept = 0
    for disc in range(index.size):
        ax, ay, R, r = axis[disc, 0], axis[disc, 1], orbit[disc], radius[disc]
        rate = abs(turn_rate[disc])
        for block in range(blocks):
            if not near[disc, block]:
                continue
            for p in range(block * _BLOCK, (block + 1) * _BLOCK):
                dx, dy = x[p] - position[disc, 0], y[p] - position[disc, 1]
                along, across = dx * ax + dy * ay, ax * dy - ay * dx
                rho = math.sqrt(max(R * R + dx * dx + dy * dy + 2.0 * R * along, 0.0))
                # rho - R (0 at the centre of a disc that spins on the spot, where both are 0)
                off = (dx * dx + dy * dy + 2.0 * R * along) / (rho + R) if rho + R > 0.0 else 0.0
                outside = np.inf if abs(off) <= r else -np.inf  # where rho R = 0
                q = (r * r - off * off) / (4.0 * rho * R) if rho * R > 0.0 else outside
                if not q >= 0.0:
                    continue
                delta = np.sign(turn_rate[disc]) * np.arctan2(across, along + R)
                beta = 2.0 * np.arcsin(math.sqrt(min(max(q, 0.0), 1.0)))
                always = q >= 1.0
                for n in range(1 if always else passes):
                    enter = -1.0 if always else (delta - beta + 2.0 * np.pi * n) / rate
                    leave = horizon + 1.0 if always else (delta + beta + 2.0 * np.pi * n) / rate
                    if enter <= horizon and leave >= 0.0:
                        obstacle[kept], point[kept], t_in[kept], t_out[kept], turn[kept] = (
                            index[disc],
                            p,
                            enter,
                            leave,
                            n,
                        )
                        kept += 1
    return obstacle[:kept], point[:kept], t_in[:kept], t_out[:kept], turn[:kept]


@numba.njit(cache=True, error_model="numpy")
def _near_blocks(
    x: FloatArray,
    y: FloatArray,
    path: IntArray,
    half_step: FloatArray,
    position: FloatArray,
    axis: FloatArray,
    orbit: FloatArray,
    turn_rate: FloatArray,
    speed: FloatArray,
    radius: FloatArray,
    horizon: float,
) -> NDArray[np.bool_]:
    """Return which blocks (of `_Paths` ``path``) each turning disc may cover (`_may_cover`), testing first each
    run of `_GROUP` blocks of one circle as one block: its samples lie within ``n _BLOCK`` half steps of its middle
    sample (n its blocks), so a disc that cannot cover the run covers none of its blocks."""
    blocks = path.size
    near = np.zeros((position.shape[0], blocks), dtype=np.bool_)
    first = 0
    while first < blocks:
        end = first + 1
        while end < blocks and end - first < _GROUP and path[end] == path[first]:
            end += 1
        step = half_step[path[first]]
        mid = (first * _BLOCK + end * _BLOCK) // 2
        reach = (end - first) * _BLOCK * step
        for disc in range(position.shape[0]):
            if end - first > 1 and not _may_cover(
                x[mid] - position[disc, 0],
                y[mid] - position[disc, 1],
                reach,
                axis[disc],
                orbit[disc],
                radius[disc],
                turn_rate[disc],
                speed[disc],
                horizon,
            ):
                continue
            for block in range(first, end):
                middle = block * _BLOCK + _BLOCK // 2
                near[disc, block] = _may_cover(
                    x[middle] - position[disc, 0],
                    y[middle] - position[disc, 1],
                    _BLOCK * step,
                    axis[disc],
                    orbit[disc],
                    radius[disc],
                    turn_rate[disc],
                    speed[disc],
                    horizon,
                )
        first = end
    return near


@numba.njit(cache=True, error_model="numpy")
def _may_cover(
    dx: float,
    dy: float,
    reach: float,
    axis: FloatArray,
    orbit: float,
    r: float,
    turn_rate: float,
    speed: float,
    horizon: float,
) -> bool:
    """Return whether a turning disc may cover a sample of a block within ``horizon`` [s], from the offset (dx, dy)
    [m] of the block's middle from the disc's centre and the block's ``reach`` [m] (every sample within it of the
    middle): the middle is within the disc's travel, within the annulus of the orbit's radius +- r about the pivot
    (rho - R of a sample differs from its middle's by at most the reach), and within the arc that the disc's centre
    sweeps about the pivot, widened by the disc's half-angle beta (below `_turn_occupancy`'s, from the block's
    least rho) and the block's own half-angle from the pivot, ``asin(reach / rho)``. Blocks left out hold no
    sample that the disc covers."""
    ax, ay = axis[0], axis[1]
    along, across = dx * ax + dy * ay, ax * dy - ay * dx
    gain = dx * dx + dy * dy + 2.0 * orbit * along  # rho^2 - R^2
    rho = math.sqrt(max(orbit * orbit + gain, 0.0))
    off = gain / (rho + orbit) if rho + orbit > 0.0 else 0.0  # rho - R, as in `_turn_pairs`
    if not (math.hypot(dx, dy) <= speed * horizon + r + reach and abs(off) <= r + reach + _SLACK):
        return False
    inner = rho - reach
    half_block = np.arcsin(min(reach / rho, 1.0)) if inner > 0.0 else np.pi
    beta = 2.0 * np.arcsin(min(r / (2.0 * math.sqrt(inner * orbit)), 1.0)) if inner > 0.0 else np.pi
    past = np.remainder(np.sign(turn_rate) * np.arctan2(across, along + orbit), 2.0 * np.pi)
    sweep = abs(turn_rate) * horizon
    off_arc = 0.0 if past <= sweep else min(past - sweep, 2.0 * np.pi - past)
    return off_arc <= half_block + beta + _SLACK


def _line_occupancy(
    obstacles: _Obstacles, paths: _Paths, horizon: float, robot_speed: FloatArray | None = None
) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """Return when each obstacle on a line covers the samples of the robot's circles.

    A sample matters to an obstacle if it lies in the obstacle's band and the obstacle covers it within
    ``horizon`` [s] or, given the speed at which the robot drives each circle (``robot_speed`` [m/s] (K,)),
    while the robot passes there. Blocks of ``_BLOCK`` samples are first tested by their middle one, with the
    block's reach (`_line_pairs`).

    Returns:
        obstacle, point: the index of the obstacle (into ``obstacles``) and of the sample (into ``paths``) of each
            pair that matters, sorted by obstacle, then sample.
        t_in, t_out: the times [s] at which the grown obstacle's front reaches the sample and its back leaves it.
    """
    return _line_pairs(
        paths.s,
        paths.x,
        paths.y,
        paths.path,
        paths.half_step,
        np.empty(0) if robot_speed is None else robot_speed,
        robot_speed is not None,
        np.flatnonzero(obstacles.linear),
        obstacles.u_hat,
        obstacles.n_hat,
        obstacles.speed,
        obstacles.back,
        obstacles.front,
        obstacles.band_lo,
        obstacles.band_hi,
        obstacles.inv_width,
        obstacles.chords.keys,
        obstacles.chords.params,
        obstacles.radius,
        horizon,
    )


@numba.njit(cache=True)
def _line_pairs(
    s: FloatArray,
    x: FloatArray,
    y: FloatArray,
    path: IntArray,
    half_step: FloatArray,
    robot_speed: FloatArray,
    timed: bool,
    linear: IntArray,
    u_hat: FloatArray,
    n_hat: FloatArray,
    speed: FloatArray,
    back: FloatArray,
    front: FloatArray,
    band_lo: FloatArray,
    band_hi: FloatArray,
    inv_width: FloatArray,
    keys: FloatArray,
    params: FloatArray,
    radius: float,
    horizon: float,
) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """`_line_occupancy`'s loops, over the `_Paths` fields, the `_Obstacles` fields and the indices of the
    obstacles on lines (``linear``); ``robot_speed`` counts only if ``timed``."""
    blocks = path.size
    pieces = keys.size // max(speed.size, 1)
    # Each block is tested by its middle sample, with its reach: the obstacle is neither gone before the robot
    # comes nor still to come after it has gone (early and late [s]; without the robot's speed, the horizon).
    near = np.zeros((linear.size, blocks), dtype=np.bool_)
    for block in range(blocks):
        mid = block * _BLOCK + _BLOCK // 2
        step = half_step[path[block]]
        reach = _BLOCK * step
        early, late = 0.0, horizon
        if timed:  # the robot passes the block between early and late; standing, all along
            v = robot_speed[path[block]]
            inv_speed = 1.0 / v if v > 0.0 else 0.0
            stretch = reach + step  # and the stretches the samples stand for
            early = (s[mid] - stretch) * inv_speed
            late = min((s[mid] + stretch) * inv_speed + horizon * (1.0 if v == 0.0 else 0.0), horizon)
        for i in range(linear.size):
            o = linear[i]
            a = u_hat[o, 0] * x[mid] + u_hat[o, 1] * y[mid]
            b = n_hat[o, 0] * x[mid] + n_hat[o, 1] * y[mid]
            near[i, block] = (
                (a + reach - back[o] >= speed[o] * early)
                and (a - reach - front[o] <= speed[o] * late)
                and (b >= band_lo[o] - reach)
                and (b <= band_hi[o] + reach)
            )
    capacity = _BLOCK * int(near.sum())
    obstacle, point = np.empty(capacity, dtype=np.intp), np.empty(capacity, dtype=np.intp)
    t_in, t_out = np.empty(capacity), np.empty(capacity)
    kept = 0
    squared = radius * radius
    for i in range(linear.size):
        o = linear[i]
        first, last = o * pieces, (o + 1) * pieces
        for block in range(blocks):
            if not near[i, block]:
                continue
            for p in range(block * _BLOCK, (block + 1) * _BLOCK):
                a = u_hat[o, 0] * x[p] + u_hat[o, 1] * y[p]
                b = n_hat[o, 0] * x[p] + n_hat[o, 1] * y[p]
                if not (band_lo[o] <= b <= band_hi[o]):
                    continue
                # The chord's piece at b: b normalised over the band, shifted to the obstacle's block of keys.
                key = (b - band_lo[o]) * inv_width[o] + _KEY_STRIDE * o
                at = max(first + np.searchsorted(keys[first:last], key, side="right") - 1, first)
                db, back_db = b - params[1, at], b - params[5, at]
                front_a = params[0, at] + params[2, at] * db + params[3, at] * math.sqrt(max(squared - db * db, 0.0))
                back_a = (
                    params[4, at]
                    + params[6, at] * back_db
                    + params[7, at] * math.sqrt(max(squared - back_db * back_db, 0.0))
                )
                enter, leave = (a - front_a) / speed[o], (a - back_a) / speed[o]
                if enter <= horizon and leave >= 0.0:
                    obstacle[kept], point[kept], t_in[kept], t_out[kept] = o, p, enter, leave
                    kept += 1
    return obstacle[:kept], point[:kept], t_in[:kept], t_out[:kept]


def _speed_bounds(
    s: FloatArray, half_step: FloatArray, t_in: FloatArray, t_out: FloatArray, horizon: float
) -> tuple[FloatArray, FloatArray]:
    """Return the speeds [m/s] that meet an obstacle covering the path at ``s`` [m] during [t_in, t_out] [s].

    The sample stands for the path within ``half_step`` [m] of it and only contacts up to ``horizon`` [s] count
    (the interval overlaps [0, horizon]), so the bounds are
    ``[(s - half_step) / min(t_out, horizon), (s + half_step) / t_in]``, the upper +inf where the obstacle is
    already there.
    """
    s_lo = np.maximum(s - half_step, 0.0)
    with np.errstate(divide="ignore", over="ignore"):
        lo = s_lo / np.maximum(np.minimum(t_out, horizon), 1e-300)
        hi = np.where(t_in > 0.0, (s + half_step) / t_in, np.inf)
    return lo, hi


def _critical_curvatures(obstacles: _Obstacles) -> tuple[FloatArray, FloatArray]:
    """Return the curvatures [1/m] of the circles tangent to an edge of a moving obstacle's band, and how far.

    The circle of radius R centred at (0, R) is tangent to the line ``n_hat . p = c`` where ``R n_y - c = +-R``,
    that is at curvature ``kappa = (n_y -+ 1) / c``, at the point ``(0, R) + (c - R n_y) n_hat``.

    Returns:
        The curvatures and the arc lengths [m] from the robot to the tangent points.
    """
    moving = (obstacles.speed > _CREEP) & obstacles.linear
    c = np.tile(np.concatenate([obstacles.band_lo[moving], obstacles.band_hi[moving]]), 2)
    n_hat = np.tile(obstacles.n_hat[moving], (4, 1))
    half = c.size // 2
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.concatenate([n_hat[:half, 1] - 1.0, n_hat[half:, 1] + 1.0]) / c
        R = 1.0 / kappa
        offset = c - R * n_hat[:, 1]
        theta = 2.0 * np.arctan2(R + offset * n_hat[:, 1], offset * n_hat[:, 0])
        s = np.mod(theta / kappa, 2.0 * np.pi / np.abs(kappa))
    finite = np.isfinite(kappa) & np.isfinite(s)
    return kappa[finite], s[finite]


def _obstacles(observation: Mapping[str, ArrayLike], radius: float) -> _Obstacles:
    """Return the real obstacles of ``observation``, validated, grown by ``radius`` [m], in their own frames."""
    polygons = _field(observation, "obstacles", 3)
    velocities = _field(observation, "obstacle_velocities", 2)
    mask = _field(observation, "obstacle_mask", 1)
    if polygons.shape[2] != 2 or velocities.shape != (polygons.shape[0], 2) or mask.shape != polygons.shape[:1]:
        raise ValueError(
            "observation: 'obstacles' must be (N, V, 2), 'obstacle_velocities' (N, 2) and 'obstacle_mask' (N,), "
            f"got {polygons.shape}, {velocities.shape} and {mask.shape}"
        )
    if not np.all(np.isfinite(mask)):
        raise ValueError("observation: 'obstacle_mask' holds a non-finite value")
    turn_rates = _field(observation, "obstacle_turn_rates", 1) if "obstacle_turn_rates" in observation else None
    if turn_rates is not None and turn_rates.shape != mask.shape:
        raise ValueError(f"observation: 'obstacle_turn_rates' must be (N,) = {mask.shape}, got {turn_rates.shape}")
    slot = np.flatnonzero(mask > 0.5)
    polygons, velocities = polygons[slot], velocities[slot]
    turn_rates = np.zeros(slot.size) if turn_rates is None else turn_rates[slot]
    for name, values in (
        ("obstacles", polygons),
        ("obstacle_velocities", velocities),
        ("obstacle_turn_rates", turn_rates),
    ):
        bad = ~np.all(np.isfinite(values), axis=tuple(range(1, values.ndim)))
        if np.any(bad):
            raise ValueError(f"observation: '{name}' of obstacle {slot[bad][0]} holds a non-finite value")
    if slot.size and polygons.shape[1] < 2:
        raise ValueError("observation: 'obstacles' needs at least 2 vertex slots per obstacle")
    # Counter-clockwise and convex: a non-convex polygon is its hull, a point or a segment a sliver round it.
    polygons = convex_polygons(polygons)

    speed = np.hypot(velocities[:, 0], velocities[:, 1])
    moving = speed > 1e-9
    u_hat = np.where(moving[:, None], velocities / np.where(moving, speed, 1.0)[:, None], [1.0, 0.0])
    n_hat = np.stack([-u_hat[:, 1], u_hat[:, 0]], axis=1)
    A = polygons @ u_hat[:, :, None]
    B = polygons @ n_hat[:, :, None]
    A, B = A[..., 0], B[..., 0]
    chords = _chords(A, B, radius)
    speed = np.where(moving, speed, _CREEP)
    linear, turning = _Turning.of(polygons, velocities, turn_rates, radius)
    return _Obstacles(
        slot=slot,
        u_hat=u_hat,
        n_hat=n_hat,
        speed=speed,
        radius=radius,
        back=A.min(axis=1, initial=np.inf) - radius,
        front=A.max(axis=1, initial=-np.inf) + radius,
        band_lo=B.min(axis=1, initial=np.inf) - radius,
        band_hi=B.max(axis=1, initial=-np.inf) + radius,
        inv_width=1.0 / (B.max(axis=1, initial=-np.inf) - B.min(axis=1, initial=np.inf) + 2.0 * radius),
        chords=chords,
        linear=linear,
        turning=turning,
    )


def _field(observation: Mapping[str, ArrayLike], name: str, ndim: int) -> FloatArray:
    """Return ``observation[name]`` as a float64 array of ``ndim`` dimensions, or raise a clear ValueError."""
    if name not in observation:
        raise ValueError(f"observation: missing key '{name}'")
    value = np.asarray(observation[name], dtype=np.float64)
    if value.ndim != ndim:
        raise ValueError(f"observation: '{name}' must have {ndim} dimensions (one observation), got {value.shape}")
    return value


@dataclass(frozen=True, eq=False)
class CollisionModel:
    """Which held velocities (v, w) meet an obstacle within the horizon, and when: the DOVS's queries, each on the
    queried velocity's own circle, vectorised over any shape of (v, w), without the DOVS's sampled rays (built by
    `compute_collision_model`, or `compute_dovs` with them).

    Attributes:
        robot: the robot's specification.
        horizon: contacts later than this are not collisions [s].
        margin: the certified margin: no colliding velocity is called free, and one called colliding comes
            within ``2 * margin`` of an obstacle on a line (of a turning one's discs, `_cover`) [m].
    """

    robot: DifferentialDriveRobot
    horizon: float
    margin: float
    _obstacles: _Obstacles

    # --- queries ---------------------------------------------------------------------------------------------

    def collides(self, v: ArrayLike, w: ArrayLike) -> bool | BoolArray:
        """Return True where holding (v [m/s], w [rad/s]) meets an obstacle within the horizon.

        Exact on the velocity's own circle up to the margin: never False where contact happens.
        """
        time = self.time_to_collision(v, w)
        return bool(time <= self.horizon) if np.ndim(time) == 0 else time <= self.horizon

    def time_to_collision(self, v: ArrayLike, w: ArrayLike) -> float | FloatArray:
        """Return the time [s] at which holding (v [m/s], w [rad/s]) first meets an obstacle (inf if never).

        Only contacts within the horizon are found. The time is a lower bound, early by the time it takes to
        close about ``2 * margin`` (v = 0: the robot stands, or turns on the spot).
        """
        v_arr, w_arr = np.broadcast_arrays(np.asarray(v, dtype=np.float64), np.asarray(w, dtype=np.float64))
        if not (np.all(np.isfinite(v_arr)) and np.all(np.isfinite(w_arr))):
            raise ValueError("DOVS query: v and w must be finite")
        if np.any(v_arr < -1e-9):
            raise ValueError(f"DOVS query: v must be >= 0 (the robot never drives backwards), got {v_arr.min()}")
        flat_v = np.maximum(v_arr.ravel(), 0.0)
        flat_w = w_arr.ravel()
        samples = flat_v.max(initial=0.0) * self.horizon / (2.0 * self.margin) + _BLOCK
        per_chunk = max(1, int(_QUERY_POINTS // (samples * max(1, self._obstacles.speed.size))))
        times = np.concatenate(
            [
                self._first_contact(flat_v[i : i + per_chunk], flat_w[i : i + per_chunk])
                for i in range(0, max(flat_v.size, 1), per_chunk)
            ]
        )[: flat_v.size]
        return float(times[0]) if v_arr.ndim == 0 else times.reshape(v_arr.shape)

    def admissible(self, v: ArrayLike, w: ArrayLike) -> bool | BoolArray:
        """Return True where (v [m/s], w [rad/s]) is admissible: 0 <= v and v + |w| b / 2 <= v_max."""
        v_arr, w_arr = np.asarray(v, dtype=np.float64), np.asarray(w, dtype=np.float64)
        inside = (v_arr >= 0.0) & (self.robot.outer_wheel_speed(v_arr, w_arr) <= self.robot.v_max * (1.0 + 1e-9))
        return bool(inside) if inside.ndim == 0 else inside

    def free(self, v: ArrayLike, w: ArrayLike) -> bool | BoolArray:
        """Return True where (v [m/s], w [rad/s]) is admissible and does not collide within the horizon."""
        ok = np.asarray(self.admissible(v, w)) & ~np.asarray(self.collides(v, w))
        return bool(ok) if ok.ndim == 0 else ok

    def dynamic_window(
        self, v: float, w: float, dt: float, n_v: int = 7, n_w: int = 15
    ) -> tuple[FloatArray, FloatArray, BoolArray]:
        """Return the admissible velocities reachable in one period from (v, w), and which of them are free.

        The window is the planners' shared one (`planners.velocity_space.dynamic_window`): ``[v -+ a_v dt] x
        [w -+ a_w dt]`` clipped to the limits, sampled on an ``n_v`` x ``n_w`` grid with the current velocity,
        the candidates outside the admissible diamond dropped.

        Args:
            v, w: the current velocities [m/s], [rad/s].
            dt: the control period [s].
            n_v, n_w: grid points along v and w [-].

        Returns:
            The candidates' v [m/s] and w [rad/s] (flat) and a mask of those that are free.
        """
        if not (math.isfinite(dt) and dt >= 0.0) or n_v < 1 or n_w < 1:
            raise ValueError(f"dynamic_window: need dt >= 0 [s] and n_v, n_w >= 1, got {dt}, {n_v}, {n_w}")
        vv, ww = shared_dynamic_window(self.robot, (v, w), dt, n_v, n_w)
        return vv, ww, ~np.asarray(self.collides(vv, ww), dtype=bool)

    def grid(self, n_v: int = 20, n_w: int = 40) -> tuple[FloatArray, FloatArray, BoolArray, BoolArray]:
        """Return the DOVS rasterised over ``[0, v_max] x [-w_max, w_max]`` at the cells' centres.

        Returns:
            The centres' v (n_v,) [m/s] and w (n_w,) [rad/s], and (n_v, n_w) masks of the colliding cells and of
            the admissible ones.
        """
        if n_v < 1 or n_w < 1:
            raise ValueError(f"grid: need n_v, n_w >= 1, got {n_v}, {n_w}")
        v = (np.arange(n_v) + 0.5) * self.robot.v_max / n_v
        w = (np.arange(n_w) + 0.5) * 2.0 * self.robot.w_max / n_w - self.robot.w_max
        vv, ww = np.meshgrid(v, w, indexing="ij")
        return v, w, np.asarray(self.collides(vv, ww), dtype=bool), np.asarray(self.admissible(vv, ww))

    # --- the circle of each queried velocity -------------------------------------------------------------------

    def _first_contact(self, v: FloatArray, w: FloatArray) -> FloatArray:
        """Return the first contact time [s] (inf if none within the horizon) of each (v [m/s], w [rad/s])."""
        paths = _query_paths(v, w, self.horizon, self.margin)
        _, point, t_in, t_out = _occupancy(self._obstacles, paths, self.horizon, v)
        query = paths.path[point // _BLOCK]
        s, half_step = paths.s[point], paths.half_step[query]
        lo, hi = _speed_bounds(s, half_step, t_in, t_out, self.horizon)
        speed = v[query]
        hit = np.flatnonzero((speed >= lo) & (speed <= hi))
        query, speed = query[hit], speed[hit]
        reach = np.divide(s[hit] - half_step[hit], speed, out=np.zeros_like(speed), where=speed > 0.0)
        time = np.full(v.size, np.inf)
        np.minimum.at(time, query, np.maximum(np.maximum(t_in[hit], reach), 0.0))
        return time


@dataclass(frozen=True, eq=False)
class DOVS(CollisionModel):
    """The Dynamic Object Velocity Space: the velocities (v, w) that, held, meet an obstacle within the horizon.

    Built by `compute_dovs`. The rays (circles) sampled for plotting and for reading the model per path are
    ``alpha``; on each, every obstacle forbids a union of intervals of speed ``[v1, v2]`` (its DOV, one entry per
    interval in the arrays below, ordered by ray and then by time to collision: the paper's merge_obj).
    The queries (`collides`, `time_to_collision`, `free`, `dynamic_window`, `grid`: the `CollisionModel`'s) are
    computed on the queried velocity's own circle, not read off the sampled rays, and are vectorised over any shape
    of (v, w).

    Attributes:
        alpha: angle of each sampled ray in the (w, v) plane, ascending over [0, pi] [rad].
        kappa: curvature w / v of each ray's circle, 0 on the rays v = 0 (`curvature_of_alpha`) [1/m].
        R: radius of each ray's circle, v / w (inf on the straight line, 0 turning on the spot) [m].
        v_adm: the largest admissible speed on each ray (the diamond's edge) [m/s].
        ray: the ray of each DOV interval [-].
        obstacle: the observation slot of the obstacle of each interval [-].
        v1, v2: the interval's lower and upper speed [m/s]; ``v2`` is inf where every faster speed collides.
            Each ray's circle is followed as far as ``v_adm`` takes the robot within the horizon, so the
            intervals are exact up to ``v_adm``; above it they only hold what that stretch of circle forbids.
        w1, w2: the matching angular velocities ``v / R`` [rad/s].
        t1: the time the obstacle leaves Pc1, where speed v1 meets its back, or the horizon if that is sooner [s].
        t2: the time the obstacle reaches Pc2, where speed v2 meets its front [s].
        Pc1, Pc2: the points of the robot's circle where v1 and v2 are decided, (n, 2) [m].
        ttc: the earliest time any admissible speed of the interval meets its obstacle [s] (inf where none does:
            the interval lies above the ray's admissible speeds).
        obstacle_order: the observation slots of the obstacles that forbid any velocity, soonest first (those that
            no admissible velocity meets last) [-].
        obstacle_ttc: the earliest time to collision of each of those [s] (inf: no admissible velocity).
    """

    alpha: FloatArray
    kappa: FloatArray
    R: FloatArray
    v_adm: FloatArray
    ray: IntArray
    obstacle: IntArray
    v1: FloatArray
    v2: FloatArray
    w1: FloatArray
    w2: FloatArray
    t1: FloatArray
    t2: FloatArray
    Pc1: FloatArray
    Pc2: FloatArray
    ttc: FloatArray
    obstacle_order: IntArray
    obstacle_ttc: FloatArray

    def union(self) -> tuple[IntArray, FloatArray, FloatArray]:
        """Return the DOVS on the sampled rays: per ray, the merged forbidden speeds within [0, v_adm] [m/s].

        The intervals of all obstacles on a ray are merged where they overlap, and only there: the free gaps
        between obstacles stay. Returns each merged interval's ray and its lower and upper speed, sorted.
        """
        top = self.v_adm[self.ray]
        lo, hi = self.v1, np.minimum(self.v2, top)
        keep = lo <= hi
        ray, lo, hi = self.ray[keep], lo[keep], hi[keep]
        if not ray.size:
            return ray, lo, hi
        order = np.lexsort((lo, ray))
        ray, lo, hi = ray[order], lo[order], hi[order]
        # Shifting each ray's speeds by a stride larger than any speed lets one running maximum serve all rays.
        stride = 2.0 * self.robot.v_max + 1.0
        hi_key = np.maximum.accumulate(hi + stride * ray)
        starts = np.ones(ray.size, dtype=bool)
        starts[1:] = lo[1:] + stride * ray[1:] > hi_key[:-1]
        first = np.flatnonzero(starts)
        last = np.append(first[1:], ray.size) - 1
        return ray[first], lo[first], hi_key[last] - stride * ray[first]


def compute_dovs(
    observation: Mapping[str, ArrayLike],
    robot: DifferentialDriveRobot,
    horizon: float,
    *,
    n_rays: int = 61,
    margin: float = 0.015,
) -> DOVS:
    """Return the DOVS of one observation: the velocities that meet an obstacle within ``horizon`` [s].

    Args:
        observation: one observation of the env (not batched), in the robot frame: ``"obstacles"`` (N, V, 2)
            convex polygons [m], ``"obstacle_velocities"`` (N, 2) [m/s], ``"obstacle_mask"`` (N,).
        robot: the robot's specification (its radius and velocity limits).
        horizon: contacts later than this do not count [s]; 0 counts only a contact right now.
        n_rays: rays sampled uniformly in angle over [0, pi] of the (w, v) plane; the rays whose circles are
            tangent to the moving obstacles' band edges within reach are added [-].
        margin: the certified margin of the model [m] (see `DOVS`); the cost grows as ``horizon / margin``.

    Raises:
        ValueError: on a malformed or non-finite observation, a negative or non-finite horizon, ``n_rays < 2`` or
            ``margin <= 0``.
    """
    if n_rays < 2:
        raise ValueError(f"compute_dovs: n_rays must be >= 2, got {n_rays}")
    model = compute_collision_model(observation, robot, horizon, margin=margin)
    obstacles, horizon, margin = model._obstacles, model.horizon, model.margin
    uniform, uniform_paths = _uniform_rays(n_rays, robot, horizon, margin)
    critical, reach = _critical_curvatures(obstacles)
    critical = alpha_of_curvature(critical)
    critical = np.setdiff1d(critical[reach <= ray_speed(critical, robot) * horizon], uniform)
    paths = uniform_paths.join(
        _Paths.sample(curvature_of_alpha(critical), ray_speed(critical, robot) * horizon, margin)
    )
    # The rays in the order of the paths, and each one's rank among them by angle.
    alpha = np.concatenate([uniform, critical])
    rank = np.empty(alpha.size, dtype=np.intp)
    rank[np.argsort(alpha, kind="stable")] = np.arange(alpha.size)
    dov = _dov(obstacles, paths, curvature_of_alpha(alpha), ray_speed(alpha, robot), rank, horizon)
    alpha = np.sort(alpha)
    v_adm = ray_speed(alpha, robot)
    kappa = curvature_of_alpha(alpha)
    with np.errstate(divide="ignore"):
        R = np.where(kappa != 0.0, 1.0 / kappa, np.where(v_adm > 0.0, np.inf, 0.0))
    return DOVS(robot, horizon, margin, obstacles, alpha, kappa, R, v_adm, **dov)


def compute_collision_model(
    observation: Mapping[str, ArrayLike],
    robot: DifferentialDriveRobot,
    horizon: float,
    *,
    margin: float = 0.015,
) -> CollisionModel:
    """Return the `CollisionModel` of one observation: the DOVS's queries without its rays, for checking a few
    velocities (`compute_dovs`'s arguments, but for ``n_rays``).

    Raises:
        ValueError: on a malformed or non-finite observation, a negative or non-finite horizon, or
            ``margin <= 0``.
    """
    if not (isinstance(horizon, int | float) and math.isfinite(horizon) and horizon >= 0.0):
        raise ValueError(f"the DOVS: horizon must be a finite number >= 0 [s], got {horizon!r}")
    if not (isinstance(margin, int | float) and math.isfinite(margin) and margin > 0.0):
        raise ValueError(f"the DOVS: margin must be a finite number > 0 [m], got {margin!r}")
    return CollisionModel(robot, float(horizon), float(margin), _obstacles(observation, robot.radius + margin))


def _dov(
    obstacles: _Obstacles, paths: _Paths, kappa: FloatArray, v_adm: FloatArray, rank: IntArray, horizon: float
) -> dict[str, NDArray[Any]]:
    """Return every obstacle's DOV on the rays of curvature ``kappa`` [1/m] whose circles ``paths`` samples.

    The result holds the `DOVS` fields of the intervals (``ray`` ... ``obstacle_ttc``), by name, each interval's
    ray given by its ``rank`` (the ray's index in angle order). Every run of samples along which an obstacle
    covers the path within the horizon [s] gives one interval [v1, v2]: the lowest and the highest speed over
    its samples. ``v_adm`` [m/s] is each ray's largest admissible speed, for the times to collision.
    """
    # Any time within the horizon: the intervals go on past v_adm as far as the sampled circle allows.
    obstacle, point, t_in, t_out = _occupancy(obstacles, paths, horizon)
    ray = paths.path[point // _BLOCK]
    s, half_step = paths.s[point], paths.half_step[ray]
    lo, hi = _speed_bounds(s, half_step, t_in, t_out, horizon)
    # The earliest contact of an admissible speed at each sample: the fastest that meets it, or t_in; none where
    # every speed that meets it is above the ray's admissible one.
    top = np.minimum(hi, v_adm[ray])
    contact = np.maximum(t_in, np.divide(s - half_step, top, out=np.zeros_like(top), where=top > 0.0))
    contact[lo > v_adm[ray]] = np.inf
    # A run: successive samples of one circle for one obstacle.
    start = np.ones(point.size, dtype=bool)
    start[1:] = (point[1:] != point[:-1] + 1) | (obstacle[1:] != obstacle[:-1]) | (ray[1:] != ray[:-1])
    first = np.flatnonzero(start)
    run = np.cumsum(start) - 1
    if first.size:
        v1 = np.minimum.reduceat(lo, first)
        v2 = np.maximum.reduceat(hi, first)
        ttc = np.minimum.reduceat(np.maximum(contact, 0.0), first)
    else:
        v1 = v2 = ttc = np.empty(0)
    at1 = _first_where(lo == v1[run], run, first.size)
    at2 = _first_where(hi == v2[run], run, first.size)
    ray_run = ray[first]
    kappa_run = kappa[ray_run]
    with np.errstate(invalid="ignore"):
        w1 = np.where(kappa_run != 0.0, v1 * kappa_run, 0.0)
        w2 = np.where(kappa_run != 0.0, v2 * kappa_run, 0.0)
    ray_run = rank[ray_run]
    order = np.lexsort((ttc, ray_run))
    Pc1 = np.stack([paths.x[point[at1]], paths.y[point[at1]]], axis=1)
    Pc2 = np.stack([paths.x[point[at2]], paths.y[point[at2]]], axis=1)
    slot_run = obstacles.slot[obstacle[first]]
    obstacle_ttc = np.full(obstacles.slot.size, np.inf)
    np.minimum.at(obstacle_ttc, obstacle[first], ttc)
    hit = np.unique(obstacle[first])
    by_time = hit[np.argsort(obstacle_ttc[hit], kind="stable")]
    return {
        "ray": ray_run[order],
        "obstacle": slot_run[order],
        "v1": v1[order],
        "v2": v2[order],
        "w1": w1[order],
        "w2": w2[order],
        "t1": np.minimum(t_out[at1], horizon)[order],
        "t2": np.maximum(t_in[at2], 0.0)[order],
        "Pc1": Pc1[order],
        "Pc2": Pc2[order],
        "ttc": ttc[order],
        "obstacle_order": obstacles.slot[by_time],
        "obstacle_ttc": obstacle_ttc[by_time],
    }


def _first_where(condition: BoolArray, run: IntArray, runs: int) -> IntArray:
    """Return, for each of ``runs`` runs, the index of its first element where ``condition`` holds."""
    where = np.flatnonzero(condition)
    return where[np.searchsorted(run[where], np.arange(runs))]
