"""The DOVS safety shield: any policy's commands, kept out of the velocities that the DOVS calls colliding.

Every decision, from the observation alone, the shield

1. turns the wrapped policy's action into its command (v, w) and finds the velocity that the robot reaches in one
   period tracking it (each wheel at its acceleration limit: `DifferentialDriveRobot.track`);
2. asks the DOVS of the observation (its queries: `compute_collision_model`), over the shield's horizon, each
   obstacle on the arc the DOVS planner predicts (the observed turn rates, else the tracked ones), whether holding
   that velocity meets an obstacle, static ones included;
3. passes the action through, bit for bit, where it is free; otherwise replaces it by the free velocity of the
   dynamic window nearest the command in the (v / v_max, w / w_max) plane, and where no velocity of the window is
   free, by the one that meets an obstacle latest.

This is action replacement, the kind of shield that Krasowski et al. (TMLR 2023) found to perform best. The dynamic
window here is the differential drive's own: the velocities each wheel reaches within one period at its
acceleration limit (a square of wheel speeds, a diamond inside the (v, w) box of `window_bounds`), so that every
velocity the shield commands is the velocity the robot drives one period later, and the one it checked.

`DOVSShield` wraps a policy (a planner, a trained agent: the stable-baselines3 ``predict`` signature) and
`ShieldWrapper` an env (for training: the agent's actions are shielded inside the env, which reports
``info["shield"]`` and, with a penalty, a ``shield`` reward part). Both hold a `ShieldCheck` (`make_shield`): a
`Shield`, which does the work above on one observation and action at a time, with its memory (the obstacle tracks)
passed in and out, or with ``check="plan"`` a `planners.plan_shield.PlanShield`, whose check is the DOVS planner's
(model predictive shielding).
"""

from __future__ import annotations

import importlib
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from dovs_gym.env import DEFAULT_DT, ROBOTS
from dovs_gym.robot import DifferentialDriveRobot
from planners.base import Observation, batch_size, check_count, check_number, checked, episode_starts, unbatched
from planners.dovs.model import CollisionModel, compute_collision_model
from planners.tracking import LastPeriod, ObstacleTracker, tracked
from planners.velocity_space import STOPPING_MARGIN, stopping_horizon

__all__ = [
    "DOVSShield",
    "Intervention",
    "Shield",
    "ShieldCheck",
    "ShieldMemory",
    "ShieldWrapper",
    "make_shield",
    "shield_module",
]

SHIELD_MODULES = {"velocity": __name__, "plan": "planners.plan_shield"}
"""The module of each kind of shield (`make_shield`'s ``check``)."""

FloatArray = NDArray[np.float64]

_ROUNDING = 1e-6  # [-] an observed velocity's wheel speed may exceed the limit by this (float32), and be as it is


@dataclass(frozen=True)
class Intervention:
    """What the shield did to one action.

    Attributes:
        intervened: whether it replaced the policy's action.
        distance: how far it moved the command, in the (v / v_max, w / w_max) plane [-] (0 where it did not).
        free: whether the velocity it lets the robot reach keeps clear over the horizon (False: none of the window
            did, and it took the one that collides latest); for the planner's check (`planners.plan_shield`),
            whether the command sent has a plan that keeps clear.
        time_to_collision: when holding that velocity first meets an obstacle [s] (inf: not within the horizon;
            NaN for the planner's check, which holds no velocity).
        command: the policy's command (v [m/s], w [rad/s]).
        shielded: the command sent on (v [m/s], w [rad/s]).
    """

    intervened: bool
    distance: float
    free: bool
    time_to_collision: float
    command: tuple[float, float]
    shielded: tuple[float, float]

    def info(self) -> dict[str, Any]:
        """Return the intervention as plain Python values, for ``info["shield"]``."""
        return {
            "intervened": self.intervened,
            "distance": self.distance,
            "free": self.free,
            "time_to_collision": self.time_to_collision,
            "command": self.command,
            "shielded": self.shielded,
        }


@dataclass(frozen=True)
class ShieldMemory:
    """What the shield carries from one period to the next, for one env.

    Attributes:
        tracker: the obstacles' tracks (`planners.tracking.ObstacleTracker`).
        last: the robot's velocity at the last observation and the command it ran, for the ego-motion; None at the
            episode's start.
    """

    tracker: ObstacleTracker
    last: LastPeriod | None = None


class Shield:
    """The DOVS shield's work on one observation and action (see the module's docstring).

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        horizon: how long a velocity must keep clear, held, to be free [s]; None: the robot's stopping time from
            full speed plus ``margin`` (2.83 s for the default robot, 1.0 s for CrowdNav's).
        margin: what the default horizon adds to the stopping time [s].
        wheel_steps: the window's grid points per wheel speed [-] (``wheel_steps ** 2`` candidates, fewer where
            they leave the admissible set, and the current velocity).
        track_obstacles: where the observation has no ``"obstacle_turn_rates"``, estimate them (the DOVS planner's
            tracker) and predict each obstacle on its arc; else on its line.
    """

    def __init__(
        self,
        robot: DifferentialDriveRobot,
        dt: float,
        horizon: float | None = None,
        margin: float = STOPPING_MARGIN,
        wheel_steps: int = 9,
        track_obstacles: bool = True,
    ) -> None:
        self.robot = robot
        self.dt = check_number("Shield", "dt", dt, minimum=0.0)
        margin = check_number("Shield", "margin", margin, minimum=0.0, inclusive=True)
        default = stopping_horizon(robot, margin)
        self.horizon = check_number("Shield", "horizon", default if horizon is None else horizon, minimum=0.0)
        check_count("Shield", "wheel_steps", wheel_steps, minimum=2)
        self.wheel_steps = wheel_steps
        self.track_obstacles = track_obstacles

    def settings(self) -> dict[str, Any]:
        """Return the shield's settings, for the records of an evaluation."""
        return {
            "kind": "dovs",
            "horizon": self.horizon,
            "wheel_steps": self.wheel_steps,
            "track_obstacles": self.track_obstacles,
        }

    def new_memory(self) -> ShieldMemory:
        """Return the memory of an episode's start."""
        return ShieldMemory(ObstacleTracker(self.dt))

    def filter(
        self, observation: Observation, action: NDArray[Any], memory: ShieldMemory | None = None
    ) -> tuple[NDArray[np.float32], Intervention, ShieldMemory]:
        """Return the action to send for one observation and the policy's ``action``, what the shield did, and the
        memory for the next period (``memory`` is not changed; None: an episode's start).

        The action is returned unchanged (the same values, as float32) where the velocity it reaches is free.

        Raises:
            ValueError: a malformed observation or action, or one with a non-finite value (`checked`).
        """
        observation = checked(observation)
        action = checked_action("Shield", action)
        memory = memory if memory is not None else self.new_memory()
        tracker = memory.tracker
        if self.track_obstacles:
            tracker, observation, _ = tracked(tracker, observation, memory.last, self.robot)
        velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
        command = self.robot.action_to_command(action)
        reached = self.robot.track(*_possible(self.robot, velocity), *command, self.dt)[1]
        model = compute_collision_model(observation, self.robot, self.horizon)
        time = float(model.time_to_collision(*reached))
        if time > self.horizon:
            intervention = Intervention(False, 0.0, True, math.inf, command, command)
        else:
            action, intervention = self._replacement(model, velocity, command)
        executed = self.robot.action_to_command(action)
        return action, intervention, ShieldMemory(tracker, (velocity, executed))

    def _replacement(
        self, model: CollisionModel, velocity: tuple[float, float], command: tuple[float, float]
    ) -> tuple[NDArray[np.float32], Intervention]:
        """Return the action of the window's free velocity nearest ``command`` (else of the one that collides
        latest, nearest among those) and the intervention."""
        actions, v, w = self._window(velocity)
        time = np.asarray(model.time_to_collision(v, w), dtype=np.float64)
        distance = np.hypot((v - command[0]) / self.robot.v_max, (w - command[1]) / self.robot.w_max)
        free = time > self.horizon
        # Free candidates first, then the latest collision, then the nearest.
        best = int(np.lexsort((distance, -np.where(free, np.inf, time), ~free))[0])
        shielded = (float(v[best]), float(w[best]))
        intervention = Intervention(
            True,
            float(distance[best]),
            bool(free[best]),
            math.inf if free[best] else float(time[best]),
            command,
            shielded,
        )
        return actions[best], intervention

    def _window(self, velocity: tuple[float, float]) -> tuple[NDArray[np.float32], FloatArray, FloatArray]:
        """Return the window's candidate actions (float32) and the commands (v [m/s], w [rad/s]) they map to: each
        wheel's speed within one period's acceleration of its current one, on a grid, in the admissible set, and
        the current velocity (made admissible)."""
        robot = self.robot
        reach = robot.wheel_accel_max * self.dt
        right, left = robot.wheel_speeds(*robot.admissible(*velocity))
        steps = np.linspace(-reach, reach, self.wheel_steps)
        v_r, v_l = np.meshgrid(right + steps, left + steps, indexing="ij")
        v, w = robot.velocities(np.append(v_r.ravel(), right), np.append(v_l.ravel(), left))
        inside = (v >= 0.0) & (robot.outer_wheel_speed(v, w) <= robot.wheel_speed_max * (1.0 + 1e-12))
        actions = robot.commands_to_actions(v[inside], w[inside])
        # The commands of the float32 actions themselves: what the env will be sent, exactly.
        v_sent, w_sent = robot.actions_to_commands(actions)
        return actions, v_sent, w_sent


class ShieldCheck(Protocol):
    """What `DOVSShield` and `ShieldWrapper` hold: a shield's work on one observation and action (`Shield`,
    `planners.plan_shield.PlanShield`), with its memory (the shield's own kind) passed in and out."""

    def settings(self) -> dict[str, Any]:
        """Return the shield's settings."""
        ...

    def new_memory(self) -> Any:
        """Return the memory of an episode's start."""
        ...

    def filter(
        self, observation: Observation, action: NDArray[Any], memory: Any = None
    ) -> tuple[NDArray[np.float32], Intervention, Any]:
        """Return the action to send, what the shield did, and the memory for the next period."""
        ...


def make_shield(robot: DifferentialDriveRobot, dt: float, check: str = "velocity", **options: Any) -> ShieldCheck:
    """Return the shield of ``check``: ``"velocity"`` (`Shield`, the command's velocity held) or ``"plan"``
    (`planners.plan_shield.PlanShield`, a clear plan from where the command leads), built with its ``options``.

    Raises:
        ValueError: another ``check``.
    """
    if check not in SHIELD_MODULES:
        raise ValueError(f"the shield's check must be 'velocity' or 'plan', got {check!r}")
    if check == "velocity":
        return Shield(robot, dt, **options)
    # By name, not by an import statement: a result's code (`dovs_gym.evaluation.source_fingerprint`) is read from
    # the import statements, and the velocity shield's results do not rest on the planner's code.
    plan_shield: Any = importlib.import_module(SHIELD_MODULES[check])
    return plan_shield.PlanShield(robot, dt, **options)


def shield_module(options: Mapping[str, Any]) -> str:
    """Return the module of the shield that ``options`` make (`make_shield`), whose code its results rest on."""
    return SHIELD_MODULES.get(options.get("check", "velocity"), __name__)


def checked_action(owner: str, action: NDArray[Any]) -> NDArray[np.float32]:
    """Return a float32 copy of ``action`` (the caller's array is not the one returned), or raise ValueError where
    it is not 2 finite numbers."""
    copied = np.array(action, dtype=np.float32)
    if copied.shape != (2,) or not np.all(np.isfinite(copied)):
        raise ValueError(f"{owner}: the action must be 2 finite numbers, got {copied.tolist()}")
    return copied


def _possible(robot: DifferentialDriveRobot, velocity: tuple[float, float]) -> tuple[float, float]:
    """Return an observed velocity (v [m/s], w [rad/s]) as it is where the robot can have it (to rounding: the
    observation is float32), else made admissible (`DifferentialDriveRobot.admissible`), as the window's is."""
    v, w = velocity
    if v >= 0.0 and robot.outer_wheel_speed(v, w) <= robot.wheel_speed_max * (1.0 + _ROUNDING):
        return velocity
    return robot.admissible(v, w)


class DOVSShield:
    """A policy behind the DOVS shield: the wrapped policy's action where it is free, else the shield's.

    It has the stable-baselines3 ``predict`` signature, single or batched, and passes the wrapped policy's
    ``state`` through. Each env of a batch keeps its own memory (the obstacle tracks), by its index in the batch,
    reset by ``episode_start``.

    Args:
        policy: anything with the stable-baselines3 ``predict`` signature on the env's raw observation.
        robot: the robot's specification; None: the policy's own ``robot`` where it has one (a planner, a loaded
            agent), else the env's default robot, with a warning (`from_env` takes the env's).
        dt: the control period [s]; None: the policy's own ``dt``, else the env's default.
        **options: the shield's options (`make_shield`): ``check`` (``"velocity"``, the default: `Shield`, with
            ``horizon``, ``margin``, ``wheel_steps``, ``track_obstacles``; ``"plan"``:
            `planners.plan_shield.PlanShield`, with ``gap`` and the planner's options).

    Attributes:
        interventions: the decisions whose action the shield replaced, since it was made.
        decisions: the decisions it checked.
        last_interventions: what it did at the last call, one per env.
    """

    def __init__(
        self, policy: Any, robot: DifferentialDriveRobot | None = None, dt: float | None = None, **options: Any
    ) -> None:
        self.policy = policy
        robot = robot if robot is not None else getattr(policy, "robot", None)
        if robot is None:
            warnings.warn(
                "DOVSShield: the policy names no robot; shielding for the default one (DOVSShield.from_env takes "
                "the env's)",
                stacklevel=2,
            )
            robot = ROBOTS["dovs"]
        dt = dt if dt is not None else getattr(policy, "dt", None)
        if dt is None:
            warnings.warn(
                f"DOVSShield: the policy names no control period; shielding for the default one ({DEFAULT_DT} s; "
                "DOVSShield.from_env takes the env's)",
                stacklevel=2,
            )
            dt = DEFAULT_DT
        self.shield = make_shield(robot, dt, **options)
        self.interventions = 0
        self.decisions = 0
        self.last_interventions: tuple[Intervention, ...] = ()
        self._memories: dict[int, Any] = {}

    @classmethod
    def from_env(cls, policy: Any, env: gym.Env[Any, Any], **options: Any) -> DOVSShield:
        """Return the shield of ``policy`` for the robot and control period of ``env`` (any wrapper of it)."""
        unwrapped: Any = env.unwrapped
        return cls(policy, unwrapped.robot, unwrapped.dt, **options)

    def reset(self) -> None:
        """Forget every env's memory (a new episode); the counts stay."""
        self._memories = {}

    def predict(
        self,
        observation: Observation,
        state: Any = None,
        episode_start: NDArray[np.bool_] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Return the shielded action(s) for one or a batch of observations, and the wrapped policy's state."""
        action, state = self.policy.predict(observation, state, episode_start, deterministic)
        batch = batch_size(observation)
        starts = episode_starts(episode_start, batch or 1)
        singles = [observation] if batch is None else unbatched(observation, batch)
        actions = np.asarray(action, dtype=np.float32).reshape(len(singles), 2)
        shielded, done = [], []
        for i, single in enumerate(singles):
            memory = None if starts[i] else self._memories.get(i)
            out, intervention, self._memories[i] = self.shield.filter(single, actions[i], memory)
            shielded.append(out)
            done.append(intervention)
        self.last_interventions = tuple(done)
        self.decisions += len(done)
        self.interventions += sum(i.intervened for i in done)
        result = np.stack(shielded)
        return (result if batch is not None else result[0]), state


class ShieldWrapper(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """An env whose actions pass the DOVS shield first: the shield inside the env, for training behind it.

    Each ``step`` reports ``info["shield"]`` (`Intervention.info`: ``intervened``, ``distance``, ...) and, where
    ``penalty`` is set, adds the reward part ``shield``, ``-penalty`` at every step whose action the shield
    replaced, to the reward and to ``info["rewards"]``. The executed action is ``info["shield"]["action"]``:
    off-policy learners store it, not their own (`train`). Wrap the env before any observation wrapper: the shield
    reads the env's raw observation.

    Args:
        env: the dovs_gym env (or a wrapper of it that keeps its raw observation).
        penalty: the reward taken at each intervention [-] (0: none, and no ``shield`` part).
        **options: the shield's options (`make_shield`, as `DOVSShield`'s).
    """

    def __init__(self, env: gym.Env[Any, Any], penalty: float = 0.0, **options: Any) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, penalty=penalty, **options)
        gym.Wrapper.__init__(self, env)
        unwrapped: Any = env.unwrapped
        self.shield = make_shield(unwrapped.robot, unwrapped.dt, **options)
        self.penalty = check_number("ShieldWrapper", "penalty", penalty, minimum=0.0, inclusive=True)
        self._observation: Observation | None = None
        self._memory: Any = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._observation, self._memory = observation, None
        return observation, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._observation is None:
            raise gym.error.ResetNeeded("ShieldWrapper: call reset before step")
        shielded, intervention, self._memory = self.shield.filter(self._observation, action, self._memory)
        observation, reward, terminated, truncated, info = self.env.step(shielded)
        self._observation = observation
        info = {**info, "shield": {**intervention.info(), "action": shielded}}
        if self.penalty:
            part = -self.penalty if intervention.intervened else 0.0
            info["rewards"] = {**info.get("rewards", {}), "shield": part}
            reward = float(reward) + part
        return observation, float(reward), bool(terminated), bool(truncated), info
