"""Every scenario's scenes keep the rules, checked with pymunk's own collision tests; crossing is timed."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.motion import CrowdMotion, UnicycleMotion
from dovs_gym.scenarios import SCENARIOS, ScenarioConfig, random_polygon, straight_run_time

ROBOT_RADIUS = 0.3


def touching(space: pymunk.Space, shape: pymunk.Shape) -> set[int]:
    """Return the indices of the obstacles in ``space`` that ``shape`` intersects, by pymunk's narrow phase."""
    shape.update(pymunk.Transform.identity())
    return {hit.shape.index for hit in space.shape_query(shape) if hit.shape is not shape}  # type: ignore[union-attr]


@settings(max_examples=60, deadline=None)
@given(
    scenario=st.sampled_from(sorted(SCENARIOS)),
    seed=st.integers(0, 2**31 - 1),
    n_moving=st.integers(0, 14),
    n_static=st.integers(0, 6),
)
def test_no_scene_starts_in_contact_or_with_the_goal_covered(
    scenario: str, seed: int, n_moving: int, n_static: int
) -> None:
    family = SCENARIOS[scenario]
    fixed = family.fixed
    n_static = n_static if family.takes_static else 0
    env = DynamicObstaclesEnv(
        scenario=scenario,
        n_obstacles=None if fixed else n_moving,
        n_static=None if fixed else n_static,
    )
    env.reset(seed=seed)
    assert env.world is not None
    scene = env.world.scene
    expected = (family.n_moving, family.n_static) if fixed else (n_moving, n_static)
    assert len(scene.obstacles) == sum(expected)
    assert sum(o.is_static for o in scene.obstacles) == expected[1]
    space = pymunk.Space()
    shapes = []
    for i, obstacle in enumerate(scene.obstacles):
        shape = pymunk.Poly(space.static_body, obstacle.polygon_at(0.0).tolist())
        shape.index = i  # type: ignore[attr-defined]
        space.add(shape)
        shapes.append(shape)
    assert not touching(space, pymunk.Circle(None, ROBOT_RADIUS, scene.start[:2])), "contact at the start"
    assert not touching(space, pymunk.Circle(None, ROBOT_RADIUS, scene.goal)), "an obstacle covers the goal"
    for i, shape in enumerate(shapes):
        assert not touching(space, shape), f"obstacle {i} overlaps another at the start"


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_random_polygons_are_convex_counter_clockwise_and_within_size(seed: int) -> None:
    config = ScenarioConfig()
    polygon = random_polygon(np.random.default_rng(seed), config)
    assert 3 <= len(polygon) <= 8
    edges = np.roll(polygon, -1, axis=0) - polygon
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    assert np.all(turns > 0), "not strictly convex and counter-clockwise"
    width = max(np.linalg.norm(p - q) for p in polygon for q in polygon)
    assert width <= config.size_range[1] + 1e-9


def test_straight_run_time() -> None:
    # 0.3 m/s^2 up to 0.7 m/s: the ramp takes 7/3 s and covers 0.8167 m.
    assert straight_run_time(0.5, 0.7, 0.3) == pytest.approx(math.sqrt(2 * 0.5 / 0.3))
    assert straight_run_time(8.0, 0.7, 0.3) == pytest.approx(7 / 3 + (8.0 - 0.49 / 0.6) / 0.7)


def test_crossing_obstacles_are_timed_to_meet_a_straight_run() -> None:
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=6)
    for seed in range(20):
        env.reset(seed=seed)
        assert env.world is not None
        for obstacle in env.world.scene.obstacles:
            # When the obstacle's reference point crosses the line y = 0, the robot would be right there.
            crossing_time = -obstacle.position[1] / obstacle.velocity[1]
            along = obstacle.position[0] + crossing_time * obstacle.velocity[0]
            robot_time = straight_run_time(along, env.robot.v_max, env.robot.a_v)
            assert abs(crossing_time - robot_time) <= 0.25 + 1e-9
            assert 0.14 <= np.linalg.norm(obstacle.velocity) <= 0.84


def test_obstacle_speeds_follow_the_range() -> None:
    env = DynamicObstaclesEnv(scenario="random", n_obstacles=12, obstacle_speed=(0.5, 0.6))
    env.reset(seed=0)
    assert env.world is not None
    speeds = np.linalg.norm(env.world.velocities, axis=1)
    assert np.all((speeds >= 0.5) & (speeds <= 0.6))


def test_paper_scenes_are_fixed() -> None:
    env = DynamicObstaclesEnv(scenario="paper_1")
    first, _ = env.reset(seed=0)
    again, _ = env.reset(seed=99)
    np.testing.assert_array_equal(first["obstacles"], again["obstacles"])


def test_turning_crossers_are_timed_along_their_arcs() -> None:
    """Each unicycle obstacle of crossing reaches a point of the start-goal line along its own arc when a robot
    driving straight at the goal at full speed gets there, give or take a quarter second."""
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=6, obstacle_motion="unicycle", turn_rate=(0.2, 0.52))
    times = np.arange(0.0, 40.0, 0.002)
    for seed in range(20):
        env.reset(seed=seed)
        assert env.world is not None
        for obstacle in env.world.scene.obstacles:
            motion = obstacle.motion
            assert isinstance(motion, UnicycleMotion) and 0.2 <= abs(motion.turn_rate) <= 0.52
            track = obstacle.positions_at(times)
            met = [
                abs(t - straight_run_time(x, env.robot.v_max, env.robot.a_v))
                for t, (x, y) in zip(times, track, strict=True)
                if abs(y) < 0.002 and 1.5 - 1e-6 <= x <= 7.5 + 1e-6
            ]
            assert met and min(met) <= 0.25 + 0.01


def test_driving_straight_through_turning_crossers_mostly_collides() -> None:
    """crossing stays a real test when its obstacles turn: going straight at the goal collides in most episodes."""
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=6, obstacle_motion="unicycle")
    collisions = 0
    for seed in range(40):
        env.reset(seed=seed)
        for _ in range(200):
            *_, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
            if terminated or truncated:
                break
        collisions += info["collision"]
    assert collisions >= 20


def test_arcs_follows_the_dovs_groups_protocol() -> None:
    env = DynamicObstaclesEnv(scenario="arcs")
    for seed in range(30):
        env.reset(seed=seed)
        assert env.world is not None
        scene = env.world.scene
        (sx, sy, theta), (gx, gy) = scene.start, scene.goal
        assert theta == 0.0 and max(abs(sx), abs(sy), abs(gx), abs(gy)) <= 3.0
        assert math.hypot(gx - sx, gy - sy) >= 4.0
        assert scene.arena == (-3.5, -3.5, 3.5, 3.5) and scene.time_limit == 60.0
        assert len(scene.obstacles) == 6
        for obstacle in scene.obstacles:
            motion = obstacle.motion
            assert isinstance(motion, UnicycleMotion) and motion.bounce
            assert 0.2 <= motion.speed <= 1.2 and abs(motion.turn_rate) <= 0.52
            radii = np.hypot(*obstacle.vertices.T)
            assert np.allclose(radii, 0.2 / math.cos(math.pi / 8))  # the 8-gon around a 0.2 m disc


def test_circle_crossing_follows_crowdnavs_protocol() -> None:
    env = DynamicObstaclesEnv(scenario="circle_crossing", robot="crowdnav")
    assert (env.robot.radius, env.robot.v_max, env.robot.w_max) == (0.3, 1.0, 2.0)
    for seed in range(30):
        env.reset(seed=seed)
        assert env.world is not None
        scene = env.world.scene
        assert scene.start == (0.0, -4.0, 0.5 * math.pi) and scene.goal == (0.0, 4.0)
        assert scene.time_limit == 25.0 and len(scene.obstacles) == 5
        for obstacle in scene.obstacles:
            motion = obstacle.motion
            assert isinstance(motion, CrowdMotion) and motion.preferred_speed == 1.0
            assert np.allclose(motion.goals, [-obstacle.position])  # the antipodal point
            assert abs(np.hypot(*obstacle.position) - 4.0) <= 0.5 * math.sqrt(2) + 1e-9
        # CrowdNav's discomfort rule: each human starts 0.8 m (two radii and 0.2 m) or more from every other
        # agent's start and goal, the robot's included.
        starts = np.array([o.position for o in scene.obstacles])
        for k, own in enumerate(starts):
            others = np.delete(starts, k, axis=0)
            points = np.vstack([others, -others, [scene.start[:2], scene.goal]])
            assert np.hypot(*(points - own).T).min() >= 0.8
        assert scene.crowd is not None and scene.crowd.arrival_time == 1.0


def test_circle_crossings_humans_slow_over_their_last_metre() -> None:
    # CrowdNav's ORCA humans prefer the offset to their goal, capped at 1 m/s: 0.5 m off, 0.5 m/s.
    env = DynamicObstaclesEnv(scenario="circle_crossing", robot="crowdnav")
    env.reset(seed=0)
    assert env.world is not None
    (driver,) = env.world.drivers
    speeds: list[tuple[float, float]] = []
    for _ in range(60):
        env.step(np.array([-1.0, 0.0], np.float32))  # the robot stands: the humans see no one else there
        distances = np.hypot(*(driver.current_goals - driver.positions).T)
        speeds += zip(distances.tolist(), np.hypot(*driver.velocities.T).tolist(), strict=True)
    near = [(d, v) for d, v in speeds if 0.3 <= d <= 0.9]
    assert len(near) >= 5
    for distance, speed in near:
        assert speed <= distance + 0.05


def test_crowd_agents_take_their_next_goal_on_arrival() -> None:
    env = DynamicObstaclesEnv(scenario="crowd", n_obstacles=4, n_static=0)
    env.reset(seed=2)
    world = env.world
    assert world is not None
    (driver,) = world.drivers
    first = driver.current_goals.copy()
    for _ in range(250):
        env.step(np.array([-1.0, 0.0], np.float32))
        if world.collided:
            break
    assert np.any(driver.goal_index > 0), "no agent reached its first goal in 50 s"
    moved_on = driver.goal_index > 0
    assert not np.allclose(driver.current_goals[moved_on], first[moved_on])


def test_crowd_goals_are_off_the_static_polygons() -> None:
    """ORCA keeps an agent's disc off the static polygons, so a goal nearer one than the disc would never be
    reached and the agent would stand against the polygon for the rest of the episode."""
    from dovs_gym.geometry import point_polygon_distance
    from dovs_gym.scenarios import HUMAN_RADIUS

    env = DynamicObstaclesEnv(scenario="crowd")
    for seed in range(20):
        env.reset(seed=seed)
        assert env.world is not None
        walls = [o.polygon_at(0.0) for o in env.world.scene.obstacles if o.is_static]
        for obstacle in env.world.scene.obstacles:
            if isinstance(obstacle.motion, CrowdMotion):
                for goal in obstacle.motion.goals:
                    assert all(point_polygon_distance(np.array(goal), wall) > HUMAN_RADIUS for wall in walls)
