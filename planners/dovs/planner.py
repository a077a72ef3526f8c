"""DOVSPlanner: the robocentric motion planner of the paper's Table I, as a policy of the env.

Every control period, from the observation alone:

1. ``map_obj``, ``merge_obj``: the DOVS of the obstacles (`compute_dovs`), obstacles ordered by time to collision;
2. ``goal_map``: R_goal, the circle through the (sub)goal;
3. ``detect_obj``: S1 if the upper velocities near R_goal are free, else S2;
4. S1: the free upper velocities V3 nearest R_goal; S2: ``new_goal``, the circles R_new-goal with a velocity under
   the obstacles' DOV;
5. ``generate_traj``: the seed for each candidate in turn, nearest R_goal first, until a few keep clear of every
   obstacle over the horizon (their polygons moved at their observed velocities). S1 drives through the goal on
   the target's circle; S2 (and S1 on a circle that turns away from the goal) holds the target for 1, 2, 3 s or
   the horizon and then resumes S1 toward the goal (the paper: "after the object passes, the situation S1 is
   resumed"), the shortest hold that keeps clear;
6. ``optimize``: the stretch times to the goal under every constraint of Section VI, warm-started from the
   previous period's solution; it shortens the hold to what the obstacles need. The best clear seed of each
   situation (the detected one's first) is optimised, and so is the last period's plan, driven on from where the
   robot now is, while it still ends at the goal (the optimiser moves it clear of what has come into the horizon
   since): the one that then reaches the goal soonest is the plan (the seeds' own times mislead, their holds
   being far from what the obstacles need);
7. apply the velocity the trajectory has one period ahead, and plan again next period.

Steps 1-5 run once in ``reseed_every`` periods (3 by default; 1 is Table I as the paper has it): in the periods
between, while every obstacle moves as predicted, the last period's plan, driven on and optimised again (step 6
alone), is the plan wherever the optimiser still finds it feasible; a seed that the optimiser did not take is driven
on while it keeps clear.

When no candidate keeps clear, it falls back on the free velocity of the dynamic window that brings the robot
closest to the goal, else on the evasion that meets an obstacle latest: of the velocities on a grid over the whole
admissible set, each reached as fast as the wheels allow and held, standing and slowing among them (`_evade`).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from dovs_gym.crowd import require_pyrvo
from dovs_gym.robot import DifferentialDriveRobot, poses_along
from planners.base import (
    Observation,
    Planner,
    batch_size,
    check_count,
    check_number,
    checked,
    episode_starts,
    unbatched,
)
from planners.crowd_prediction import crowd_paths
from planners.dovs.model import DOVS, compute_dovs
from planners.dovs.optimize import optimize
from planners.dovs.seed import Seed, generate_traj, reaches_goal
from planners.dovs.strategy import Situation, Target, detect_obj, goal_map, new_goal, upper_velocities
from planners.dovs.trajectories import Stretch, StretchKind, Trajectory
from planners.rollout import (
    ObstacleSet,
    PredictedPaths,
    clearance_times,
    first_contact_time,
    prediction_spread,
    rollout_gaps,
    turning_pivots,
)
from planners.tracking import Estimates, LastPeriod, ObstacleTracker, departure_paths, tracked
from planners.velocity_space import alpha_of_radius, arc_rollout, stopping_horizon

__all__ = ["DOVSPlanner", "Plan"]

FloatArray = NDArray[np.float64]

_FALLBACK_LOOKAHEAD = 1.0  # [s] how far the fallback looks along each window velocity's arc
_EVASION_GRID = (5, 9)  # the evasion's target velocities: speeds x turn rates over the admissible set
_STRAIGHT = 0.05  # [rad/s] angular velocities below this turn to neither side
_ENOUGH_CLEAR = 3  # the best of the first this many clear candidates (in rank order) is chosen
_PLAN_MISS = 0.1  # [m] the last plan, driven on from where the robot is, must still end this close to the goal
_NEAR_BEST = 0.1  # [s] a clear kept plan this close to the least time to the goal is not weighed against new ones
_PERIOD_SAMPLE = 0.05  # [s] clear_after checks the period's own path this often
_QUICK_STOP = 1.0  # [s] crowd_stops is on by default for a robot that brakes from full speed within this
State = tuple[float, float, float, float, float]


@dataclass(frozen=True, kw_only=True)
class Plan:
    """What the planner decided in one period, for pictures and debugging.

    Attributes:
        dovs: the model of the period (None where the period drove the last plan on without new seeds:
            ``reseed_every``; `compute_dovs` of the observation, its obstacles turning at ``turn_rates``, gives it).
        R_goal: the goal's circle [m].
        situation: S1 or S2 (None when the goal is reached).
        target: the chosen target velocity and its circle (None on a fallback).
        seed: the seed trajectory of the target.
        trajectory: the trajectory the command comes from (the optimised one where the optimiser succeeded).
        optimized: whether ``trajectory`` is the optimiser's.
        fallback: None, or how the command was chosen when no candidate kept clear: ``"window"`` or
            ``"evade"``.
        command: the commanded (v [m/s], w [rad/s]).
        turn_rates: the turn rates [rad/s] the model predicted each obstacle slot at (observed or tracked), None
            where it had none.
        weighed: the options the period weighed, in order (the best clear seed of each situation, optimised,
            and the kept plan): each one's cost [s] (its time to the goal and any switch penalty) and trajectory.
            The plan's trajectory is the cheapest.
        stopping: the obstacle slots whose place now the plan kept clear of for `DOVSPlanner.stop_time`
            (``crowd_stops``: the reactive ones), None where none.
    """

    dovs: DOVS | None
    R_goal: float
    situation: Situation | None
    target: Target | None = None
    seed: Trajectory | None = None
    trajectory: Trajectory | None = None
    optimized: bool = False
    fallback: str | None = None
    command: tuple[float, float]
    turn_rates: NDArray[np.float32] | None = None
    weighed: tuple[tuple[float, Trajectory], ...] = ()
    stopping: NDArray[np.bool_] | None = None


@dataclass
class _Route:
    """The robot's progress along its subgoals, given in the frame of its pose at the episode's start.

    The planner sees only the observation: it dead-reckons its heading from the observed angular velocities
    (trapezoids over each period) and takes its position from where it sees the goal, whose place in the start
    frame is the first observation's goal.
    """

    subgoals: tuple[tuple[float, float], ...]
    tolerance: float
    next: int = 0
    heading: float = 0.0
    goal_at_start: tuple[float, float] | None = None
    last_w: float = 0.0

    def toward_subgoal(self, observation: Observation, dt: float) -> Observation:
        """Return the observation with its goal replaced by the next subgoal not yet reached (in the robot frame),
        or unchanged once every subgoal is behind."""
        gx, gy = (float(c) for c in observation["goal"])
        w = float(observation["velocity"][1])
        if self.goal_at_start is None:
            self.goal_at_start = (gx, gy)
        else:
            self.heading += 0.5 * dt * (self.last_w + w)
        self.last_w = w
        c, s = math.cos(self.heading), math.sin(self.heading)
        x = self.goal_at_start[0] - (c * gx - s * gy)
        y = self.goal_at_start[1] - (s * gx + c * gy)
        while self.next < len(self.subgoals):
            dx, dy = self.subgoals[self.next][0] - x, self.subgoals[self.next][1] - y
            local = (c * dx + s * dy, -s * dx + c * dy)
            if math.hypot(*local) > self.tolerance:
                return {**observation, "goal": np.array(local, dtype=np.float32)}
            self.next += 1
        return observation


@dataclass
class _WarmStart:
    """The previous period's plan, one period on: its target, its stretches and their durations left, how many
    periods it has been driven on since new seeds were last weighed against it (0: the last period weighed them),
    and whether it is a seed that the optimiser did not take (``seed_only``: no warm start for the optimiser, and
    no kept plan for Table I; it is driven on only between seedings)."""

    stretches: tuple[Stretch, ...] = ()
    durations: FloatArray = field(default_factory=lambda: np.zeros(0))
    target: Target | None = None
    unseeded: int = 0
    seed_only: bool = False

    @cached_property
    def signature(self) -> tuple[tuple[StretchKind, float, float], ...]:
        """The plan's kinds of stretch and the signs of their accelerations (empty without a plan)."""
        return _signature(self.stretches)

    def matching(self, seed: Trajectory) -> FloatArray | None:
        """Return the durations to optimise the seed from when it has the same stretches, else None (the seed's
        own)."""
        if self.seed_only:
            return None
        return self.durations if self.signature and _signature(seed.stretches) == self.signature else None

    def continued(self, state: State) -> Trajectory | None:
        """Return the plan's stretches not yet over, driven from ``state``, or None without a plan.

        A plan's last straight line stays even where it has no length left (the optimiser may end the plan at the
        goal on its last turn, the line cut to nothing): it marks a plan that reaches the goal (`reaches_goal`)."""
        last = len(self.stretches) - 1
        stretches = [
            Stretch(s.kind, s.dv, s.dw, float(t))
            for i, (s, t) in enumerate(zip(self.stretches, self.durations, strict=True))
            if t > 1e-9 or (i == last and s.kind is StretchKind.STRAIGHT)
        ]
        return Trajectory(state, stretches) if stretches else None


def _signature(stretches: Sequence[Stretch]) -> tuple[tuple[StretchKind, float, float], ...]:
    """Return each stretch's kind and the signs of its accelerations."""
    return tuple((s.kind, math.copysign(1.0, s.dv), math.copysign(1.0, s.dw)) for s in stretches)


@dataclass(frozen=True)
class Memory:
    """What the DOVS planner carries from one period to the next, for one env (`DOVSPlanner.plan`).

    Attributes:
        warm: the last period's plan, one period on (the optimiser's warm start and the kept plan where it was
            optimised; a seed driven on between seedings where it was not).
        turn: the side the last plan turned to (+1 left, -1 right, 0 straight), for the switch penalty.
        route: the progress along the subgoals.
        tracker: the obstacles' tracks (`planners.tracking.ObstacleTracker`).
        last: the robot's velocity last period and the command it ran, for the ego-motion; None at the start.
    """

    warm: _WarmStart
    turn: int
    route: _Route
    tracker: ObstacleTracker
    last: LastPeriod | None = None


class DOVSPlanner(Planner):
    """The robocentric DOVS motion planner (Table I of the paper).

    Args:
        robot: the robot's specification.
        dt: the control period [s].
        horizon: the model's and the clearance check's time horizon [s].
        safety: the least gap the planned trajectory keeps to every obstacle [m].
        optimize_trajectory: solve Section VI's problem (else apply the seed).
        max_candidates: the most target velocities tried per situation each period.
        reseed_every: new seeds are generated and weighed against the kept plan (the last period's, driven on) once
            in this many periods [-]. In the periods between, while every obstacle moves as predicted (no velocity
            error, none on a crowd's or a U-turn's path), the kept plan is the plan wherever the optimiser still
            finds it feasible (or it keeps clear), and a seed the optimiser did not take is driven on while it keeps
            clear; neither the DOVS nor seeds are computed. 1: every period, as Table I does, but where the kept plan
            is clear and within a tenth of a second of the least time to the goal (no new seed could do much
            better), which skips the seeds in about one period in seven on crossing-12. A better plan found a
            period or two late costs crossing-12 1-2.5 % of its time to the goal (three sets of 500 episodes); the
            default of 3 makes the median decision a third as long (docs/performance.md).
        spread: detect_obj looks for free upper velocities on the rays this close to R_goal's [rad].
        switch_penalty: what changing the side the robot turns to costs a candidate [s] (no dithering).
        holds: the times a target may be held before S1 resumes toward the goal, besides the horizon [s]: each
            target's seeds hold it this long (and to the horizon), shortest first, and the first that keeps clear
            is the target's.
        goal_tolerance: the goal counts as reached this close [m] (the planner then stops).
        subgoals: points to drive through, in order, before the observation's goal, in the frame of the robot's
            pose at the episode's start (x forward, y left) [m]: what a global planner would hand it.
        subgoal_tolerance: a subgoal counts as passed this close [m].
        track_obstacles: where the observation has no ``obstacle_turn_rates``, estimate them
            (`planners.tracking.ObstacleTracker`) and predict each obstacle along its arc; else along its line.
        predict_crowds: with ``track_obstacles``, predict the obstacles that the tracker finds reactive by an ORCA
            simulation of the obstacles in view (`planners.crowd_prediction`), which needs the ``crowd`` extra
            (RVO2's ``pyrvo``): True requires it, None (the default) uses it where it is installed (else, with a
            warning, predicts them on lines), False never.
        crowd_stops: with ``track_obstacles``, keep the safety gap also to where each obstacle that the tracker
            finds reactive is now, for `stop_time`: an agent may stop at any moment (a human at its goal), and the
            plan leaves the robot able to stop short of it. None (the default): on for a robot that brakes from
            full speed within `_QUICK_STOP` (CrowdNav's, 0.5 s), off for one that brakes more slowly (the default
            robot, 2.3 s: an agent's place would block its way for 1.4 s, and among the `crowd` family's agents,
            faster than it, it lost more than it saved; docs/planners.md).
    """

    def __init__(
        self,
        robot: DifferentialDriveRobot,
        dt: float,
        horizon: float = 5.0,
        safety: float = 0.03,
        optimize_trajectory: bool = True,
        max_candidates: int = 8,
        reseed_every: int = 3,
        spread: float = math.radians(10.0),
        switch_penalty: float = 1.0,
        holds: Sequence[float] = (1.0, 2.0, 3.0),
        goal_tolerance: float = 0.05,
        subgoals: Sequence[tuple[float, float]] = (),
        subgoal_tolerance: float = 0.5,
        track_obstacles: bool = True,
        predict_crowds: bool | None = None,
        crowd_stops: bool | None = None,
    ) -> None:
        super().__init__(robot, dt)
        check_number("DOVSPlanner", "horizon", horizon, minimum=0.0)
        check_number("DOVSPlanner", "safety", safety, minimum=0.0, inclusive=True)
        check_number("DOVSPlanner", "spread", spread, minimum=0.0, inclusive=True)
        check_number("DOVSPlanner", "switch_penalty", switch_penalty, minimum=0.0, inclusive=True)
        check_number("DOVSPlanner", "goal_tolerance", goal_tolerance, minimum=0.0, inclusive=True)
        check_number("DOVSPlanner", "subgoal_tolerance", subgoal_tolerance, minimum=0.0)
        for hold in holds:
            check_number("DOVSPlanner", "holds", hold, minimum=0.0)
        for subgoal in subgoals:
            for coordinate in subgoal:
                check_number("DOVSPlanner", "subgoals", coordinate, minimum=-math.inf)
        check_count("DOVSPlanner", "max_candidates", max_candidates, minimum=1)
        check_count("DOVSPlanner", "reseed_every", reseed_every, minimum=1)
        self.horizon = horizon
        self._holds = (*sorted(h for h in holds if h < horizon), horizon)
        self._evasion_targets = _evasion_targets(robot)
        self.safety = safety
        self.optimize_trajectory = optimize_trajectory
        self.max_candidates = max_candidates
        self.reseed_every = reseed_every
        self.spread = spread
        self.switch_penalty = switch_penalty
        self.subgoals = tuple((float(x), float(y)) for x, y in subgoals)
        self.subgoal_tolerance = subgoal_tolerance
        self.track_obstacles = track_obstacles
        self.predict_crowds = _crowd_model(predict_crowds)
        self.crowd_stops = robot.v_max / robot.a_v <= _QUICK_STOP if crowd_stops is None else crowd_stops
        self.goal_tolerance = goal_tolerance
        self.last_plan: Plan | None = None
        self._memory = self.new_memory()
        self._memories: dict[int, Memory] = {}

    @property
    def stop_time(self) -> float:
        """How long [s] the plan keeps clear of where a reactive obstacle is now (``crowd_stops``): a period, in which
        the robot sees it stop, and half the robot's braking time from full speed, in which a plan at that speed
        covers the braking distance ``v_max^2 / (2 a_v)``."""
        return self.dt + self.robot.v_max / (2.0 * self.robot.a_v)

    def new_memory(self) -> Memory:
        """Return the memory of an episode's start."""
        tracker = ObstacleTracker(self.dt, preferences=self.predict_crowds)
        return Memory(_WarmStart(), 0, _Route(self.subgoals, self.subgoal_tolerance), tracker)

    def reset(self) -> None:
        """Forget every env's memory (a new episode)."""
        self._memory = self.new_memory()
        self._memories = {}
        self.last_plan = None

    def predict(
        self,
        observation: Observation,
        state: tuple[NDArray[np.generic], ...] | None = None,
        episode_start: NDArray[np.bool_] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], tuple[NDArray[np.generic], ...] | None]:
        """Return the action(s) for one or a batch of observations.

        Each env of a batch keeps its own `Memory` here, by its index in the batch (the harness and SB3's
        ``evaluate_policy`` drop the returned ``state``, which is passed through), and ``episode_start`` resets
        those of the envs whose episode starts.
        """
        batch = batch_size(observation)
        starts = episode_starts(episode_start, batch or 1)
        if batch is None:
            if starts[0]:
                self.reset()
            return self.act(observation), state
        actions = []
        for i, single in enumerate(unbatched(observation, batch)):
            memory = self.new_memory() if starts[i] else self._memories.get(i, self.new_memory())
            plan, self._memories[i] = self.plan(single, memory)
            self.last_plan = plan
            actions.append(self.robot.command_to_action(*plan.command))
        return np.stack(actions).astype(np.float32), state

    def act(self, observation: Observation) -> NDArray[np.float32]:
        """Return the action of one period for one observation, carrying the planner's own memory on."""
        plan, self._memory = self.plan(observation, self._memory)
        self.last_plan = plan
        return self.robot.command_to_action(*plan.command)

    def plan(self, observation: Observation, memory: Memory | None = None) -> tuple[Plan, Memory]:
        """Return the plan of one period for one observation and the memory for the next: the pure form of
        `act` (``memory`` is not changed; None: an episode's start).

        The obstacles are tracked (their turn rates, where the observation has none, and the velocity errors of
        their predictions, which narrow the gaps kept to them: `Estimates.prediction_errors`,
        `planners.rollout.prediction_spread`), the goal is the next subgoal
        not yet passed, and Table I plans toward it.

        Raises:
            ValueError: a malformed observation, or one with a non-finite value in a real slot (`checked`).
        """
        observation, memory, velocity = self._period_start(observation, memory)
        perceived, spread, estimates, route, tracker = self._perceived(observation, memory)
        plan, warm, turn = self._table_one(perceived, spread, estimates, memory.warm, memory.turn)
        executed = self.robot.action_to_command(self.robot.command_to_action(*plan.command))
        return plan, Memory(warm, turn, route, tracker, (velocity, executed))

    def clear_after(
        self, observation: Observation, memory: Memory | None, command: tuple[float, float]
    ) -> Memory | None:
        """Return, where tracking ``command`` (v [m/s], w [rad/s]) for a period from this observation keeps clear
        and leads where Table I still finds a plan that keeps clear (no fallback) of the obstacles as this period
        predicts them, the memory for the next period; None where it does not: the check of model predictive
        shielding (`planners.plan_shield.PlanShield`).

        The robot drives the period as its wheels track the command (`DifferentialDriveRobot.track`), its path
        checked every `_PERIOD_SAMPLE` against the gap ``safety``; the obstacles move as the planner predicts them
        (`_period_on`); the plan from there is sought afresh (no warm start), with this period's prediction errors.
        The memory returned is that of a period in which the command ran instead of a plan (a shield let a policy's
        through): the obstacles tracked and the route followed as `plan` does, the robot's motion and the side it
        turned to the command's, and no plan kept, since the robot is on none (the next period seeds afresh).
        ``memory`` (this period's, before `plan`; None: an episode's start) is not changed.

        Raises:
            ValueError: a malformed observation, or one with a non-finite value in a real slot (`checked`).
        """
        observation, memory, velocity = self._period_start(observation, memory)
        perceived, spread, estimates, route, tracker = self._perceived(observation, memory)
        obstacles, _, _ = self._period_obstacles(perceived, spread, estimates)
        v0, w0 = max(float(perceived["velocity"][0]), 0.0), float(perceived["velocity"][1])
        segments, _ = self.robot.track(v0, w0, *command, self.dt)
        samples = math.ceil(self.dt / _PERIOD_SAMPLE - 1e-9)
        times = np.linspace(self.dt / samples, self.dt, samples)
        poses = poses_along((0.0, 0.0, 0.0, v0, w0), segments, times.tolist())
        points = np.array([pose[:2] for pose in poses])
        if rollout_gaps(points, times, obstacles, self.robot.radius, self.safety + 0.1).min() < self.safety:
            return None
        ahead, estimates = _period_on(perceived, estimates, self.robot, self.dt, command)
        plan, _, _ = self._table_one(ahead, spread, estimates, _WarmStart(), memory.turn)
        if plan.fallback is not None:
            return None
        return Memory(_WarmStart(), _turn_side(command[1]), route, tracker, (velocity, command))

    def _period_start(
        self, observation: Observation, memory: Memory | None
    ) -> tuple[Observation, Memory, tuple[float, float]]:
        """Return the observation checked (`checked`), the memory (an episode's start for None) and the robot's
        velocity (v [m/s], w [rad/s])."""
        observation = checked(observation)
        velocity = (float(observation["velocity"][0]), float(observation["velocity"][1]))
        return observation, memory if memory is not None else self.new_memory(), velocity

    def _perceived(
        self, observation: Observation, memory: Memory
    ) -> tuple[Observation, NDArray[np.float64] | None, Estimates | None, _Route, ObstacleTracker]:
        """Return the observation as Table I plans on it (the tracked turn rates and velocities, the goal the next
        subgoal), the spread of each slot's prediction and the tracker's estimates (None without tracking), and the
        route and tracker updated with it (copies: ``memory`` is not changed)."""
        route, tracker = copy.copy(memory.route), memory.tracker  # the route replaces, never mutates, its state
        spread, estimates = None, None
        if self.track_obstacles:
            tracker, observation, estimates = tracked(tracker, observation, memory.last, self.robot)
            # A crowd agent's path is the crowd model's: its margin is the crowd model's error, not its arc's.
            spread = prediction_spread(estimates.prediction_errors(self.predict_crowds), self.dt)
        if self.subgoals:
            observation = route.toward_subgoal(observation, self.dt)
        return observation, spread, estimates, route, tracker

    # --- Table I ----------------------------------------------------------------------------------------------

    def _table_one(
        self,
        observation: Observation,
        spread: NDArray[np.float64] | None,
        estimates: Estimates | None,
        warm: _WarmStart,
        turn: int,
    ) -> tuple[Plan, _WarmStart, int]:
        """Return the plan of one period (Table I), the warm start and the turning side it leaves, from the last
        period's (``warm``, ``turn``), the gaps kept to each obstacle slot narrowed as its prediction spreads
        (``spread``; None: predictions held exact), the reactive ones among the tracker's ``estimates`` predicted
        as a crowd (`planners.crowd_prediction`)."""
        v0, w0 = (float(c) for c in observation["velocity"])
        goal = (float(observation["goal"][0]), float(observation["goal"][1]))
        r_goal = goal_map(goal)
        if math.hypot(*goal) <= self.goal_tolerance:
            return Plan(dovs=None, R_goal=r_goal, situation=None, command=(0.0, 0.0)), warm, turn
        turn_rates = observation.get("obstacle_turn_rates")
        obstacles, exact, stopping = self._period_obstacles(observation, spread, estimates)
        state = (0.0, 0.0, 0.0, max(v0, 0.0), w0)
        kept = self._kept_plan(state, goal, warm)
        kept_clear = kept is not None and self._keeps_clear(kept[2].trajectory, obstacles)
        dovs: DOVS | None = None
        best: tuple[Target, Seed, Trajectory, bool, _WarmStart] | None = None
        weighed: tuple[tuple[float, Trajectory], ...] = ()
        # No new plan can be much faster than a clear kept plan within _NEAR_BEST of the least time; and between
        # the periods that seed, while every obstacle moves as predicted, the last plan is driven on: the kept plan
        # wherever the optimiser still finds it feasible, a seed the optimiser did not take while it keeps clear.
        near_best = kept_clear and kept is not None and kept[0] <= self._least_time(state, goal) + _NEAR_BEST
        unseeded = exact and warm.unseeded + 1 < self.reseed_every
        if kept is not None and (near_best or unseeded):
            best, weighed = self._fastest([], kept, kept_clear, goal, obstacles, warm, turn)
            if best is None:
                kept = None  # neither clear nor feasible: it would be left out again
        elif unseeded and warm.seed_only:
            best, weighed = self._seed_driven_on(state, goal, obstacles, warm)
        if best is None:
            dovs = compute_dovs(observation, self.robot, self.horizon)
            situation, best, weighed = self._seeded(
                dovs, observation, state, goal, obstacles, kept, kept_clear, warm, turn
            )
            if best is None:
                fallback, command = self._fallback(dovs, goal, state, obstacles)
                plan = Plan(
                    dovs=dovs,
                    R_goal=r_goal,
                    situation=situation,
                    fallback=fallback,
                    command=command,
                    turn_rates=turn_rates,
                    stopping=stopping,
                )
                return plan, _WarmStart(), turn
        target, seed, trajectory, optimized, warm_next = best
        if dovs is None:  # the last plan, driven on without new seeds
            warm_next = dataclasses.replace(warm_next, unseeded=warm.unseeded + 1)
        plan = Plan(
            dovs=dovs,
            R_goal=r_goal,
            situation=Situation.S1 if target.upper else Situation.S2,
            target=target,
            seed=seed.trajectory,
            trajectory=trajectory,
            optimized=optimized,
            command=_command(trajectory, self.dt),
            turn_rates=turn_rates,
            weighed=weighed,
            stopping=stopping,
        )
        return plan, warm_next, _turn_side(target.w)

    def _period_obstacles(
        self, observation: Observation, spread: NDArray[np.float64] | None, estimates: Estimates | None
    ) -> tuple[ObstacleSet, bool, NDArray[np.bool_] | None]:
        """Return the period's obstacles as the checks predict them (their gaps narrowed by ``spread``, those the
        tracker finds turning back or reactive on their predicted paths, the reactive ones also standing where they
        are for `stop_time` with ``crowd_stops``; those the robot cannot reach within the horizon left out), whether
        every obstacle moves as predicted (no spread, no predicted path, no stop: the plan may be driven on), and
        the slots kept clear of where they stand (None where none)."""
        obstacles = ObstacleSet.from_observation(observation, spread)
        paths = self._predicted_paths(observation, obstacles, estimates) if estimates is not None else None
        if paths is not None and paths.on_path.any():
            obstacles = obstacles.along(paths)
        stopping = None
        if estimates is not None and self.crowd_stops and estimates.reactive.any():
            stopping = estimates.reactive
            real = np.asarray(observation["obstacle_mask"]) > 0.5
            obstacles = obstacles.with_stopped(stopping[real], self.stop_time)
        obstacles = obstacles.reachable(self.robot.radius + self.safety, self.robot.v_max, self.horizon)
        exact = (spread is None or not spread.any()) and (paths is None or not paths.on_path.any()) and stopping is None
        return obstacles, exact, stopping

    def _seeded(
        self,
        dovs: DOVS,
        observation: Observation,
        state: State,
        goal: tuple[float, float],
        obstacles: ObstacleSet,
        kept: tuple[float, Target, Seed] | None,
        kept_clear: bool,
        warm: _WarmStart,
        turn: int,
    ) -> tuple[
        Situation,
        tuple[Target, Seed, Trajectory, bool, _WarmStart] | None,
        tuple[tuple[float, Trajectory], ...],
    ]:
        """Return steps 2-6 of Table I on the period's DOVS: the situation detected, and of each situation's best
        clear seed (the detected one's first) and the kept plan, optimised, the one that then reaches the goal
        soonest (`_fastest`; None where none does), with every option weighed."""
        alpha_goal = _goal_alpha(goal, goal_map(goal))
        static = frozenset(
            np.flatnonzero(
                (np.asarray(observation["obstacle_mask"]) > 0.5) & ~np.any(observation["obstacle_velocities"], axis=-1)
            ).tolist()
        )
        upper, under = upper_velocities(dovs, alpha_goal), new_goal(dovs, alpha_goal, static)
        situation = detect_obj(upper, alpha_goal, self.spread)
        order = (upper, under) if situation is Situation.S1 else (under, upper)
        options = [
            option
            for targets in order
            if (option := self._choose(state, self._ranked(targets, goal), goal, obstacles, turn))
        ]
        best, weighed = self._fastest(options, kept, kept_clear, goal, obstacles, warm, turn)
        return situation, best, weighed

    def _predicted_paths(
        self, observation: Observation, obstacles: ObstacleSet, estimates: Estimates
    ) -> PredictedPaths:
        """Return the paths of the obstacles that the tracker finds turning back on the spot, and (with
        ``predict_crowds``) of those it finds reactive, by a crowd simulation (`planners.crowd_prediction`)."""
        real = np.asarray(observation["obstacle_mask"]) > 0.5
        paths = departure_paths(obstacles.centres, estimates.departures[real], self.dt, self.horizon)
        if self.predict_crowds and estimates.reactive.any():
            crowd = crowd_paths(
                obstacles, estimates.preferred_velocities[real], estimates.reactive[real], self.dt, self.horizon
            )
            paths = paths.overridden(crowd)
        return paths

    def _ranked(self, targets: list[Target], goal: tuple[float, float]) -> list[Target]:
        """Return the targets by the time to the goal of holding each from now (the paper's proximity to the
        mapped goal, in time), best first: the best, over times along the arc within the horizon, of the time
        driven plus the distance left at full speed and the turn left at full rate."""
        if not targets:
            return []
        v = np.array([t.v for t in targets])
        w = np.array([t.w for t in targets])
        tau = np.linspace(0.1 * self.horizon, self.horizon, 10)
        x, y, theta = arc_rollout(v, w, tau)
        left = np.hypot(goal[0] - x, goal[1] - y)
        turn = np.abs(np.remainder(np.arctan2(goal[1] - y, goal[0] - x) - theta + math.pi, 2.0 * math.pi) - math.pi)
        estimate = (tau + left / self.robot.v_max + turn / self.robot.w_max).min(axis=1)
        return [targets[i] for i in np.argsort(estimate, kind="stable")]

    def _choose(
        self, state: State, ranked: list[Target], goal: tuple[float, float], obstacles: ObstacleSet, turn: int
    ) -> tuple[float, Target, Seed] | None:
        """Return the best of the first few targets whose seed keeps clear (of the first ``max_candidates``), with
        its cost [s] and its seed: the one whose seed reaches the goal soonest, a switch of turning side (from
        ``turn``) costing ``switch_penalty``."""
        best: tuple[float, Target, Seed] | None = None
        clear = 0
        for target in ranked[: self.max_candidates]:
            if clear == _ENOUGH_CLEAR:
                break
            situation = Situation.S1 if target.upper else Situation.S2
            # The shortest hold that keeps clear reaches the goal soonest: the first clear seed is the target's.
            candidates = generate_traj(state, target, situation, goal, self.robot, self._holds)
            clear_seed = self._first_clear(candidates, obstacles)
            if clear_seed is None:
                continue
            clear += 1
            cost = self._time_to_goal(clear_seed.trajectory, goal)
            if best is None or cost + self._switch_cost(target, turn) < best[0] + self._switch_cost(best[1], turn):
                best = (cost, target, clear_seed)
        return best

    def _switch_cost(self, target: Target, turn: int) -> float:
        """Return what driving toward ``target`` costs for turning to the other side than last period's ``turn``
        [s]."""
        return self.switch_penalty if turn and _turn_side(target.w) == -turn else 0.0

    def _fastest(
        self,
        options: list[tuple[float, Target, Seed]],
        kept: tuple[float, Target, Seed] | None,
        kept_clear: bool,
        goal: tuple[float, float],
        obstacles: ObstacleSet,
        warm: _WarmStart,
        turn: int,
    ) -> tuple[tuple[Target, Seed, Trajectory, bool, _WarmStart] | None, tuple[tuple[float, Trajectory], ...]]:
        """Return, of the options (their seed's cost, target and seed) and the kept plan, the one whose optimised
        trajectory (its seed where the optimiser fails) reaches the goal soonest, a switch of turning side costing
        ``switch_penalty``: its target, seed, trajectory, whether that is optimised, and the next warm start; and
        the cost and trajectory of every option weighed.

        The kept plan need not keep clear: the optimiser may move it clear of what has come into the horizon since
        it was planned (to the optimiser's tolerance, a millimetre inside the safety gap, as for every optimised
        option); one that does not keep clear is left out where the optimiser fails."""
        best: tuple[float, Target, Seed, Trajectory, bool, _WarmStart] | None = None
        weighed: list[tuple[float, Trajectory]] = []
        for option in [*options, kept] if kept is not None else options:
            seed_cost, target, seed = option
            # The kept plan starts from its own durations (and stays as it is if it still meets every constraint).
            start = _durations(seed.trajectory) if option is kept else warm.matching(seed.trajectory)
            trajectory, optimized, warm_next = self._optimized(target, seed, goal, obstacles, start)
            if option is kept and not (kept_clear or optimized):
                continue
            cost = (trajectory.total_duration if optimized else seed_cost) + self._switch_cost(target, turn)
            weighed.append((cost, trajectory))
            if best is None or cost < best[0]:
                best = (cost, target, seed, trajectory, optimized, warm_next)
        return (best[1:] if best is not None else None), tuple(weighed)

    def _seed_driven_on(
        self, state: State, goal: tuple[float, float], obstacles: ObstacleSet, warm: _WarmStart
    ) -> tuple[tuple[Target, Seed, Trajectory, bool, _WarmStart] | None, tuple[tuple[float, Trajectory], ...]]:
        """Return the last period's seed (one the optimiser did not take, ``warm``), driven on from the current
        state, as the option weighed, where it still keeps clear; else (None, ())."""
        trajectory = warm.continued(state)
        if trajectory is None or warm.target is None or not self._keeps_clear(trajectory, obstacles):
            return None, ()
        seed = Seed(trajectory, trajectory.total_duration)
        best = (warm.target, seed, trajectory, False, self._one_period_on(trajectory, warm.target, seed_only=True))
        return best, ((self._time_to_goal(trajectory, goal), trajectory),)

    def _kept_plan(
        self, state: State, goal: tuple[float, float], warm: _WarmStart
    ) -> tuple[float, Target, Seed] | None:
        """Return the last period's optimised plan (``warm``) driven on from the current state, with its time to
        the goal [s] and its target, when it still ends within ``_PLAN_MISS`` of the goal; else None."""
        trajectory = warm.continued(state)
        if warm.seed_only or trajectory is None or warm.target is None or not reaches_goal(trajectory):
            return None
        x, y, *_ = trajectory.end_state
        if math.hypot(x - goal[0], y - goal[1]) > _PLAN_MISS:
            return None
        return trajectory.total_duration, warm.target, Seed(trajectory, trajectory.total_duration)

    def _least_time(self, state: State, goal: tuple[float, float]) -> float:
        """Return the least time to the goal [s] of a plan that reaches full speed on the way: the distance at full
        speed, plus what reaching full speed from the current one loses. A lower bound on any plan's time where the
        goal is farther than the run-up to full speed ((v_max^2 - v^2) / (2 a_v), 0.82 m from rest); nearer, it is
        above the fastest possible, by up to (v_max - v)^2 / (2 a_v v_max) at the goal itself (from rest 0.18 s at
        0.3 m, 0.49 s at 0.1 m, 1.17 s at the goal), which keeps a plan there as near the best sooner."""
        v_max = self.robot.v_max
        distance = max(math.hypot(*goal) - self.goal_tolerance, 0.0)
        return distance / v_max + (v_max - state[3]) ** 2 / (2.0 * self.robot.a_v * v_max)

    def _time_to_goal(self, trajectory: Trajectory, goal: tuple[float, float]) -> float:
        """Return the time [s] the trajectory takes to the goal, or for one that does not reach it, its duration
        and an estimate of the rest: the distance left at full speed and the turn left at full rate."""
        if reaches_goal(trajectory):
            return trajectory.total_duration
        x, y, theta, _, _ = trajectory.end_state
        turn = abs(math.remainder(math.atan2(goal[1] - y, goal[0] - x) - theta, 2.0 * math.pi))
        return (
            trajectory.total_duration
            + math.hypot(goal[0] - x, goal[1] - y) / self.robot.v_max
            + turn / self.robot.w_max
        )

    def _first_clear(self, candidates: Iterator[Seed], obstacles: ObstacleSet) -> Seed | None:
        """Return the first of a target's seeds (`generate_traj`'s, in increasing hold) that keeps clear, or its hold
        alone (`_clear_part`); None if none does.

        Every seed of a target drives the same approach and hold up to where its own hold ends, so one that comes
        within the safety gap before its hold ends (at a sample where every longer hold is, bit for bit, where it
        is) leaves no later seed clear: the search stops there."""
        for seed in candidates:
            clear, conflict = self._clear_part(seed, obstacles)
            if clear is not None:
                return clear
            if conflict < seed.committed - 1e-9:
                return None
        return None

    def _clear_part(self, seed: Seed, obstacles: ObstacleSet) -> tuple[Seed | None, float]:
        """Return the seed if it keeps clear; else, for a seed that holds its target to the horizon and keeps
        clear only until then (a static obstacle on its way to the goal), the hold alone; else None. And the time
        [s] of the seed's first conflict (`_conflict_time`; inf if it keeps clear)."""
        conflict = self._conflict_time(seed.trajectory, obstacles)
        if conflict == math.inf:
            return seed, conflict
        held = seed.held() if seed.committed >= self.horizon - 1e-9 else None
        return (held if held is not None and self._keeps_clear(held.trajectory, obstacles) else None), conflict

    def _keeps_clear(self, trajectory: Trajectory, obstacles: ObstacleSet) -> bool:
        """Return whether the trajectory keeps the safety gap to every moving obstacle of ``obstacles`` over the
        horizon, and to every static one all along, more sparsely past the horizon (a trajectory that does not reach
        the goal is checked up to the horizon); a trajectory that reaches the goal is checked only until it does.
        The planner passes the obstacles the robot could reach within the horizon (`ObstacleSet.reachable`): a wall
        farther off joins the checks as the robot nears it."""
        return self._conflict_time(trajectory, obstacles) == math.inf

    def _conflict_time(self, trajectory: Trajectory, obstacles: ObstacleSet) -> float:
        """Return when the trajectory fails `_keeps_clear` [s]: the first sample of `clearance_times` within the
        safety gap of a moving obstacle (within the horizon), or where it keeps clear of those, of a static one (a
        static conflict before a moving one is not looked for); inf where it keeps clear. A trajectory that neither
        reaches the goal nor lasts the horizon commits to nothing after it: it fails at its end."""
        ends_at_goal = reaches_goal(trajectory)
        if not ends_at_goal and trajectory.total_duration < self.horizon - 1e-9:
            return trajectory.total_duration
        until = trajectory.total_duration if ends_at_goal else self.horizon
        moving, standing = obstacles.moving_and_static
        # The moving obstacles' sample times are the first of the static ones'.
        times = clearance_times(until if len(standing) else min(until, self.horizon), self.horizon)
        points = trajectory.positions(times)
        within = int(np.searchsorted(times, self.horizon + 1e-9))
        for subset, count in ((moving, within), (standing, len(times))):
            if not len(subset):
                continue
            close = rollout_gaps(points[:count], times[:count], subset, self.robot.radius, cap=1.0) < self.safety
            if close.any():
                return float(times[int(np.argmax(close))])
        return math.inf

    def _optimized(
        self,
        target: Target,
        seed: Seed,
        goal: tuple[float, float],
        obstacles: ObstacleSet,
        warm_start: FloatArray | None,
    ) -> tuple[Trajectory, bool, _WarmStart]:
        """Return the optimised trajectory when the seed (of ``target``) reaches the goal and the optimiser
        succeeds (from ``warm_start``'s durations, if any), else the seed; whether it is the optimiser's; and the
        plan one period on that it leaves the next period (for the seed, marked ``seed_only``)."""
        if not (self.optimize_trajectory and seed.reaches_goal):
            return seed.trajectory, False, self._one_period_on(seed.trajectory, target, seed_only=True)
        result = optimize(
            seed.trajectory,
            goal,
            obstacles,
            self.robot,
            self.horizon,
            self.safety,
            warm_start=warm_start,
        )
        if not result.success:
            return seed.trajectory, False, self._one_period_on(seed.trajectory, target, seed_only=True)
        return result.trajectory, True, self._one_period_on(result.trajectory, target, seed_only=False)

    def _one_period_on(self, trajectory: Trajectory, target: Target, seed_only: bool) -> _WarmStart:
        """Return the plan ``trajectory`` (of ``target``) one period on, the next period starting dt later: its
        first stretches dt shorter."""
        durations = _durations(trajectory)
        elapsed = np.clip(self.dt - np.concatenate(([0.0], np.cumsum(durations)[:-1])), 0.0, durations)
        return _WarmStart(trajectory.stretches, durations - elapsed, target, seed_only=seed_only)

    def _fallback(
        self, dovs: DOVS, goal: tuple[float, float], state: State, obstacles: ObstacleSet
    ) -> tuple[str, tuple[float, float]]:
        """Return the fallback and its command: of the window velocities that the DOVS calls free, the one that
        brings the robot closest to the goal over a second, else the evasion that meets an obstacle latest
        (`_evade`). The window always holds the current velocity (made admissible), so it is never empty.

        The DOVS takes every obstacle on its line or arc; one whose predicted path is neither (a crowd agent, one
        turning back) and a crowd agent's stop (``crowd_stops``) are checked by the rollouts as well
        (``obstacles.unmodelled``): a window velocity is free of them where, held for the robot's stopping time from
        full speed and a margin (`planners.velocity_space.stopping_horizon`: the shield's default horizon; within
        the planner's), it keeps the safety gap to their predicted places (the margins included)."""
        v, w, free = dovs.dynamic_window(state[3], state[4], self.dt)
        if free.any():
            v, w = v[free], w[free]
            clear = np.ones(v.size, dtype=bool)
            if obstacles.unmodelled.any():
                targets = list(zip(v.tolist(), w.tolist(), strict=True))
                until = min(stopping_horizon(self.robot), self.horizon)
                times = clearance_times(until, self.horizon)
                gaps = self._held_rollouts(state, targets, obstacles.subset(obstacles.unmodelled), times)[2]
                clear = gaps.min(axis=1, initial=np.inf) >= self.safety
            if clear.any():
                x, y, _ = arc_rollout(v, w, np.array([_FALLBACK_LOOKAHEAD]))
                distance = np.where(clear, np.hypot(goal[0] - x[:, 0], goal[1] - y[:, 0]), np.inf)
                best = int(np.argmin(distance))
                return "window", (float(v[best]), float(w[best]))
        return "evade", self._evade(state, goal, obstacles)

    def _evade(self, state: State, goal: tuple[float, float], obstacles: ObstacleSet) -> tuple[float, float]:
        """Return the command of the evasion that meets the obstacles latest: of the velocities on a grid over the
        admissible set (`_EVASION_GRID`), each reached as fast as the wheels allow and then held, the one whose
        first contact within the horizon comes latest (by the rollouts, with the obstacles' predicted motion and
        margins and the stops of ``crowd_stops``), then latest with the predicted paths alone (no margins, no
        stops), then the one in contact with those the least time (from inside an obstacle: the best escape), the
        widest gap, the nearest the goal. Standing and slowing are candidates like any other: none is assumed safe.

        The margins grow with time, so where every velocity meets them as soon (an obstacle whose prediction has
        just failed, close by), they would count the velocity that drives through the obstacle, out of its
        margin soonest, as the least in contact: the predicted paths themselves decide instead."""
        times = clearance_times(self.horizon, self.horizon)
        commands, points, gaps = self._held_rollouts(state, self._evasion_targets, obstacles, times)
        exact = gaps
        if obstacles.spread.any() or np.isfinite(obstacles.until).any():
            exact = rollout_gaps(points, times, obstacles.without_margins(), self.robot.radius, cap=1.0)
        contact, exact_contact = first_contact_time(gaps, times), first_contact_time(exact, times)
        touching = np.sum(exact <= 0.0, axis=1)  # from inside an obstacle: the soonest out, and out the longest
        left = np.hypot(goal[0] - points[:, -1, 0], goal[1] - points[:, -1, 1])
        best = int(np.lexsort((left, -gaps.min(axis=1), touching, -exact_contact, -contact))[0])
        return commands[best]

    def _held_rollouts(
        self, state: State, targets: list[tuple[float, float]], obstacles: ObstacleSet, times: FloatArray
    ) -> tuple[list[tuple[float, float]], FloatArray, FloatArray]:
        """Return, for each target velocity (v [m/s], w [rad/s]) reached from ``state`` as fast as the wheels allow
        (one stretch of constant accelerations, using the whole of the wheels' acceleration) and then held to the
        horizon: its first period's command, its positions at ``times`` (K, T, 2) [m] and its gaps to the obstacles
        then (K, T) [m], by the rollouts (the obstacles' predicted motion and margins, capped at 1 m)."""
        robot = self.robot
        points = np.empty((len(targets), len(times), 2))
        commands = []
        for i, (v, w) in enumerate(targets):
            ramp = abs(v - state[3]) / robot.a_v + abs(w - state[4]) / robot.a_w
            stretches = [Stretch(StretchKind.ARC_UNIFORM, 0.0, 0.0, self.horizon)]
            if ramp > 1e-9:
                dv, dw = (v - state[3]) / ramp, (w - state[4]) / ramp
                stretches.insert(0, Stretch(StretchKind.ARC_ACCELERATED, dv, dw, ramp))
            trajectory = Trajectory(state, stretches)
            points[i] = trajectory.positions(times)
            commands.append(_command(trajectory, self.dt))
        return commands, points, rollout_gaps(points, times, obstacles, robot.radius, cap=1.0)


def _period_on(
    observation: Observation,
    estimates: Estimates | None,
    robot: DifferentialDriveRobot,
    dt: float,
    command: tuple[float, float],
) -> tuple[Observation, Estimates | None]:
    """Return the observation ``dt`` [s] on, in the frame of the pose that tracking ``command`` (v [m/s], w
    [rad/s]) leads to, and the estimates in that frame (None: None).

    Each obstacle moves as the planner predicts it: turning at its turn rate, its polygon about its pivot
    (`planners.rollout.turning_pivots`, of its bounding box's centre), or on its line; a departure (a disc turning
    back at a wall) comes a period sooner; a turning one's velocity is that of its new bounding box's centre about
    the same pivot. The velocity is the one the wheels reach. The estimates' centroids are left in the old frame:
    Table I does not read them.
    """
    v0, w0 = max(float(observation["velocity"][0]), 0.0), float(observation["velocity"][1])
    segments, reached = robot.track(v0, w0, *command, dt)
    x, y, theta = poses_along((0.0, 0.0, 0.0, v0, w0), segments, [dt])[0]
    real = np.asarray(observation["obstacle_mask"]) > 0.5
    polygons = np.asarray(observation["obstacles"], dtype=np.float64)[real]
    velocities = np.asarray(observation["obstacle_velocities"], dtype=np.float64)[real]
    turn_rates = np.asarray(observation.get("obstacle_turn_rates", np.zeros(len(real))), dtype=np.float64)[real]
    centres = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1))
    pivots = turning_pivots(centres, velocities, turn_rates)[:, None, :]
    turning = (turn_rates != 0.0)[:, None]
    angles = turn_rates * dt
    polygons = np.where(
        turning[:, :, None], pivots + _rotated(polygons - pivots, angles), polygons + velocities[:, None] * dt
    )
    polygons = _rotated(polygons - (x, y), -theta)
    velocities = _rotated(velocities, -theta)
    # A turning obstacle's velocity is that of its new box's centre, turning about the same pivot: the planner
    # finds the pivot again from them (a lopsided polygon's box centre moves within it as it turns).
    pivots = _rotated(pivots[:, 0] - (x, y), -theta)
    offsets = 0.5 * (polygons.min(axis=1) + polygons.max(axis=1)) - pivots
    velocities = np.where(turning, turn_rates[:, None] * np.stack([-offsets[:, 1], offsets[:, 0]], axis=1), velocities)
    ahead = dict(observation)
    ahead["velocity"] = np.array(reached, dtype=np.float32)
    ahead["goal"] = _rotated(np.asarray(observation["goal"], dtype=np.float64) - (x, y), -theta).astype(np.float32)
    ahead["obstacles"] = np.zeros_like(observation["obstacles"])
    ahead["obstacles"][real] = polygons
    ahead["obstacle_velocities"] = np.zeros_like(observation["obstacle_velocities"])
    ahead["obstacle_velocities"][real] = velocities
    if estimates is None:
        return ahead, None
    departures = estimates.departures.copy()
    departures[:, 0] -= dt
    departures[:, 1] -= theta
    preferred = _rotated(estimates.preferred_velocities, -theta)
    return ahead, estimates._replace(departures=departures, preferred_velocities=preferred)


def _rotated(points: FloatArray, angles: float | FloatArray) -> FloatArray:
    """Return ``points`` (..., 2) turned by ``angles`` [rad] about the origin (one angle, or one per leading row)."""
    angles = np.asarray(angles, dtype=np.float64).reshape(np.shape(angles) + (1,) * (points.ndim - 1 - np.ndim(angles)))
    c, s = np.cos(angles), np.sin(angles)
    return np.stack([c * points[..., 0] - s * points[..., 1], s * points[..., 0] + c * points[..., 1]], axis=-1)


def _evasion_targets(robot: DifferentialDriveRobot) -> list[tuple[float, float]]:
    """Return the evasion's target velocities (v [m/s], w [rad/s]): a grid of `_EVASION_GRID` speeds x turn rates
    over the robot's admissible set (its outer wheel within its top speed)."""
    n_v, n_w = _EVASION_GRID
    vv, ww = np.meshgrid(np.linspace(0.0, robot.v_max, n_v), np.linspace(-robot.w_max, robot.w_max, n_w))
    keep = np.asarray(robot.outer_wheel_speed(vv, ww)) <= robot.v_max * (1.0 + 1e-9)
    return list(zip(vv[keep].tolist(), ww[keep].tolist(), strict=True))


def _crowd_model(predict_crowds: bool | None) -> bool:
    """Return whether the planner predicts crowds: ``predict_crowds``, None meaning where RVO2 is installed."""
    if predict_crowds is False:
        return False
    try:
        require_pyrvo()
    except ImportError:
        if predict_crowds:
            raise
        warnings.warn(
            "DOVSPlanner: pyrvo is not installed, so obstacles that react are predicted on lines; "
            "pip install 'dovs-gym[crowd]' to predict them as a crowd",
            stacklevel=3,
        )
        return False
    return True


def _durations(trajectory: Trajectory) -> FloatArray:
    """Return the durations [s] of the trajectory's stretches."""
    return np.array([s.duration for s in trajectory.stretches])


def _turn_side(w: float) -> int:
    """Return the side a velocity turns to: +1 left, -1 right, 0 for (nearly) straight."""
    return 0 if abs(w) < _STRAIGHT else (1 if w > 0.0 else -1)


def _goal_alpha(goal: tuple[float, float], r_goal: float) -> float:
    """Return the ray angle [rad] to aim for: R_goal's, or turning on the spot toward a goal behind (alpha = 0
    turns left, w > 0)."""
    if goal[0] >= 0.0:
        return alpha_of_radius(r_goal)
    return 0.0 if goal[1] >= 0.0 else math.pi


def _command(trajectory: Trajectory, dt: float) -> tuple[float, float]:
    """Return the velocity (v [m/s], w [rad/s]) the trajectory has one period ahead."""
    _, _, _, v, w = trajectory.evaluate(min(dt, trajectory.total_duration))
    return max(float(v), 0.0), float(w)
