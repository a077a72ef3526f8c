"""Tests of the DOVS model against hand-worked geometry and brute-force simulation of constant commands."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from dovs_gym.robot import DifferentialDriveRobot
from planners.dovs.model import DOVS, compute_dovs

ROBOT = DifferentialDriveRobot()
HORIZON = 5.0  # [s]
CLEAR = 0.05  # a velocity is clearly free with more than this clearance [m]


# --- observations and the brute-force reference -----------------------------------------------------------


def observation(
    polygons: list[NDArray[np.float64]], velocities: list[tuple[float, float]], n_slots: int | None = None
) -> dict[str, NDArray[np.float32]]:
    """Return an observation of the given polygons (vertices counter-clockwise) [m] and velocities [m/s].

    Polygons are padded by repeating their last vertex, and the obstacle slots beyond them are masked out.
    """
    n_slots = len(polygons) if n_slots is None else n_slots
    n_vertices = max((len(p) for p in polygons), default=3)
    obstacles = np.zeros((n_slots, n_vertices, 2), np.float32)
    for i, polygon in enumerate(polygons):
        obstacles[i] = np.concatenate([polygon, np.repeat(polygon[-1:], n_vertices - len(polygon), axis=0)])
    obstacle_velocities = np.zeros((n_slots, 2), np.float32)
    obstacle_velocities[: len(velocities)] = np.reshape(velocities, (-1, 2))
    mask = np.zeros(n_slots, np.float32)
    mask[: len(polygons)] = 1.0
    return {
        "velocity": np.zeros(2, np.float32),
        "goal": np.array([6.0, 0.0], np.float32),
        "obstacles": obstacles,
        "obstacle_velocities": obstacle_velocities,
        "obstacle_mask": mask,
    }


def square(centre: tuple[float, float], half: float) -> NDArray[np.float64]:
    """Return the axis-aligned square of half side ``half`` [m] around ``centre`` [m], counter-clockwise."""
    return np.array([[-half, -half], [half, -half], [half, half], [-half, half]]) + centre


def random_scene(rng: np.random.Generator, n_obstacles: int = 12) -> dict[str, NDArray[np.float32]]:
    """Return a crossing-like random observation of ``n_obstacles`` obstacles, one or two of them static.

    Convex polygons of 3 to 8 vertices (on an ellipse) 0.3 to 1.2 m across, 1 to 6 m around the robot, at speeds
    of 0.14 to 0.84 m/s; most head for a point of the robot's straight path 0.5 to 3.5 m ahead.
    """
    polygons, velocities = [], []
    n_static = int(rng.integers(1, 3))
    for i in range(n_obstacles):
        size = rng.uniform(0.3, 1.2)
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 9))))
        tilt = rng.uniform(0.0, np.pi)
        ellipse = np.stack([np.cos(angles), rng.uniform(0.5, 1.0) * np.sin(angles)], axis=1) * size / 2
        rotation = np.array([[np.cos(tilt), -np.sin(tilt)], [np.sin(tilt), np.cos(tilt)]])
        bearing, distance = rng.uniform(-np.pi, np.pi), rng.uniform(1.0, 6.0)
        centre = distance * np.array([np.cos(bearing), np.sin(bearing)])
        polygons.append(ellipse @ rotation.T + centre)
        if i < n_static:
            velocities.append((0.0, 0.0))
            continue
        target = np.array([rng.uniform(0.5, 3.5), 0.0]) if rng.uniform() < 0.7 else rng.normal(size=2)
        heading = (target - centre) / np.linalg.norm(target - centre)
        velocities.append(tuple(rng.uniform(0.14, 0.84) * heading))
    return observation(polygons, velocities)


def admissible_velocities(rng: np.random.Generator, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``n`` velocities (v [m/s], w [rad/s]) uniform over the admissible set, a twentieth of them v = 0."""
    v = rng.uniform(0.0, ROBOT.v_max, 4 * n)
    w = rng.uniform(-ROBOT.w_max, ROBOT.w_max, 4 * n)
    keep = v + np.abs(w) * ROBOT.wheel_base / 2 <= ROBOT.v_max
    v, w = v[keep][:n], w[keep][:n]
    v[: n // 20] = 0.0
    return v, w


def brute_force_clearance(
    obs: dict[str, NDArray[np.float32]],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    horizon: float = HORIZON,
    dt: float = 0.005,
) -> NDArray[np.float64]:
    """Return the smallest gap [m] between the robot and any obstacle within ``horizon`` [s], holding each (v, w).

    The robot's disc drives its arc and the polygons translate (or, with ``obstacle_turn_rates``, turn about
    their pivots as the env's unicycle obstacles do), both sampled every ``dt`` [s]; the gap is the exact distance
    from the robot's centre to each polygon (0 inside) less the robot's radius, wherever it is under 0.1 m
    (farther, a lower bound from the polygon's circumscribed circle).
    """
    t = np.arange(0.0, horizon + dt / 2, dt)
    wt = np.outer(w, t)
    safe_w = np.where(np.abs(w) > 1e-12, w, 1.0)[:, None]
    straight = (np.abs(w) <= 1e-12)[:, None]
    x = np.where(straight, np.outer(v, t), v[:, None] / safe_w * np.sin(wt))
    y = np.where(straight, 0.0, v[:, None] / safe_w * (1.0 - np.cos(wt)))
    gap = np.full(v.size, np.inf)
    turn_rates = obs.get("obstacle_turn_rates", np.zeros(len(obs["obstacle_mask"])))
    for polygon, velocity, turn_rate, real in zip(
        obs["obstacles"].astype(np.float64), obs["obstacle_velocities"], turn_rates, obs["obstacle_mask"], strict=True
    ):
        if not real:
            continue
        # The robot relative to the polygon's initial position, exactly only where it comes near.
        if turn_rate == 0.0:
            px, py = x - velocity[0] * t, y - velocity[1] * t
        else:  # the robot turned back about the obstacle's pivot: the pivot's frame turns with the obstacle
            centre = 0.5 * (polygon.min(axis=0) + polygon.max(axis=0))
            speed = float(np.hypot(*velocity))
            left = np.array([-velocity[1], velocity[0]])
            pivot = centre + speed / turn_rate * left / speed if speed > 0.0 else centre  # on the spot: its centre
            angle = -float(turn_rate) * t
            rx, ry = x - pivot[0], y - pivot[1]
            px = pivot[0] + np.cos(angle) * rx - np.sin(angle) * ry
            py = pivot[1] + np.sin(angle) * rx + np.cos(angle) * ry
        centre = polygon.mean(axis=0)
        circumradius = np.max(np.hypot(*(polygon - centre).T))
        far = np.hypot(px - centre[0], py - centre[1]) - circumradius - ROBOT.radius
        near = far < 0.1
        qx, qy = px[near][:, None] - polygon[:, 0], py[near][:, None] - polygon[:, 1]
        edge = np.roll(polygon, -1, axis=0) - polygon
        length2 = np.maximum(np.sum(edge * edge, axis=1), 1e-18)
        along = np.clip((qx * edge[:, 0] + qy * edge[:, 1]) / length2, 0.0, 1.0)
        distance = np.hypot(qx - along * edge[:, 0], qy - along * edge[:, 1]).min(axis=1)
        inside = np.all(edge[:, 0] * qy - edge[:, 1] * qx >= 0.0, axis=1)
        far[near] = np.where(inside, 0.0, distance) - ROBOT.radius
        gap = np.minimum(gap, far.min(axis=1))
    return gap


def on_rays(
    rng: np.random.Generator, model: DOVS, n: int
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Return ``n`` velocities on the model's sampled rays: each one's ray and (v [m/s], w [rad/s])."""
    ray = rng.integers(0, model.alpha.size, n)
    v = rng.uniform(0.0, 1.0, n) * model.v_adm[ray]
    return ray, v, np.cos(model.alpha[ray]) / np.maximum(np.sin(model.alpha[ray]), 1e-12) * v


def read_off_rays(model: DOVS, ray: NDArray[np.intp], v: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Return whether each speed ``v`` [m/s] on its ``ray`` lies in the model's merged intervals (`DOVS.union`)."""
    union_ray, lo, hi = model.union()
    return np.any((union_ray == ray[:, None]) & (lo <= v[:, None]) & (v[:, None] <= hi), axis=1)


def turning_scene(
    rng: np.random.Generator, n_obstacles: int = 12, discs: bool = True
) -> dict[str, NDArray[np.float32]]:
    """Return `random_scene` with every moving obstacle turning at U[-0.52, 0.52] rad/s, its polygons the env's
    octagons round a 0.3 m disc (``discs``) or any."""
    obs = random_scene(rng, n_obstacles)
    moving = np.any(obs["obstacle_velocities"] != 0.0, axis=1)
    if discs:
        angles = 2.0 * np.pi * np.arange(8) / 8
        octagon = 0.3 / np.cos(np.pi / 8) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        centres = obs["obstacles"].mean(axis=1)
        obs["obstacles"] = np.zeros((n_obstacles, 8, 2), np.float32)
        obs["obstacles"][:] = octagon + centres[:, None, :]
    obs["obstacle_turn_rates"] = np.where(moving, rng.uniform(-0.52, 0.52, n_obstacles), 0.0).astype(np.float32)
    return obs


def error_rates(
    n_scenes: int, n_velocities: int, seed: int, n_obstacles: int = 12, scene=None
) -> tuple[float, float, int, int]:
    """Return the rates of false free and false colliding velocities of `DOVS.collides` on random scenes
    (`random_scene`, or ``scene(rng, n_obstacles)``).

    Returns:
        The fraction of velocities with a contact that are called free, the fraction of those with more than
        ``CLEAR`` of clearance that are called colliding, and the counts of each kind.
    """
    rng = np.random.default_rng(seed)
    false_free = false_colliding = contacts = clear = 0
    for _ in range(n_scenes):
        obs = (scene or random_scene)(rng, n_obstacles)
        v, w = admissible_velocities(rng, n_velocities)
        gap = brute_force_clearance(obs, v, w)
        said = np.asarray(compute_dovs(obs, ROBOT, HORIZON).collides(v, w))
        contacts += int(np.sum(gap <= 0.0))
        clear += int(np.sum(gap > CLEAR))
        false_free += int(np.sum((gap <= 0.0) & ~said))
        false_colliding += int(np.sum((gap > CLEAR) & said))
    return false_free / max(contacts, 1), false_colliding / max(clear, 1), contacts, clear


# --- against brute force ----------------------------------------------------------------------------------


def test_turning_discs_match_brute_force() -> None:
    false_free, false_colliding, contacts, clear = error_rates(20, 300, seed=3, scene=turning_scene)
    assert contacts > 1000 and clear > 1000
    assert false_free == 0.0
    assert false_colliding < 0.02, false_colliding


def test_the_turning_discs_coarse_test_drops_no_covered_sample() -> None:
    """The blocks of path samples that the coarse test of turning discs leaves out (outside the annulus and the arc
    each disc sweeps about its pivot) hold no sample that a disc covers within the horizon: with every block
    measured, the pairs are the same, array for array, bit for bit; and most blocks were left out."""
    from planners.dovs import model

    rng = np.random.default_rng(8)
    _, paths = model._uniform_rays(91, ROBOT, HORIZON, 0.015)
    kept = []
    for k in range(6):
        turning = model._obstacles(turning_scene(rng, 12, discs=bool(k % 2)), ROBOT.radius + 0.015).turning
        fields = (turning.index, turning.position, turning.axis, turning.orbit, turning.turn_rate, turning.speed)
        arguments = (paths.x, paths.y, paths.path, paths.half_step, *fields, turning.radius, HORIZON)
        for pruned, full in zip(model._turn_pairs(*arguments, True), model._turn_pairs(*arguments, False), strict=True):
            np.testing.assert_array_equal(pruned, full)
        middle = np.arange(paths.path.size) * 8 + 4
        for disc in range(turning.index.size):
            dx, dy = paths.x[middle] - turning.position[disc, 0], paths.y[middle] - turning.position[disc, 1]
            reach = 8 * paths.half_step[paths.path]
            kept += [
                model._may_cover(
                    *offset,
                    turning.axis[disc],
                    turning.orbit[disc],
                    turning.radius[disc],
                    turning.turn_rate[disc],
                    turning.speed[disc],
                    HORIZON,
                )
                for offset in zip(dx, dy, reach, strict=True)
            ]
    assert 0.0 < np.mean(kept) < 0.3, np.mean(kept)  # 13 % of the blocks are measured here


def test_turning_polygons_match_brute_force_conservatively() -> None:
    polygons = lambda rng, n: turning_scene(rng, n, discs=False)  # noqa: E731
    false_free, false_colliding, contacts, clear = error_rates(20, 300, seed=4, scene=polygons)
    assert contacts > 1000 and clear > 1000
    assert false_free == 0.0
    # Up to 1.2 m long and half as wide, held by up to four discs (`_cover`): 4.6 % conservative here (7.9 % as
    # the one disc about each polygon).
    assert false_colliding < 0.05, false_colliding


def spinning_scene(rng: np.random.Generator, n_obstacles: int = 12) -> dict[str, NDArray[np.float32]]:
    """Return `turning_scene`'s polygons (any shape) turning on the spot: no speed, their turn rates kept, as a
    bouncing obstacle turns at a wall."""
    obs = turning_scene(rng, n_obstacles, discs=False)
    obs["obstacle_velocities"][:] = 0.0
    return obs


def test_polygons_turning_on_the_spot_match_brute_force_conservatively() -> None:
    false_free, false_colliding, contacts, clear = error_rates(20, 300, seed=5, scene=spinning_scene)
    assert contacts > 500 and clear > 1000
    assert false_free == 0.0  # each is held by discs on orbits about its centre, not taken to stand still
    assert false_colliding < 0.05, false_colliding


def test_a_disc_spinning_on_the_spot_over_the_robot_collides_at_once() -> None:
    # Its orbit's radius and the robot's distance from its centre are both 0: rho - R is 0, not 0 / 0.
    angles = np.arange(8) * np.pi / 4
    octagon = 0.2 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    spinning = {**observation([octagon], [(0.0, 0.0)]), "obstacle_turn_rates": np.array([0.5], np.float32)}
    dovs = compute_dovs(spinning, ROBOT, HORIZON)
    assert dovs.collides(0.0, 0.0) and dovs.collides(0.0, 1.0)
    assert dovs.time_to_collision(0.3, 0.0) == 0.0


def test_a_turning_polygons_discs_hold_it_and_reach_less_far_past_it() -> None:
    """The discs of a turning polygon hold every point of it (its vertices and its edges' points), reach no farther
    past it than its own disc does, and an elongated one gets several; a round one (the env's octagons) keeps its
    own disc, so that the model of discs is what it was, bit for bit."""
    from planners.base import convex_polygons
    from planners.dovs.model import _cover

    rng = np.random.default_rng(21)
    polygons = []
    for _ in range(200):
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 9))))
        ellipse = np.stack([np.cos(angles), rng.uniform(0.2, 1.0) * np.sin(angles)], axis=1) * rng.uniform(0.3, 1.2)
        polygons.append(ellipse + rng.uniform(-3.0, 3.0, 2))
    octagon = 0.3 * np.stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)], axis=1)
    padded = convex_polygons(np.array([np.pad(p, ((0, 8 - len(p)), (0, 0)), mode="edge") for p in polygons]))
    shapes = np.concatenate([padded, octagon[None] + 1.0])
    position = 0.5 * (shapes.min(axis=1) + shapes.max(axis=1))
    disc = np.linalg.norm(shapes - position[:, None, :], axis=-1).max(axis=1)
    owner, centre, radius, whole = _cover(shapes, position, disc)
    t = np.linspace(0.0, 1.0, 21)[:, None, None]
    directions = np.stack([np.cos(np.linspace(0, 2 * np.pi, 360)), np.sin(np.linspace(0, 2 * np.pi, 360))], axis=1)
    for i, shape in enumerate(shapes):
        points = (shape + t * (np.roll(shape, -1, axis=0) - shape)).reshape(-1, 2)
        mine = owner == i
        inside = np.linalg.norm(points[:, None, :] - centre[mine], axis=-1) <= radius[mine] + 1e-12
        assert np.all(inside.any(axis=1))
        reach = (centre[mine] @ directions.T + radius[mine, None]).max(axis=0)
        own = position[i] @ directions.T + disc[i]
        assert np.all(
            reach - (shape @ directions.T).max(axis=0) <= (own - (shape @ directions.T).max(axis=0)).max() + 1e-9
        )
    counts = np.bincount(owner, minlength=len(shapes))
    assert counts[-1] == 1 and whole[owner == len(shapes) - 1].all()  # the octagon keeps its own disc
    assert np.mean(counts[:-1] > 1) > 0.3 and counts.max() <= 4


def test_the_windows_of_an_elongated_obstacles_discs_are_joined_where_they_overlap() -> None:
    """Windows of one obstacle over one sample that overlap become one (from the first's start to the last's end);
    the others stay, ranked as passes; other samples and obstacles are apart."""
    from planners.dovs.model import _join_windows

    obstacle = np.array([0, 0, 0, 0, 1])
    point = np.array([5, 5, 5, 6, 5])
    t_in, t_out = np.array([0.0, 0.5, 3.0, 0.7, 0.9]), np.array([1.0, 2.0, 4.0, 1.0, 1.2])
    joined = _join_windows(obstacle, point, t_in, t_out)
    expected = ([0, 0, 0, 1], [5, 5, 6, 5], [0.0, 3.0, 0.7, 0.9], [2.0, 4.0, 1.0, 1.2], [0, 1, 0, 0])
    for got, want in zip(joined, expected, strict=True):
        np.testing.assert_array_equal(got, want)


def test_the_pairs_compiled_orders_are_numpys_lexsorts() -> None:
    """The counting sorts that order the turning obstacles' pairs give np.lexsort's permutation, ties included."""
    from planners.dovs.model import _pass_order, _window_order

    rng = np.random.default_rng(3)
    for size in (0, 1, 2, 17, 400):
        obstacle, point, turn = (rng.integers(0, k, size).astype(np.intp) for k in (5, 7, 3))
        t_in = rng.integers(-1, 3, size).astype(np.float64) / 4.0  # few values: many ties
        np.testing.assert_array_equal(_window_order(obstacle, point, t_in, 7), np.lexsort((t_in, point, obstacle)))
        np.testing.assert_array_equal(_pass_order(obstacle, turn, point, 7), np.lexsort((point, turn, obstacle)))


def test_a_zero_turn_rate_is_the_line_model_bit_for_bit() -> None:
    obs = random_scene(np.random.default_rng(5))
    lines = compute_dovs(obs, ROBOT, HORIZON)
    turning = compute_dovs(obs | {"obstacle_turn_rates": np.zeros(12, np.float32)}, ROBOT, HORIZON)
    for name in ("alpha", "ray", "obstacle", "v1", "v2", "t1", "t2", "ttc"):
        np.testing.assert_array_equal(getattr(lines, name), getattr(turning, name))
    v, w = admissible_velocities(np.random.default_rng(6), 500)
    np.testing.assert_array_equal(lines.time_to_collision(v, w), turning.time_to_collision(v, w))


def test_collides_matches_brute_force_at_12_obstacles() -> None:
    false_free, false_colliding, contacts, clear = error_rates(n_scenes=30, n_velocities=300, seed=1)
    assert contacts > 2000 and clear > 1000  # both kinds are well represented
    assert false_free == 0.0  # the model is conservative by construction
    assert false_colliding < 0.01  # a velocity called colliding comes within 2 * margin (3 cm) of an obstacle


@pytest.mark.slow
def test_collides_matches_brute_force_at_12_obstacles_many_scenes() -> None:
    false_free, false_colliding, _, _ = error_rates(n_scenes=100, n_velocities=400, seed=2)
    assert false_free < 0.005
    assert false_colliding < 0.08


def test_sampled_rays_match_brute_force() -> None:
    """The per-ray intervals (for plotting and the planner's rays) are as right as the queries."""
    rng = np.random.default_rng(3)
    false_free = false_colliding = contacts = clear = 0
    for _ in range(8):
        obs = random_scene(rng)
        model = compute_dovs(obs, ROBOT, HORIZON)
        ray, v, w = on_rays(rng, model, 400)
        gap = brute_force_clearance(obs, v, w)
        said = read_off_rays(model, ray, v)
        contacts += int(np.sum(gap <= 0.0))
        clear += int(np.sum(gap > CLEAR))
        false_free += int(np.sum((gap <= 0.0) & ~said))
        false_colliding += int(np.sum((gap > CLEAR) & said))
    assert false_free / contacts < 0.005
    assert false_colliding / clear < 0.03


# --- one obstacle crossing the straight path, worked on paper ---------------------------------------------

# A square of half side H centred at (X, Y) moving at speed C toward -y crosses the straight path y = 0. In the
# plane of (s, C t), the grown square is a rounded square, and its corners (centres (X +- H, Y +- H)) decide:
# the slowest speed that crosses first, v2, touches the front-right corner's circle from the origin; the
# fastest that lets it pass, v1, touches the back-left corner's circle.
H, X, Y, C = 0.25, 3.0, 2.0, 0.5


def tangent_from_origin(cx: float, ctau: float, radius: float, side: float) -> tuple[float, float, float]:
    """Return the speed [m/s] of the line s = (v / C) tau tangent to a circle of (s, tau) and its point (s, tau).

    ``side`` +1 takes the tangent turned toward +s (the largest s / tau), -1 toward -s.
    """
    distance = np.hypot(cx, ctau)
    angle = np.arctan2(cx, ctau) + side * np.arcsin(radius / distance)  # from the tau axis
    foot = np.sqrt(distance**2 - radius**2)
    return C * np.tan(angle), foot * np.sin(angle), foot * np.cos(angle)


def test_one_obstacle_crossing_the_straight_path() -> None:
    obs = observation([square((X, Y), H)], [(0.0, -C)])
    model = compute_dovs(obs, ROBOT, horizon=20.0)
    straight = np.flatnonzero(np.isinf(model.R))
    assert straight.size == 1 and model.alpha[straight[0]] == pytest.approx(np.pi / 2)
    on_it = model.ray == straight[0]
    assert np.sum(on_it) == 1
    r = ROBOT.radius
    v1, s1, tau1 = tangent_from_origin(X - H, Y + H, r, -1.0)
    v2, s2, tau2 = tangent_from_origin(X + H, Y - H, r, +1.0)
    assert (v1, v2) == pytest.approx((0.51537, 1.14234), abs=1e-4)  # the numbers on paper
    # Conservative, and within what the margin allows: as exact as the grown radius r + 2 margin would be.
    v1_wide, _, _ = tangent_from_origin(X - H, Y + H, r + 2 * model.margin, -1.0)
    v2_wide, _, _ = tangent_from_origin(X + H, Y - H, r + 2 * model.margin, +1.0)
    assert v1_wide <= model.v1[on_it][0] <= v1
    assert v2 <= model.v2[on_it][0] <= v2_wide
    assert model.t1[on_it][0] == pytest.approx(tau1 / C, abs=0.1)
    assert model.t2[on_it][0] == pytest.approx(tau2 / C, abs=0.1)
    assert model.Pc1[on_it][0] == pytest.approx([s1, 0.0], abs=0.05)
    assert model.Pc2[on_it][0] == pytest.approx([s2, 0.0], abs=0.05)
    # The queries on the straight line agree: free just below v1, colliding above (v2 is beyond v_max).
    assert not model.collides(v1 - 0.01, 0.0)
    assert model.collides(v1 + 0.002, 0.0)
    assert model.collides(ROBOT.v_max, 0.0)
    assert not model.collides(0.0, 0.0)
    assert model.time_to_collision(v1 + 0.002, 0.0) == pytest.approx(s1 / (v1 + 0.002), abs=0.2)


def test_the_paper_model_on_the_straight_path_without_rounding() -> None:
    """With a point robot on a straight path the DOV is [s/t_out, s/t_in] at the band's edges: Pc1, Pc2."""
    tiny = DifferentialDriveRobot(radius=1e-6)
    model = compute_dovs(observation([square((X, Y), H)], [(0.0, -C)]), tiny, horizon=20.0, margin=1e-3)
    on_it = model.ray == np.flatnonzero(np.isinf(model.R))[0]
    t1, t2 = (Y + H) / C, (Y - H) / C
    assert model.v1[on_it][0] == pytest.approx((X - H) / t1, abs=2e-3)
    assert model.v2[on_it][0] == pytest.approx((X + H) / t2, abs=2e-3)
    assert model.t1[on_it][0] == pytest.approx(t1, abs=1e-2)
    assert model.t2[on_it][0] == pytest.approx(t2, abs=1e-2)


# --- special cases ----------------------------------------------------------------------------------------


def test_standing_still_collides_only_with_what_comes() -> None:
    coming = compute_dovs(observation([square((2.0, 0.0), 0.3)], [(-0.5, 0.0)]), ROBOT, HORIZON)
    assert coming.collides(0.0, 0.0) and coming.collides(0.0, 2.0) and coming.collides(0.0, -ROBOT.w_max)
    arrival = (2.0 - 0.3 - ROBOT.radius) / 0.5  # [s]
    assert arrival - coming.margin / 0.5 - 1e-6 <= coming.time_to_collision(0.0, 1.0) <= arrival
    leaving = compute_dovs(observation([square((2.0, 0.0), 0.3)], [(0.5, 0.0)]), ROBOT, HORIZON)
    assert not leaving.collides(0.0, 0.0)
    assert not leaving.collides(0.4, 0.0)  # too slow to catch up with it
    assert not leaving.collides(ROBOT.v_max, 0.0)  # it closes the 1.4 m gap at 0.2 m/s: in 7 s
    assert compute_dovs(observation([square((2.0, 0.0), 0.3)], [(0.5, 0.0)]), ROBOT, 8.0).collides(ROBOT.v_max, 0.0)
    late = compute_dovs(observation([square((2.0, 0.0), 0.3)], [(-0.5, 0.0)]), ROBOT, horizon=2.0)
    assert not late.collides(0.0, 0.0)  # it arrives at 2.8 s, after the horizon


def test_a_static_obstacle_blocks_what_reaches_it_within_the_horizon() -> None:
    model = compute_dovs(observation([square((3.0, 0.0), 0.2)], [(0.0, 0.0)]), ROBOT, HORIZON)
    reach = 3.0 - 0.2 - ROBOT.radius  # [m]
    v = np.array([0.0, 0.9 * reach / HORIZON, 1.01 * reach / HORIZON, ROBOT.v_max])
    assert model.collides(v, np.zeros(4)).tolist() == [False, False, True, True]
    assert model.time_to_collision(ROBOT.v_max, 0.0) == pytest.approx(reach / ROBOT.v_max, abs=0.05)
    assert not model.collides(ROBOT.v_max / 2, ROBOT.w_max / 2)  # turning on the spot-ish: never gets there
    straight = model.ray == np.flatnonzero(np.isinf(model.R))[0]
    assert model.v1[straight] == pytest.approx([reach / HORIZON], abs=2 * model.margin / HORIZON)
    assert model.v2[straight] == [np.inf]
    assert model.ttc[straight] == pytest.approx([reach / ROBOT.v_max], abs=2 * model.margin / ROBOT.v_max)
    assert model.obstacle_ttc == pytest.approx(model.ttc[straight])


def test_an_obstacle_that_only_speeds_above_the_admissible_meet_has_no_time_to_collision() -> None:
    """A fast obstacle crosses 2 m ahead in the first half second: only 3 m/s and more would meet it, so it
    forbids velocities (its intervals) but none that the robot can drive, and no time to collision is finite."""
    model = compute_dovs(observation([square((2.0, -1.0), 0.2)], [(0.0, 3.0)]), ROBOT, HORIZON)
    straight = model.ray == np.flatnonzero(np.isinf(model.R))[0]
    assert straight.any() and np.all(model.v1[straight] > ROBOT.v_max)
    assert np.all(np.isinf(model.ttc))
    assert model.obstacle_order.tolist() == [0] and np.isinf(model.obstacle_ttc).all()
    assert not model.collides(np.linspace(0.0, ROBOT.v_max, 8), np.zeros(8)).any()


def test_an_obstacle_touching_the_robot_now_forbids_everything() -> None:
    model = compute_dovs(observation([square((0.5, 0.0), 0.3)], [(0.3, 0.3)]), ROBOT, HORIZON)
    v, w = admissible_velocities(np.random.default_rng(0), 200)
    assert np.all(model.collides(v, w))
    assert np.all(model.time_to_collision(v, w) == 0.0)


def test_the_horizon_bounds_the_contacts() -> None:
    obs = observation([square((3.0, 0.0), 0.2)], [(0.0, 0.0)])
    assert compute_dovs(obs, ROBOT, 10.0).collides(0.3, 0.0)
    assert not compute_dovs(obs, ROBOT, 5.0).collides(0.3, 0.0)  # 2.5 m at 0.3 m/s: 8.3 s


def test_the_union_of_a_dovs_without_intervals_is_empty() -> None:
    """An obstacle that never comes within the horizon forbids nothing: the union is three empty arrays."""
    obs = observation([square((4.0, 4.0), 0.2)], [(0.5, 0.0)])
    model = compute_dovs(obs, ROBOT, 1.0)
    ray, lo, hi = model.union()
    assert ray.size == lo.size == hi.size == 0
    assert not np.any(model.collides(0.3, np.linspace(-1.0, 1.0, 5)))


def test_a_circle_that_crosses_a_band_twice_keeps_the_gap() -> None:
    """Two obstacles on one ray leave the speeds between them free; the union keeps the gap."""
    # The near one crosses 1.5 m ahead between about 1 and 2.3 s, the far one 3.5 m ahead between 11 and 14 s.
    obs = observation([square((1.5, -1.3), 0.2), square((3.5, 4.9), 0.2)], [(0.0, 0.8), (0.0, -0.4)])
    model = compute_dovs(obs, ROBOT, 15.0)
    ray, lo, hi = model.union()
    straight = ray == np.flatnonzero(np.isinf(model.R))[0]
    assert np.sum(straight) == 2  # two forbidden intervals with a free gap between them
    assert lo[straight] == pytest.approx([0.229, 0.489], abs=0.01)
    assert hi[straight] == pytest.approx([0.352, ROBOT.v_max], abs=0.01)
    v = np.linspace(0.0, ROBOT.v_max, 141)
    gap = brute_force_clearance(obs, v, np.zeros_like(v), horizon=15.0)
    said = np.asarray(model.collides(v, np.zeros_like(v)))
    assert not np.any((gap <= 0.0) & ~said)
    assert not np.any((gap > CLEAR) & said)


def test_nothing_collides_without_obstacles() -> None:
    v, w = admissible_velocities(np.random.default_rng(1), 100)
    empty = observation([], [])
    masked = observation([square((1.0, 0.0), 0.3)], [(-0.5, 0.0)])
    masked["obstacle_mask"][:] = 0.0
    for obs in (empty, masked):
        model = compute_dovs(obs, ROBOT, HORIZON)
        assert not np.any(model.collides(v, w))
        assert np.all(np.isinf(model.time_to_collision(v, w)))
        assert model.ray.size == 0 and model.obstacle_order.size == 0
        assert np.all(model.free(v, w))


def test_a_zero_horizon_counts_only_a_contact_now() -> None:
    near = compute_dovs(observation([square((1.0, 0.0), 0.3)], [(-0.5, 0.0)]), ROBOT, 0.0)
    assert not near.collides(ROBOT.v_max, 0.0) and not near.collides(0.0, 0.0)
    touching = compute_dovs(observation([square((0.5, 0.0), 0.3)], [(0.0, 0.0)]), ROBOT, 0.0)
    assert touching.collides(0.0, 0.0) and touching.collides(ROBOT.v_max, 0.0)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda obs: obs["obstacles"].__setitem__((0, 1, 0), np.nan), "'obstacles' of obstacle 0"),
        (lambda obs: obs["obstacle_velocities"].__setitem__((0, 1), np.inf), "'obstacle_velocities' of obstacle 0"),
        (lambda obs: obs["obstacle_mask"].__setitem__(0, np.nan), "'obstacle_mask'"),
        (lambda obs: obs.pop("obstacles"), "missing key 'obstacles'"),
        (lambda obs: obs.__setitem__("obstacles", obs["obstacles"][None]), "3 dimensions"),
        (lambda obs: obs.__setitem__("obstacle_mask", np.ones(3, np.float32)), "must be (N, V, 2)"),
    ],
)
def test_bad_observations_raise_clear_errors(change, message: str) -> None:
    obs = observation([square((1.0, 1.0), 0.3)], [(0.1, 0.0)])
    change(obs)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        compute_dovs(obs, ROBOT, HORIZON)


def test_non_convex_and_point_like_obstacles_are_their_hulls() -> None:
    dent = square((1.0, 0.0), 0.3)
    dented = np.array([dent[0], dent[1], [1.0, 0.0], dent[2], dent[3]])  # a vertex pushed in to the centre
    v, w = admissible_velocities(np.random.default_rng(7), 400)
    hull = compute_dovs(observation([dent], [(0.0, 0.2)]), ROBOT, HORIZON).time_to_collision(v, w)
    dented_model = compute_dovs(observation([dented], [(0.0, 0.2)]), ROBOT, HORIZON)
    np.testing.assert_array_equal(dented_model.time_to_collision(v, w), hull)
    # A point obstacle is the robot's disc (grown by the margin) about it: it collides where brute force touches.
    point = observation([np.array([[1.0, 0.4]] * 3)], [(0.0, -0.1)])
    said = np.asarray(compute_dovs(point, ROBOT, HORIZON).collides(v, w))
    gap = brute_force_clearance(observation([square((1.0, 0.4), 1e-4)], [(0.0, -0.1)]), v, w)  # its inside test
    # would count a polygon of one repeated point as holding every point
    assert not np.any((gap <= 0.0) & ~said) and np.any(said) and not np.all(said)


def test_nan_in_an_empty_slot_is_ignored() -> None:
    obs = observation([square((1.0, 1.0), 0.3)], [(0.1, 0.0)], n_slots=2)
    obs["obstacles"][1] = np.nan
    assert not compute_dovs(obs, ROBOT, HORIZON).collides(0.0, 0.0)


@pytest.mark.parametrize("horizon", [-1.0, np.inf, np.nan])
def test_bad_horizons_raise(horizon: float) -> None:
    with pytest.raises(ValueError, match="horizon"):
        compute_dovs(observation([], []), ROBOT, horizon)


def test_bad_queries_raise() -> None:
    model = compute_dovs(observation([square((2.0, 0.0), 0.3)], [(0.0, 0.0)]), ROBOT, HORIZON)
    with pytest.raises(ValueError, match="finite"):
        model.collides(np.nan, 0.0)
    with pytest.raises(ValueError, match="v must be >= 0"):
        model.collides(-0.1, 0.0)


def test_clockwise_and_padded_polygons_give_the_same_model() -> None:
    rng = np.random.default_rng(4)
    obs = random_scene(rng)
    v, w = admissible_velocities(rng, 500)
    expected = compute_dovs(obs, ROBOT, HORIZON).time_to_collision(v, w)
    reversed_obs = dict(obs)
    reversed_obs["obstacles"] = obs["obstacles"][:, ::-1].copy()  # clockwise, padding first
    padded = observation([], [])
    padded.update(obstacles=np.concatenate([obs["obstacles"], obs["obstacles"][:, -1:]], axis=1))
    padded.update(obstacle_velocities=obs["obstacle_velocities"], obstacle_mask=obs["obstacle_mask"])
    for other in (reversed_obs, padded):
        assert np.allclose(compute_dovs(other, ROBOT, HORIZON).time_to_collision(v, w), expected)


def test_dynamic_window_and_grid_agree_with_collides() -> None:
    model = compute_dovs(random_scene(np.random.default_rng(5)), ROBOT, HORIZON)
    v, w, free = model.dynamic_window(0.3, 0.5, dt=0.2)
    assert v.size == 7 * 15 + 1  # the grid and the current velocity
    assert np.all(np.abs(v - 0.3) <= ROBOT.a_v * 0.2 + 1e-12) and np.all(np.abs(w - 0.5) <= ROBOT.a_w * 0.2 + 1e-12)
    assert np.array_equal(free, ~model.collides(v, w))
    v_cells, w_cells, colliding, admissible = model.grid(20, 40)
    assert colliding.shape == admissible.shape == (20, 40)
    vv, ww = np.meshgrid(v_cells, w_cells, indexing="ij")
    assert np.array_equal(colliding, model.collides(vv, ww))
    assert np.array_equal(admissible, model.admissible(vv, ww))
    assert np.array_equal(model.free(vv, ww), admissible & ~colliding)


def test_intervals_are_ordered_by_ray_then_time_to_collision() -> None:
    model = compute_dovs(random_scene(np.random.default_rng(6)), ROBOT, HORIZON)
    assert model.ray.size > 0
    assert np.all(np.diff(model.ray) >= 0)
    same_ray = np.diff(model.ray) == 0
    assert np.all(np.diff(model.ttc)[same_ray] >= 0.0)
    assert np.all(np.diff(model.obstacle_ttc) >= 0.0)
    for slot, ttc in zip(model.obstacle_order, model.obstacle_ttc, strict=True):
        assert ttc == model.ttc[model.obstacle == slot].min()
    assert np.all(model.v1 <= model.v2)
    # w = v / R on each interval's ray.
    R = model.R[model.ray]
    finite = np.isfinite(R) & (R != 0) & np.isfinite(model.v2)
    assert np.allclose(model.w2[finite] * R[finite], model.v2[finite])


@pytest.mark.parametrize(("gap", "collides"), [(0.04, False), (-0.01, True)])
def test_corners_are_rounded_not_sharp(gap: float, collides: bool) -> None:
    """A diamond's corner `gap` [m] clear of the straight path: sharp offset corners would reach 12 cm further."""
    half = 0.3
    centre = (2.5, ROBOT.radius + gap + half)
    diamond = np.array([[0.0, -half], [half, 0.0], [0.0, half], [-half, 0.0]]) + centre
    obs = observation([diamond], [(0.0, 0.0)])
    assert compute_dovs(obs, ROBOT, HORIZON).collides(ROBOT.v_max, 0.0) is collides
    straight = brute_force_clearance(obs, np.array([ROBOT.v_max]), np.zeros(1))
    assert straight[0] == pytest.approx(gap, abs=1e-5)  # float32 vertices


def test_awkward_polygons_are_never_called_free_in_contact() -> None:
    """Thin slivers, collinear and repeated vertices, clockwise order, static and fast obstacles, near and far."""
    rng = np.random.default_rng(8)
    contacts = false_free = 0
    for _ in range(30):
        polygons, velocities = [], []
        for _ in range(int(rng.integers(1, 5))):
            centre = rng.uniform(-3.0, 3.0, 2) + np.array([1.5, 0.0])
            along = rng.normal(size=2)
            along /= np.linalg.norm(along)
            across = 1e-4 * np.array([along[1], -along[0]])
            polygons.append(
                [
                    np.array([-0.5 * along - across, 0.5 * along - across, 0.5 * along, -0.5 * along]),  # a sliver
                    np.array([[-0.3, -0.3], [0.0, -0.3], [0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]),
                    np.array([[0.0, 0.0], [0.0, 0.5], [0.6, 0.0]]),  # clockwise
                ][int(rng.integers(0, 3))]
                + centre
            )
            velocities.append((0.0, 0.0) if rng.uniform() < 0.2 else tuple(rng.uniform(-0.8, 0.8, 2)))
        obs = observation(polygons, velocities)
        v, w = admissible_velocities(rng, 200)
        gap = brute_force_clearance(obs, v, w)
        said = np.asarray(compute_dovs(obs, ROBOT, HORIZON).collides(v, w))
        contacts += int(np.sum(gap <= 0.0))
        false_free += int(np.sum((gap <= 0.0) & ~said))
    assert contacts > 500
    assert false_free == 0


def test_the_envs_turning_crossers_are_modelled_conservatively_within_5_percent() -> None:
    """The env's own turning crossers (crossing-12, turning at up to 0.52 rad/s, their polygons turning with their
    headings), seen some periods into their episodes: none of the colliding velocities is called free, and under
    5 % of those with more than 5 cm of clearance are called colliding (1.0 % here; 3.4 % with one disc each)."""
    import gymnasium as gym

    import dovs_gym

    kwargs = {"obstacle_motion": "unicycle", "turn_rate": (0.0, 0.52), "observe_turn_rates": True}
    env = gym.make(dovs_gym.ENV_ID, scenario="crossing", n_obstacles=12, **kwargs)
    seeds = iter(range(15))

    def seen(rng: np.random.Generator, n_obstacles: int) -> dict[str, NDArray[np.float32]]:
        observation, _ = env.reset(seed=next(seeds))
        for _ in range(int(rng.integers(0, 15))):
            observation, *_ = env.step(np.array([-0.5, 0.0], np.float32))
        return observation

    false_free, false_colliding, contacts, clear = error_rates(15, 300, seed=0, scene=seen)
    assert contacts > 300 and clear > 2000
    assert false_free == 0 and false_colliding < 0.05, (false_free, false_colliding)
