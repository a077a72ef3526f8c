"""Contact in the pymunk world against an independent exact geometric check, with fast obstacles."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.geometry import pad_polygons, point_polygon_distance
from dovs_gym.kinematics import propagate
from dovs_gym.scenarios import MAX_VERTICES, Obstacle, Scene, generate_scene

SAMPLE = 5e-4  # [s] the reference's time resolution


def reference_gaps(env: DynamicObstaclesEnv, command: tuple[float, float], steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Return sample times [s] and the robot's true gap to the nearest obstacle [m] there, for a constant
    command from the start: the robot's exact closed-form path (`propagate` along the tracked stretches) against
    the polygons' straight lines p0 + u t, sampled every 0.5 ms (no pymunk, no quadrature, no chords)."""
    world = env.world
    assert world is not None
    robot = env.robot
    state = world.state
    times, xs, ys = [], [], []
    for k in range(steps):
        segments, _ = robot.track(state[3], state[4], *command, env.dt)
        t_start = k * env.dt
        for segment in segments:
            t = np.arange(0.0, segment.duration, SAMPLE)
            x, y, *_ = propagate(*state, segment.dv, segment.dw, t)
            times.append(t_start + t)
            xs.append(x)
            ys.append(y)
            state = tuple(float(c) for c in propagate(*state, segment.dv, segment.dw, segment.duration))
            t_start += segment.duration
    t = np.concatenate(times)
    robot_xy = np.stack([np.concatenate(xs), np.concatenate(ys)], axis=1)
    scene = world.scene
    local = pad_polygons([o.vertices for o in scene.obstacles], MAX_VERTICES)
    p0 = np.array([o.position for o in scene.obstacles])
    u = np.array([o.velocity for o in scene.obstacles])
    centres = p0[None] + t[:, None, None] * u[None]  # (T, N, 2)
    gaps = point_polygon_distance(robot_xy[:, None, :] - centres, local[None]).min(axis=1) - robot.radius
    return t, gaps


def fast_env(seed: int) -> DynamicObstaclesEnv:
    """An env whose scene has 10 movers at 2-3 m/s anywhere, allowed to hit the robot right from the start."""
    env = DynamicObstaclesEnv(scenario="random", n_obstacles=10, obstacle_speed=(2.0, 3.0), goal_distance=6.0)
    config = replace(env.config, start_grace=0.0)
    env.reset(seed=seed, options={"scene": generate_scene("random", np.random.default_rng(seed), config)})
    return env


@pytest.mark.parametrize("seed", range(40))
def test_contact_matches_exact_geometry_with_fast_obstacles(seed: int) -> None:
    env = fast_env(seed)
    rng = np.random.default_rng(seed)
    command = (float(rng.uniform(0.2, 0.7)), float(rng.uniform(-1.5, 1.5)))
    action = env.robot.command_to_action(*command)
    command = env.robot.action_to_command(action)
    steps = 40
    t, gaps = reference_gaps(env, command, steps)
    h = env.dt / env.substeps
    contact_time = None
    for _ in range(steps):
        _, _, terminated, _, info = env.step(action)
        if info["collision"]:
            contact_time = info["time"]
            break
        if terminated:  # reached the goal
            t, gaps = t[t <= info["time"]], gaps[t <= info["time"]]
            break
    touching = t[gaps <= -1e-4]  # clear contact in the reference
    if contact_time is None:
        assert touching.size == 0, f"missed a contact at t = {touching[0]:.4f} s (gap {gaps.min():.2e} m)"
    else:
        # Ends in the substep of the first contact: some true contact within it, none clearly before.
        window = (t > contact_time - h - SAMPLE) & (t <= contact_time + 1e-9)
        assert gaps[window].min() <= 1e-4, "reported a contact that the exact check does not see"
        assert touching.size == 0 or touching[0] > contact_time - h - SAMPLE, "reported the contact late"


def test_fast_obstacles_do_collide_in_this_test() -> None:
    """The test above is not vacuous: most of its episodes end in contact, some do not."""
    outcomes = []
    for seed in range(40):
        env = fast_env(seed)
        rng = np.random.default_rng(seed)
        action = env.robot.command_to_action(float(rng.uniform(0.2, 0.7)), float(rng.uniform(-1.5, 1.5)))
        for _ in range(40):
            *_, terminated, _, info = env.step(action)
            if terminated:
                break
        outcomes.append(info["collision"])
    assert 5 <= sum(outcomes) <= 35


def test_a_graze_between_substeps_is_caught() -> None:
    """A thin obstacle crossing at 3 m/s touches the robot only between two substeps' sample instants."""
    # A 4 cm wide plate 1 m long passes over the resting robot at 3 m/s, its lower edge 2 mm inside the robot's
    # disc: they overlap for 36 ms, while the plate's centre is within 5.5 cm of x = 0. At the substep instants
    # (every 50 ms, 15 cm of travel) the centre is at x = -7.5 cm and +7.5 cm: both clear.
    plate = np.array([[-0.02, -0.5], [0.02, -0.5], [0.02, 0.5], [-0.02, 0.5]])
    depth = 0.002
    obstacle = Obstacle(plate, np.array([-0.975, 0.3 - depth + 0.5]), np.array([3.0, 0.0]))
    scene = Scene((0.0, 0.0, 0.0), (8.0, 0.0), (obstacle,))
    env = DynamicObstaclesEnv(n_obstacles=1)
    env.reset(seed=0, options={"scene": scene})
    for _ in range(5):
        *_, terminated, _, info = env.step(env.robot.command_to_action(0.0, 0.0))
        if terminated:
            break
    assert info["collision"] and info["time"] == pytest.approx(0.35)

    # The same plate 2 mm higher (its edge 2 mm clear of the disc) is no contact.
    clear = Obstacle(plate, np.array([-0.975, 0.3 + depth + 0.5]), np.array([3.0, 0.0]))
    env.reset(seed=0, options={"scene": Scene((0.0, 0.0, 0.0), (8.0, 0.0), (clear,))})
    for _ in range(5):
        *_, terminated, _, info = env.step(env.robot.command_to_action(0.0, 0.0))
    assert not info["collision"] and not terminated


def _spinning_bar(gap: float) -> dict[str, object]:
    """A 3 m bar turning on the spot at 10 rad/s, its tip's circle ``gap`` [m] clear of the resting robot."""
    bar = [[-1.5, -0.1], [1.5, -0.1], [1.5, 0.1], [-1.5, 0.1]]
    centre = 0.3 + gap + float(np.hypot(1.5, 0.1))
    motion = {"type": "unicycle", "speed": 0.0, "heading": 0.0, "turn_rate": 10.0}
    return {
        "goal": [-5.0, 0.0],
        "obstacles": [{"shape": {"polygon": bar}, "position": [0.0, centre], "motion": motion}],
    }


@pytest.mark.parametrize(("dt", "substeps"), [(0.2, 4), (1.0, 1)])
def test_long_substeps_among_fast_turns_find_contact_exactly(dt: float, substeps: int) -> None:
    # In the turning bar's frame the resting robot's path is an arc: chords cut finer keep it to its arc (with 8
    # chords per substep of 1 s, each spanned 1.25 rad and cut 16 cm inside it: a contact that never happened).
    outcomes = []
    for gap in (0.01, -0.01):
        env = DynamicObstaclesEnv(scenario=_spinning_bar(gap), dt=dt, substeps=substeps)
        env.reset(seed=0)
        for _ in range(round(3.0 / dt)):
            _, _, terminated, _, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))  # stands still
            if terminated:
                break
        outcomes.append(info["collision"])
    assert outcomes == [False, True]


def test_a_long_substep_does_not_drive_through_the_goal() -> None:
    # Substeps of 1 s at up to 0.7 m/s end 0.7 m apart: the goal's 5 cm circle lies between two ends, reached on
    # the way, not only at a substep's end.
    env = DynamicObstaclesEnv(scenario={"goal": [3.0, 0.0], "obstacles": []}, dt=1.0, substeps=1, goal_radius=0.05)
    env.reset(seed=0)
    for _ in range(10):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if terminated:
            break
    assert info["is_success"]
