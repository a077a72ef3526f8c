"""The obstacle motion models against independent truth: closed-form arcs, polylines walked by hand, ORCA's
guarantees, and contact against brute-force geometry for every model."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.geometry import point_polygon_distance
from dovs_gym.kinematics import propagate
from dovs_gym.motion import BOUNCE_TURN_RATE, CrowdMotion, UnicycleMotion, WaypointMotion
from dovs_gym.scenarios import Obstacle, ScenarioConfig, Scene, disc, random_polygon

SAMPLE = 5e-4  # [s] the brute-force reference's time resolution
STILL = np.array([-1.0, 0.0], np.float32)  # v = 0, w = 0: the robot stays where it is

Truth = Callable[[float], tuple[np.ndarray, float]]  # time [s] -> (position (2,), shape angle [rad])


def arc_truth(p0: np.ndarray, motion: UnicycleMotion) -> Truth:
    """The arc about its centre: p(t) = c + R (sin(h0 + w t), -cos(h0 + w t)), R = v / w (a line for w = 0)."""
    v, h0, w = motion.speed, motion.heading, motion.turn_rate

    def truth(t: float) -> tuple[np.ndarray, float]:
        if w == 0.0:
            return p0 + v * t * np.array([math.cos(h0), math.sin(h0)]), 0.0
        r = v / w
        centre = p0 + r * np.array([-math.sin(h0), math.cos(h0)])
        h = h0 + w * t
        return centre + r * np.array([math.sin(h), -math.cos(h)]), w * t

    return truth


def polyline_truth(motion: WaypointMotion) -> Truth:
    """Walk the polyline segment by segment, as a person would (looping, reversing or stopping at its end)."""
    points = [np.array(p, dtype=float) for p in motion.points]
    forth = list(itertools.pairwise(points))
    if motion.at_end == "loop":
        legs = [*forth, (points[-1], points[0])]
    elif motion.at_end == "reverse":
        legs = forth + [(b, a) for a, b in reversed(forth)]
    else:
        legs = forth

    def truth(t: float) -> tuple[np.ndarray, float]:
        left = motion.speed * t
        while True:
            for a, b in legs:
                length = float(np.linalg.norm(b - a))
                if left <= length:
                    return a + (b - a) * (left / length), 0.0
                left -= length
            if motion.at_end == "stop":
                return legs[-1][1].copy(), 0.0

    return truth


def test_unicycle_positions_follow_the_closed_form_arc() -> None:
    rng = np.random.default_rng(3)
    motions = [UnicycleMotion(float(rng.uniform(0.2, 1.2)), float(rng.uniform(-3, 3)), w) for w in (0.52, -0.3, 0.0)]
    starts = [np.array([4.0, 3.0]), np.array([6.0, -3.0]), np.array([3.0, -6.0])]
    shape = random_polygon(rng, ScenarioConfig())
    obstacles = tuple(Obstacle.moving(shape, p, m) for p, m in zip(starts, motions, strict=True))
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=3)
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (8.0, 0.0), obstacles)})
    world = env.world
    assert world is not None
    truths = [arc_truth(p, m) for p, m in zip(starts, motions, strict=True)]
    for _ in range(150):
        env.step(STILL)
        for i, truth in enumerate(truths):
            position, angle = truth(world.time)
            assert np.allclose(world.obstacle_positions()[i], position, atol=1e-9)
            assert world.angles[i] == pytest.approx(angle, abs=1e-9)
            turned = shape @ np.array([[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
            assert np.allclose(world.obstacle_polygons()[i][: len(shape)], turned + position, atol=1e-9)
            assert world.turn_rates[i] == motions[i].turn_rate
            heading = motions[i].heading + motions[i].turn_rate * world.time
            velocity = motions[i].speed * np.array([math.cos(heading), math.sin(heading)])
            assert np.allclose(world.velocities[i], velocity, atol=1e-9)


def test_observed_turn_rates_only_when_asked() -> None:
    plain = DynamicObstaclesEnv(scenario="crossing", obstacle_motion="unicycle")
    asked = DynamicObstaclesEnv(scenario="crossing", obstacle_motion="unicycle", observe_turn_rates=True)
    assert "obstacle_turn_rates" not in plain.observation_space.spaces
    observation, _ = asked.reset(seed=4)
    assert asked.observation_space.contains(observation)
    world = asked.world
    assert world is not None
    real = observation["obstacle_mask"] > 0
    rates = observation["obstacle_turn_rates"][real]
    assert np.all(np.abs(rates) <= 0.52 + 1e-6) and np.any(rates > 0.0) and np.any(rates < 0.0)
    # Each slot's rate is its own obstacle's, with its sign: the slots are the obstacles nearest first.
    x, y, theta = world.state[:3]
    c, s = math.cos(theta), math.sin(theta)
    polygons = world.obstacle_polygons()
    for polygon, rate in zip(observation["obstacles"][real], rates, strict=True):
        back = polygon.astype(np.float64) @ np.array([[c, s], [-s, c]]) + (x, y)
        (match,) = np.flatnonzero([np.allclose(back, p, atol=1e-4) for p in polygons])
        assert rate == pytest.approx(world.turn_rates[match], abs=1e-6)


def test_a_bouncing_obstacle_stops_turns_back_on_the_spot_and_drives_on() -> None:
    motion = UnicycleMotion(1.0, 0.0, 0.0, bounce=True)
    obstacle = Obstacle.moving(disc(0.2), np.array([2.0, 2.0]), motion)
    arena = (-3.0, -3.0, 3.0, 3.0)
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=1)
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (2.5, -2.0), (obstacle,), arena=arena)})
    world = env.world
    assert world is not None
    track = []
    for _ in range(60):
        env.step(STILL)
        track.append((world.time, *world.obstacle_positions()[0], world.angles[0], world.velocities[0, 0]))
    t, x, _, angle, vx = np.array(track).T
    # It drives to the edge (x = 3 at t = 1 s), no more than one substep's travel past it, and stops.
    assert x.max() <= 3.0 + 1.0 * 0.05 + 1e-9
    stopped = np.flatnonzero(vx == 0.0)
    assert stopped.size and t[stopped[0]] == pytest.approx(1.2, abs=0.2 + 1e-9)
    # It turns on the spot at 0.65 rad/s until its heading is reversed exactly, then drives back at 1 m/s.
    spin_time = math.pi / BOUNCE_TURN_RATE
    assert stopped.size * env.dt == pytest.approx(spin_time, abs=env.dt)
    assert angle[-1] == pytest.approx(math.pi, abs=1e-12)
    assert vx[-1] == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("at_end", ["loop", "reverse", "stop"])
def test_waypoint_positions_follow_the_polyline(at_end: str) -> None:
    motion = WaypointMotion(((3.0, 2.0), (5.0, 2.0), (5.0, 4.5), (2.0, 3.0)), 0.9, at_end)  # type: ignore[arg-type]
    obstacle = Obstacle.moving(disc(0.3), np.zeros(2), motion)
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=1)
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (8.0, 0.0), (obstacle,))})
    world = env.world
    assert world is not None
    truth = polyline_truth(motion)
    for _ in range(200):
        env.step(STILL)
        position, _ = truth(world.time)
        assert np.allclose(world.obstacle_positions()[0], position, atol=1e-9), world.time
    if at_end == "stop":
        assert np.allclose(world.obstacle_positions()[0], (2.0, 3.0)) and not world.velocities.any()


@pytest.mark.parametrize(
    ("scenario", "seed"), [("circle_crossing", s) for s in range(6)] + [("crowd", s) for s in range(4)]
)
def test_crowd_agents_never_overlap_and_never_exceed_their_speed(scenario: str, seed: int) -> None:
    env = DynamicObstaclesEnv(scenario=scenario, n_obstacles=10 if scenario == "crowd" else 8)
    env.reset(seed=seed)
    world = env.world
    assert world is not None
    agents = [i for i, o in enumerate(world.obstacles) if isinstance(o.motion, CrowdMotion)]
    speeds = np.array([world.obstacles[i].motion.preferred_speed for i in agents])  # type: ignore[union-attr]
    radius = np.hypot(*world.local_vertices[agents[0]].T).max()
    closest, moved = math.inf, 0.0
    for _ in range(125):
        start = world.obstacle_positions()[agents]
        env.step(STILL)
        if world.collided:
            break
        positions = world.obstacle_positions()[agents]
        moved += float(np.hypot(*(positions - start).T).sum())
        assert np.all(np.hypot(*world.velocities[agents].T) <= speeds * (1 + 1e-5) + 1e-6)
        gaps = np.hypot(*(positions[:, None] - positions[None]).transpose(2, 0, 1))
        closest = min(closest, gaps[np.triu_indices(len(agents), 1)].min())
    assert moved > 5.0, "the crowd stood still"
    # ORCA's guarantee holds at its steps (once per 0.2 s period) up to a few millimetres.
    assert closest >= 2.0 * radius - 0.01


# --- contact against brute-force geometry, for every model ------------------------------------------------------


def robot_path(env: DynamicObstaclesEnv, command: tuple[float, float], steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Return sample times [s] and the robot's exact positions for a constant command (closed form, no chords)."""
    state, robot = env.world.state, env.robot  # type: ignore[union-attr]
    times, points = [], []
    for k in range(steps):
        t_start = k * env.dt
        for segment in robot.track(state[3], state[4], *command, env.dt)[0]:
            t = np.arange(0.0, segment.duration, SAMPLE)
            x, y, *_ = propagate(*state, segment.dv, segment.dw, t)
            times.append(t_start + t)
            points.append(np.stack([x, y], axis=1))
            state = tuple(float(c) for c in propagate(*state, segment.dv, segment.dw, segment.duration))
            t_start += segment.duration
    return np.concatenate(times), np.concatenate(points)


def brute_force_gaps(
    times: np.ndarray, path: np.ndarray, obstacles: list[tuple[np.ndarray, Truth]], radius: float
) -> np.ndarray:
    """Return the robot's true gap to the nearest obstacle at each sample [m]: each polygon placed and turned at
    its true pose."""
    gaps = np.full(len(times), np.inf)
    for shape, truth in obstacles:
        poses = [truth(float(t)) for t in times]
        positions = np.array([position for position, _ in poses])
        c, s = (np.array([f(angle) for _, angle in poses]) for f in (math.cos, math.sin))
        rotations = np.stack([np.stack([c, s], axis=-1), np.stack([-s, c], axis=-1)], axis=-2)  # (T, 2, 2)
        polygons = shape @ rotations + positions[:, None, :]
        gaps = np.minimum(gaps, point_polygon_distance(path, polygons) - radius)
    return gaps


def fast_scene(model: str, seed: int) -> tuple[Scene, list[Truth] | None]:
    """A scene of 3 fast obstacles of one model around the robot (contact likely), and their true motions
    (None for the crowd: its truth is read from the world's held velocities)."""
    rng = np.random.default_rng(seed)
    config = ScenarioConfig()
    obstacles, truths = [], []
    for _ in range(3):
        angle = rng.uniform(0, 2 * math.pi)
        position = rng.uniform(1.5, 4.0) * np.array([math.cos(angle), math.sin(angle)])
        inward = angle + math.pi + rng.uniform(-0.9, 0.9)
        speed = float(rng.uniform(1.5, 3.0))
        shape = random_polygon(rng, config)
        if model == "unicycle":
            motion = UnicycleMotion(speed, inward, float(rng.uniform(-3.0, 3.0)))
            truths.append(arc_truth(position, motion))
        elif model == "waypoints":
            far = position + 4.0 * np.array([math.cos(inward), math.sin(inward)])
            side = position + rng.uniform(-3, 3, 2)
            points = (tuple(position), tuple(far), tuple(side))
            motion = WaypointMotion(points, speed, "loop")  # type: ignore[assignment]
            truths.append(polyline_truth(motion))  # type: ignore[arg-type]
        else:
            goal = rng.uniform(-6.0, 6.0, 2)
            motion = CrowdMotion(((float(goal[0]), float(goal[1])),), speed)  # type: ignore[assignment]
        obstacles.append(Obstacle.moving(shape, position, motion))
    return Scene((0.0, 0.0, 0.0), (6.0, 0.0), tuple(obstacles)), (truths or None)


@pytest.mark.parametrize("model", ["unicycle", "waypoints", "crowd"])
def test_contact_matches_brute_force_geometry_for_every_model(model: str) -> None:
    outcomes = check_contacts(model, range(16))
    assert 3 <= sum(outcomes) <= 14, "the test needs both contacts and clear runs"


@pytest.mark.slow
@pytest.mark.parametrize("model", ["unicycle", "waypoints", "crowd"])
def test_contact_matches_brute_force_geometry_over_200_episodes(model: str) -> None:
    outcomes = check_contacts(model, range(200))
    assert 20 <= sum(outcomes) <= 180


def check_contacts(model: str, seeds: range) -> list[bool]:
    """Assert that the env's contact in each seeded fast scene of ``model`` is brute force's: none missed, none
    false, none late; return whether each episode ended in contact."""
    outcomes = []
    h = 0.05
    for seed in seeds:
        scene, truths = fast_scene(model, seed)
        env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=3, goal_distance=6.0)
        env.reset(seed=0, options={"scene": scene})
        world = env.world
        assert world is not None
        rng = np.random.default_rng(seed)
        action = env.robot.command_to_action(float(rng.uniform(0.2, 0.7)), float(rng.uniform(-1.5, 1.5)))
        command = env.robot.action_to_command(action)
        steps = 20
        times, path = robot_path(env, command, steps)
        held = [world.velocities.copy()]
        contact_time = None
        for _ in range(steps):
            *_, terminated, _, info = env.step(action)
            held.append(world.velocities.copy())
            if info["collision"]:
                contact_time = info["time"]
                break
            if terminated:
                break
        if truths is None:  # the crowd: straight lines at the velocities ORCA gave for each period
            truths = [crowd_truth(o.position, held, env.dt, i) for i, o in enumerate(scene.obstacles)]
        end = contact_time if contact_time is not None else info["time"]
        keep = times <= end + 1e-9
        gaps = brute_force_gaps(
            times[keep],
            path[keep],
            [(o.vertices, t) for o, t in zip(scene.obstacles, truths, strict=True)],
            env.robot.radius,
        )
        t = times[keep]
        touching = t[gaps <= -1e-4]
        if contact_time is None:
            assert touching.size == 0, f"seed {seed}: missed a contact at t = {touching[0]:.4f} s"
        else:
            window = t > contact_time - h - SAMPLE
            assert gaps[window].min() <= 1e-4, f"seed {seed}: a contact that brute force does not see"
            assert touching.size == 0 or touching[0] > contact_time - h - SAMPLE, f"seed {seed}: reported late"
        outcomes.append(contact_time is not None)
    return outcomes


def crowd_truth(p0: np.ndarray, held: list[np.ndarray], dt: float, i: int) -> Truth:
    """A crowd agent's path: each period on a straight line at the velocity it held over that period."""

    def truth(t: float) -> tuple[np.ndarray, float]:
        position = p0.astype(float).copy()
        k = 0
        while t > dt and k < len(held) - 1:
            position += dt * held[k][i]
            t -= dt
            k += 1
        return position + t * held[k][i], 0.0

    return truth


@pytest.mark.parametrize(("corner_y", "touches"), [(0.305, True), (0.315, False)])
def test_a_waypoint_corner_between_chords_is_caught(corner_y: float, touches: bool) -> None:
    """A 2 cm square at 3 m/s on a sharp V whose corner dips 5 mm into the resting robot's disc (or stays 5 mm
    clear): it touches for about 4 ms, less than the contact check's chords (6.25 ms), whose straight cut across
    the V would pass the robot by; the corner is one of the check's instants."""
    square = np.array([[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]])
    motion = WaypointMotion(((-0.1, 0.5), (0.0, corner_y), (0.1, 0.5), (3.0, 3.0)), 3.0, "stop")
    obstacle = Obstacle.moving(square, np.zeros(2), motion)
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=1)
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (8.0, 0.0), (obstacle,))})
    *_, info = env.step(STILL)
    assert info["collision"] == touches
    if touches:
        assert info["time"] == pytest.approx(0.1)  # the corner at 0.073 s, in the second substep


def test_a_waypoint_obstacle_starts_on_its_route_whatever_its_position() -> None:
    """An obstacle built by hand with a position off its route: the simulator (pymunk's near check included)
    starts it on the route's first point, so the robot driving into it touches it."""
    motion = WaypointMotion(((2.0, 0.0), (2.5, 0.0)), 0.1, "stop")
    obstacle = Obstacle(disc(0.3), np.array([20.0, 20.0]), np.zeros(2), motion)
    env = DynamicObstaclesEnv(scenario="crossing", n_obstacles=1)
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (8.0, 0.0), (obstacle,))})
    assert env.world is not None and np.allclose(env.world.obstacle_positions()[0], (2.0, 0.0))
    for _ in range(60):
        *_, terminated, _, info = env.step(np.array([1.0, 0.0], np.float32))
        if terminated:
            break
    assert info["collision"]
