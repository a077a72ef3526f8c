"""DynamicObstaclesEnv: a differential-drive robot driving to a goal among moving and static polygons."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import replace
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import DependencyNotInstalled
from numpy.typing import NDArray

from dovs_gym.crowd import OrcaSettings
from dovs_gym.motion import CrowdMotion
from dovs_gym.observation import Observation, ObstacleObservation
from dovs_gym.robot import DifferentialDriveRobot, is_finite_real, is_real
from dovs_gym.scenarios import (
    DEFAULT_GOAL_DISTANCE,
    MOTIONS,
    SCENARIOS,
    SPEED_LIMIT,
    TURN_RATE_LIMIT,
    ScenarioConfig,
    ScenarioFamily,
    Scene,
    generate_scene,
    require_goal_beyond_start,
    require_goals_beyond_starts,
    start_goal_distance,
)
from dovs_gym.world import World

__all__ = ["DEFAULT_DT", "REWARD_PARTS", "ROBOTS", "SPEED_LIMIT", "DynamicObstaclesEnv"]

_DEFAULT_TURN_RATES = (0.0, 0.52)  # [rad/s]
_MIN_GOAL_DISTANCE = 2.5  # [m] the scenarios place obstacles between 1.5 m and the goal

DEFAULT_DT = 0.2
"""The default control period [s]."""

MAX_OBSTACLE_WIDTH = 1.2
"""The widest obstacle of every scenario [m]."""

ROBOTS: dict[str, DifferentialDriveRobot] = {
    "dovs": DifferentialDriveRobot(),
    "crowdnav": DifferentialDriveRobot(radius=0.3, wheel_base=1.0, wheel_speed_max=1.0, wheel_accel_max=2.0),
}
"""The robot presets by name. ``dovs``: the DOVS group's robot (0.3 m, 0.7 m/s, 3.14 rad/s, 0.3 m/s^2,
1.35 rad/s^2). ``crowdnav``: CrowdNav's robot (radius 0.3 m, v_pref 1 m/s, no acceleration limit) as near as a
differential drive gets: wheels 1 m apart at up to 1 m/s give v_max 1 m/s and w_max 2 rad/s, and fast wheels
(2 m/s^2) give a_v 2 m/s^2 and a_w 4 rad/s^2."""

REWARD_PARTS: dict[str, float] = {"progress": 1.0, "goal": 10.0, "collision": -10.0, "time": -0.1}
"""The reward's named parts and their default weights: progress toward the goal [per m], reaching it [once],
touching an obstacle [once], and time [per s]."""


class DynamicObstaclesEnv(gym.Env[dict[str, Any], NDArray[np.float32]]):
    """
    ## Description

    A differential-drive disc robot drives from rest to a goal among convex polygonal obstacles that move (at
    constant velocity by default; on arcs, along waypoints or as a reactive ORCA crowd: `dovs_gym.motion`) and
    static ones. The world is simulated by pymunk with exact contact detection; the robot tracks its velocity
    command as fast as its wheels' speed and acceleration limits allow, so it drives exactly the clothoids,
    anti-clothoids, arcs and straight lines of the DOVS paper.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: `action[0]` maps to the linear velocity command v in [0, v_max] [m/s],
    `action[1]` to the angular velocity command w in [-w_max, w_max] [rad/s]
    (`env.unwrapped.robot.action_to_command`). A command outside the wheel-speed diamond is scaled down along
    its radius of curvature. A non-finite action or one of the wrong shape raises `ValueError`.

    ## Observation Space

    A `Dict` of float32 arrays, in the robot frame (x forward, y left), N = `max_obstacles`:

    | key | shape | meaning | unit |
    |-----|-------|---------|------|
    | `velocity` | (2,) | the robot's current (v, w) | m/s, rad/s |
    | `goal` | (2,) | the goal's position | m |
    | `obstacles` | (N, 8, 2) | polygon vertices, counter-clockwise; unused slots repeat the last one | m |
    | `obstacle_velocities` | (N, 2) | each obstacle's velocity over the ground, in the robot frame's axes | m/s |
    | `obstacle_mask` | (N,) | 1 for a seen obstacle, 0 for an empty slot (all zeros) | - |
    | `obstacle_turn_rates` | (N,) | only with `observe_turn_rates`: how fast each velocity turns | rad/s |

    Obstacles are sorted nearest first; those farther than `sensor_range` are not seen. Static obstacles have
    zero velocity. Velocities are the instantaneous ground velocities (a crowd agent's is the one it holds over
    the coming period; a bouncing obstacle turning on the spot has zero velocity and a turn rate of 0.65 rad/s
    in its arc's sense).

    ## Rewards

    The sum of named parts, each weighted by `reward_weights` and reported in `info["rewards"]`: `progress`
    (the decrease of the distance to the goal, weight 1 per m), `goal` (+10 on reaching it), `collision`
    (-10 on contact) and `time` (-0.1 per s).

    ## Starting State

    The robot at rest; in the line families at the origin, facing the goal `goal_distance` ahead. Obstacles are
    drawn by the family from the env's generator (`dovs_gym.scenarios`): none touching the robot, none covering
    the goal, none overlapping, none reaching the resting robot within 2 s. A scene file plays exactly what it
    says (`dovs_gym.scenes`).

    ## Episode End

    Terminates when the robot's centre comes within `goal_radius` of the goal (`info["is_success"]`) or its disc
    touches an obstacle (`info["collision"]`). Truncated by the env itself at the time limit: `time_limit` if
    given, else the scene file's, else the family's (50 s for the line families, about 4x the free-space time of
    8 m: 250 steps of the default dt, and as many times more as a longer `goal_distance` is; 60 s for `arcs`, 25 s
    for `circle_crossing`), whatever dt is. The id is
    registered without a `TimeLimit` wrapper, so that a scene's own limit holds; `max_episode_steps` passed to
    `gym.make` adds one, and the earlier of the two ends the episode. `env.unwrapped.max_episode_steps` is the
    current episode's limit in steps.

    ## Arguments

    - `scenario`: a registered family (`crossing`, `head_on`, `overtaking`, `random`, `static`, `mixed`,
      `paper_1`, `paper_2`, `arcs`, `circle_crossing`, `crowd`, or one added with `dovs_gym.scenarios.register`),
      the path of a YAML or JSON scene file, or a mapping of the same content (one scene, or `scenes: [...]`,
      of which `reset(seed=s)` plays scene `s mod len`; without a seed, the next one).
    - `n_obstacles`: moving obstacles (default: the family's, 6 for `crossing`).
    - `n_static`: static obstacles (default: the family's, 8 for `static`, 4 for `mixed`, 3 for `crowd`, else 0).
    - `obstacle_speed`: (lo, hi) range the moving obstacles' speeds are drawn from [m/s], 0 <= lo <= hi <= 5
      (default: the family's, 0.14-0.84 for the line families, 0.2-1.2 for `arcs`, 1 for `circle_crossing`, 0.5-1.2
      for `crowd`).
    - `obstacle_motion`: `"linear"`, `"unicycle"` or `"crowd"` (default: the family's own; `linear` for the
      line families, which take all three).
    - `turn_rate`: (lo, hi) range of a unicycle obstacle's turn rate magnitude [rad/s], its sign random
      (default (0, 0.52)); only with unicycle motion.
    - `robot_visible`: whether crowd agents avoid the robot (default: the scene file's, else False, as CrowdNav
      tests); True is refused where there are no crowd agents.
    - `observe_turn_rates`: add the `obstacle_turn_rates` key to the observation (default False).
    - `time_limit`: [s], overriding the family's or scene's.
    - `goal_distance`: start-goal distance [m] of the line families, `static`, `mixed` and `crowd` (default 8 m;
      refused by `arcs`, `circle_crossing`, the paper's scenes and scene files, which place their own goals).
    - `dt`: control period [s]; `substeps`: physics substeps per period.
    - `goal_radius`: [m]; `sensor_range`: [m]; `max_obstacles`: N, the obstacle slots (default: all obstacles).
    - `robot`: `"dovs"` (the DOVS group's robot, the default), `"crowdnav"` (CrowdNav's robot as a differential
      drive: `ROBOTS`), or a `DifferentialDriveRobot`.
    - `reward_weights`: weights of the reward's parts, overriding the defaults by name.
    - `render_mode`: `None`, `"human"` or `"rgb_array"`.

    `info` holds `robot_pose` (x, y, theta, world frame), `is_success`, `collision`, `time` [s], `clearance`
    (the robot's smallest gap to an obstacle [m]) and `rewards`.

    ## Version History

    - v0: the first version. Since then, with default arguments every family's episodes are bit-identical: the
      motion models, scene files, `arcs`, `circle_crossing` and `crowd` were added, and the time limit moved
      from the `TimeLimit` wrapper into the env (250 steps at the default dt either way).
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 5}  # noqa: RUF012 (Gymnasium)

    def __init__(
        self,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "crossing",
        n_obstacles: int | None = None,
        n_static: int | None = None,
        obstacle_speed: tuple[float, float] | None = None,
        goal_distance: float | None = None,
        dt: float = DEFAULT_DT,
        substeps: int = 4,
        goal_radius: float = 0.3,
        sensor_range: float = 20.0,
        max_obstacles: int | None = None,
        robot: str | DifferentialDriveRobot | None = None,
        reward_weights: Mapping[str, float] | None = None,
        render_mode: str | None = None,
        obstacle_motion: str | None = None,
        turn_rate: tuple[float, float] | None = None,
        robot_visible: bool | None = None,
        observe_turn_rates: bool = False,
        time_limit: float | None = None,
    ) -> None:
        self.robot = _robot(robot)
        self.dt = _positive("dt", dt)
        self.substeps = _count("substeps", substeps, 4, minimum=1)
        self.goal_radius = _positive("goal_radius", goal_radius)
        self.reward_weights = _reward_weights(reward_weights)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        if robot_visible is not None and not isinstance(robot_visible, bool):
            raise TypeError(f"robot_visible must be a bool, got {robot_visible!r}")
        self.robot_visible = robot_visible
        if not isinstance(observe_turn_rates, bool):
            raise TypeError(f"observe_turn_rates must be a bool, got {observe_turn_rates!r}")

        self.suite: tuple[Scene, ...] = ()
        """The scenes of a scene file or mapping, played in turn (empty for a family)."""
        if isinstance(scenario, str) and scenario in SCENARIOS:
            family = SCENARIOS[scenario]
            self.scenario = scenario
            self.config = self._family_config(
                family, n_obstacles, n_static, obstacle_speed, goal_distance, obstacle_motion, turn_rate, time_limit
            )
            n_total = self.config.n_moving + self.config.n_static
            widest, crowd = MAX_OBSTACLE_WIDTH, self.config.motion == "crowd"
            if family.takes_goal_distance:
                require_goal_beyond_start(self.config.goal_distance, self.goal_radius)
        else:
            self.suite = self._load_suite(scenario, locals())
            self.scenario = str(scenario) if not isinstance(scenario, Mapping) else "<mapping>"
            self.config = ScenarioConfig(robot_radius=self.robot.radius, robot_speed=self.robot.v_max)
            n_total = max(len(scene.obstacles) for scene in self.suite)
            require_goals_beyond_starts(self.suite, self.goal_radius, self.scenario)
            widest = max([MAX_OBSTACLE_WIDTH, *(_width(o.vertices) for sc in self.suite for o in sc.obstacles)])
            crowd = any(isinstance(o.model, CrowdMotion) for sc in self.suite for o in sc.obstacles)
        if robot_visible and not crowd:  # False, the contract's default, asks nothing of any scenario
            raise ValueError("robot_visible applies to crowd agents (obstacle_motion='crowd'): this scenario has none")
        if crowd:
            _require_crowd_extra()
        self.time_limit = None if time_limit is None else _positive("time_limit", time_limit)
        n_slots = n_total if max_obstacles is None else _count("max_obstacles", max_obstacles, n_total, minimum=1)
        self.observer = ObstacleObservation(
            robot=self.robot,
            n_slots=max(n_slots, 1),
            sensor_range=_positive("sensor_range", sensor_range),
            max_obstacle_width=widest,
            max_obstacle_speed=SPEED_LIMIT,
            turn_rates=observe_turn_rates,
        )
        self.observation_space = self.observer.space()
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.world: World | None = None
        self._distance = 0.0
        self._steps = 0
        self._max_steps = 0
        self._next_scene = 0
        self._path: list[tuple[float, float]] = []
        self._renderer: Any = None

    def _family_config(
        self,
        family: ScenarioFamily,
        n_obstacles: int | None,
        n_static: int | None,
        obstacle_speed: tuple[float, float] | None,
        goal_distance: float | None,
        obstacle_motion: str | None,
        turn_rate: tuple[float, float] | None,
        time_limit: float | None,
    ) -> ScenarioConfig:
        """Return the validated `ScenarioConfig` of a registered family and the env's arguments."""
        name = family.name
        n_moving = _count("n_obstacles", n_obstacles, family.n_moving)
        n_fixed = _count("n_static", n_static, family.n_static)
        if family.fixed and (n_moving, n_fixed) != (family.n_moving, family.n_static):
            raise ValueError(
                f"scenario {name!r} is a fixed scene of {family.n_moving} moving and {family.n_static} static "
                f"obstacles; got n_obstacles={n_obstacles}, n_static={n_static}"
            )
        if n_fixed and not family.takes_static:
            raise ValueError(f"scenario {name!r} has no static obstacles; got n_static={n_static}")
        speed_range = family.speed_range if obstacle_speed is None else _speed_range(obstacle_speed)
        if family.fixed and speed_range != family.speed_range:
            raise ValueError(f"scenario {name!r} is a fixed scene: its obstacles' speeds cannot be changed")
        motion = family.motions[0] if obstacle_motion is None else obstacle_motion
        if motion not in MOTIONS:
            raise ValueError(f"obstacle_motion must be one of {', '.join(MOTIONS)}, got {obstacle_motion!r}")
        if motion not in family.motions:
            raise ValueError(f"scenario {name!r} takes obstacle_motion {' or '.join(family.motions)}, got {motion!r}")
        if turn_rate is not None and motion != "unicycle":
            raise ValueError(f"turn_rate applies to obstacle_motion='unicycle', not {motion!r}")
        if goal_distance is not None and not family.takes_goal_distance:
            raise ValueError(f"scenario {name!r} places its own goal; goal_distance applies to the other families")
        distance = DEFAULT_GOAL_DISTANCE if goal_distance is None else _goal_distance(goal_distance)
        # The default limit is for the default distance: a farther goal gets as much more time (a nearer one keeps it).
        stretch = max(1.0, distance / DEFAULT_GOAL_DISTANCE)
        return ScenarioConfig(
            n_moving=n_moving,
            n_static=n_fixed,
            speed_range=speed_range,
            goal_distance=distance,
            robot_radius=self.robot.radius,
            robot_speed=self.robot.v_max,
            robot_accel=self.robot.a_v,
            motion=motion,
            turn_rate_range=_DEFAULT_TURN_RATES if turn_rate is None else _turn_rate_range(turn_rate),
            time_limit=family.time_limit * stretch if time_limit is None else _positive("time_limit", time_limit),
        )

    def _load_suite(self, scenario: object, arguments: dict[str, Any]) -> tuple[Scene, ...]:
        """Return the scenes of a scene file or mapping, refusing the arguments that only families take."""
        if isinstance(scenario, str) and not scenario.lower().endswith((".yml", ".yaml", ".json")):
            known = ", ".join(SCENARIOS)
            raise ValueError(
                f"unknown scenario {scenario!r}; known scenarios: {known} (or a .yml, .yaml or .json scene file)"
            )
        if not isinstance(scenario, str | os.PathLike | Mapping):
            raise TypeError(f"scenario must be a name, a scene file's path or a mapping, got {scenario!r}")
        family_only = ("n_obstacles", "n_static", "obstacle_speed", "obstacle_motion", "turn_rate", "goal_distance")
        given = [name for name in family_only if arguments[name] is not None]
        if given:
            raise ValueError(f"{', '.join(given)} apply to scenario families, not to a scene file or mapping")
        from dovs_gym.scenes import load_scenes

        return load_scenes(scenario, robot_radius=self.robot.radius)

    @property
    def max_episode_steps(self) -> int:
        """The steps after which the current episode is truncated (its time limit over dt)."""
        return self._max_steps

    # --- the Gymnasium API ------------------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start a new episode drawn from the env's generator; ``options["scene"]`` may give the scene itself."""
        super().reset(seed=seed)
        scene = (options or {}).get("scene")
        if scene is None:
            scene = self._draw_scene(seed)
        elif not isinstance(scene, Scene):
            raise TypeError(f"options['scene'] must be a dovs_gym.scenarios.Scene, got {type(scene).__name__}")
        else:
            scene = self._checked_scene(scene)
        require_goal_beyond_start(start_goal_distance(scene), self.goal_radius)
        if self.robot_visible is not None:
            scene = replace(scene, crowd=replace(scene.crowd or OrcaSettings(), robot_visible=self.robot_visible))
        self.world = World(scene, self.robot, self.dt, self.substeps, self.goal_radius)
        self._steps = 0
        time_limit = self.time_limit or scene.time_limit or self.config.time_limit
        self._max_steps = max(1, math.ceil(time_limit / self.dt - 1e-9))
        self._distance = self._goal_distance()
        self._path = [scene.start[:2]] if self.render_mode is not None else []
        observation, clearance = self.observer.observe(self.world)
        info = self._info(clearance, dict.fromkeys(self.reward_weights, 0.0))
        if self.render_mode == "human":
            self.render()
        return observation, info

    def step(self, action: NDArray[np.float32]) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply one velocity command for one control period."""
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        command = self._check_action(action)
        events = self.world.step(*self.robot.action_to_command(command))
        distance = self._goal_distance()
        parts = {
            "progress": self._distance - distance,
            "goal": float(events.reached_goal),
            "collision": float(events.collision),
            "time": events.elapsed,
        }
        self._distance = distance
        rewards = {name: self.reward_weights[name] * value for name, value in parts.items()}
        if self.render_mode is not None:
            self._path.append(self.world.state[:2])
        observation, clearance = self.observer.observe(self.world)
        terminated = events.collision or events.reached_goal
        self._steps += 1
        truncated = not terminated and self._steps >= self._max_steps
        if self.render_mode == "human":
            self.render()
        return (
            observation,
            float(sum(rewards.values())),
            bool(terminated),
            truncated,
            self._info(clearance, rewards),
        )

    def render(self) -> NDArray[np.uint8] | None:
        """Draw the world: an (H, W, 3) uint8 frame for ``"rgb_array"``, a window for ``"human"``."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render mode: make the env with render_mode='rgb_array' or 'human'"
            )
            return None
        from dovs_gym.rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.render_mode, fps=self.metadata["render_fps"])
        return self._renderer.render(self.frame())

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        """Return the env's state to pickle (or copy) without its renderer, which holds pygame's surfaces and window:
        the copy draws afresh on its first ``render()``."""
        return {**self.__dict__, "_renderer": None}

    # --- helpers ----------------------------------------------------------------------------------------------

    def _draw_scene(self, seed: int | None) -> Scene:
        """Return the next episode's scene: drawn from the family, or the suite's scene ``seed mod len`` (the
        one after the last played when no seed is given)."""
        if not self.suite:
            return generate_scene(self.scenario, self.np_random, self.config)
        index = (seed if seed is not None else self._next_scene) % len(self.suite)
        self._next_scene = index + 1
        return self.suite[index]

    def frame(self) -> Any:
        """Return the `dovs_gym.rendering.Frame` of the world now (what a picture of it shows)."""
        from dovs_gym.rendering import Frame

        world = self._require_world()
        polygons = world.obstacle_polygons()
        vertex_counts = [len(o.vertices) for o in world.obstacles]
        return Frame(
            time=world.time,
            robot_pose=world.state[:3],
            robot_radius=self.robot.radius,
            goal=world.scene.goal,
            goal_radius=self.goal_radius,
            obstacles=[polygon[:k] for polygon, k in zip(polygons, vertex_counts, strict=True)],
            obstacle_velocities=world.velocities.copy(),
            path=np.array(self._path).reshape(-1, 2),
            bounds=_view_bounds(world.scene),
            collision=world.collided,
            obstacle_turn_rates=world.turn_rates.copy(),
            obstacle_goals=world.obstacle_goals(),
            arena=world.scene.arena,
            static=np.arange(len(world.obstacles)) >= world.n_moving,
        )

    def _checked_scene(self, scene: Scene) -> Scene:
        """Return a hand-made scene (``reset``'s ``options["scene"]``) checked and made as a scene file is: speeds
        within the observation's bounds, no obstacle at the robot's start, convex polygons of at most 8 vertices
        (counter-clockwise), and so on; and no obstacle wider than this env's observation space bounds."""
        from dovs_gym.scenes import load_scenes, scene_to_mapping

        try:
            (checked,) = load_scenes(scene_to_mapping(scene), robot_radius=self.robot.radius)
        except ValueError as error:
            raise ValueError(f"options['scene']: {str(error).removeprefix('<mapping>: ')}") from None
        widest = self.observer.max_obstacle_width
        for k, obstacle in enumerate(checked.obstacles):
            if _width(obstacle.vertices) > widest:
                raise ValueError(
                    f"options['scene']: obstacle {k} is {_width(obstacle.vertices):.2f} m wide, wider than the "
                    f"{widest:g} m that this env's observation space bounds (make the env of a scene file of it)"
                )
        return checked

    def _require_world(self) -> World:
        if self.world is None:
            raise RuntimeError("call reset() first")
        return self.world

    def _check_action(self, action: Any) -> NDArray[np.float64]:
        try:
            command = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as error:
            raise ValueError(f"action must be an array of 2 numbers in [-1, 1], got {action!r}") from error
        if command.shape != (2,):
            raise ValueError(f"action must have shape (2,), got shape {command.shape}")
        if not (math.isfinite(command[0]) and math.isfinite(command[1])):
            raise ValueError(f"action must be finite, got {command.tolist()}")
        return command

    def _goal_distance(self) -> float:
        world = self._require_world()
        x, y = world.state[:2]
        return math.hypot(world.scene.goal[0] - x, world.scene.goal[1] - y)

    def _info(self, clearance: float, rewards: dict[str, float]) -> dict[str, Any]:
        world = self._require_world()
        return {
            "robot_pose": np.array(world.state[:3]),
            "is_success": world.reached_goal,
            "collision": world.collided,
            "time": world.time,
            "clearance": clearance,
            "rewards": rewards,
        }


# --- argument validation ------------------------------------------------------------------------------------


def _count(name: str, value: int | None, default: int, minimum: int = 0) -> int:
    """Return a validated integer argument (``default`` for None)."""
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return int(value)


def _positive(name: str, value: float) -> float:
    """Return a validated finite positive number."""
    if not is_real(value):
        raise TypeError(f"{name} must be a finite number > 0, got {value!r}")
    if not (is_finite_real(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return float(value)


def _goal_distance(value: float) -> float:
    """Return a validated start-goal distance [m]."""
    distance = _positive("goal_distance", value)
    if distance < _MIN_GOAL_DISTANCE:
        raise ValueError(f"goal_distance must be at least {_MIN_GOAL_DISTANCE} m, got {distance}")
    return distance


def _range(name: str, value: tuple[float, float], limit: float, unit: str, what: str) -> tuple[float, float]:
    """Return a validated range (lo, hi) with 0 <= lo <= hi <= ``limit`` [``unit``] of argument ``name``."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{name} must be a pair (lo, hi) of {what} in {unit}, got {value!r}") from error
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi <= limit):
        raise ValueError(f"{name} must satisfy 0 <= lo <= hi <= {limit} {unit}, got ({lo}, {hi})")
    return lo, hi


def _speed_range(value: tuple[float, float]) -> tuple[float, float]:
    """Return a validated (lo, hi) obstacle speed range [m/s]."""
    return _range("obstacle_speed", value, SPEED_LIMIT, "m/s", "speeds")


def _turn_rate_range(value: tuple[float, float]) -> tuple[float, float]:
    """Return a validated (lo, hi) range of turn rate magnitudes [rad/s]."""
    return _range("turn_rate", value, TURN_RATE_LIMIT, "rad/s", "turn rates")


def _reward_weights(weights: Mapping[str, float] | None) -> dict[str, float]:
    """Return the default reward weights overridden by ``weights``."""
    merged = dict(REWARD_PARTS)
    for name, weight in (weights or {}).items():
        if name not in REWARD_PARTS:
            raise ValueError(f"unknown reward part {name!r}; the parts are {', '.join(REWARD_PARTS)}")
        if not is_finite_real(weight):
            raise ValueError(f"reward weight {name!r} must be a finite number, got {weight!r}")
        merged[name] = float(weight)
    return merged


def _robot(robot: str | DifferentialDriveRobot | None) -> DifferentialDriveRobot:
    """Return the robot of a preset's name, a robot object, or the default (``"dovs"``)."""
    if robot is None:
        return ROBOTS["dovs"]
    if isinstance(robot, str):
        if robot not in ROBOTS:
            raise ValueError(f"unknown robot {robot!r}; the presets are {', '.join(ROBOTS)}, or pass a robot object")
        return ROBOTS[robot]
    if not isinstance(robot, DifferentialDriveRobot):
        raise TypeError(f"robot must be a preset's name or a DifferentialDriveRobot, got {type(robot).__name__}")
    return robot


def _width(vertices: NDArray[np.float64]) -> float:
    """Return a polygon's diameter, its largest vertex-to-vertex distance [m]."""
    return float(np.hypot(*(vertices[:, None, :] - vertices[None, :, :]).transpose(2, 0, 1)).max())


def _view_bounds(scene: Scene) -> tuple[float, float, float, float]:
    """Return the (x_min, x_max, y_min, y_max) [m] a picture of the scene shows: its arena with the room's 0.5 m
    beyond, or the box around the start-goal line with 1.5 m beyond its ends and half its length plus 1 m to
    either side, whichever way the line runs."""
    if scene.arena is not None:
        x_min, y_min, x_max, y_max = scene.arena
        return x_min - 0.5, x_max + 0.5, y_min - 0.5, y_max + 0.5
    start, goal = np.array(scene.start[:2]), np.array(scene.goal)
    distance = math.dist(start, goal)
    along = (goal - start) / distance if distance > 0.0 else np.array([1.0, 0.0])
    across = np.array([-along[1], along[0]]) * (0.5 * distance + 1.0)
    ends = (start - 1.5 * along, goal + 1.5 * along)
    corners = np.array([end + side * across for end in ends for side in (-1.0, 1.0)])
    (x_min, y_min), (x_max, y_max) = corners.min(axis=0), corners.max(axis=0)
    return float(x_min), float(x_max), float(y_min), float(y_max)


def _require_crowd_extra() -> None:
    """Raise a one-line error that names the extra when RVO2's bindings are missing."""
    from dovs_gym.crowd import require_pyrvo

    try:
        require_pyrvo()
    except ImportError as error:
        raise DependencyNotInstalled(str(error)) from None
