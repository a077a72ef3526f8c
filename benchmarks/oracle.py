"""A full-knowledge oracle: the fastest plan a beam search over the robot's commands finds, knowing every
obstacle's future, beside a planner's times on the same seeds.

Obstacles on lines and arcs (turning back at walls or not), along waypoints, and ORCA crowds that do not see the
robot all move as they would whatever the robot does, so their future is computed once per episode: a probe world
of the scene with the robot out of the way runs the episode's periods and records every obstacle's pose at each
period's end. Between those instants a pose is interpolated linearly (position and shape angle): exact for lines
and crowd agents, within a few millimetres for the arcs.

The search (docs/evaluation.md, "The full-knowledge oracle"): every policy named (``--policies``) runs the seed
first, and each successful episode guides the search. A beam search in space-time: every control period, from every
state of the beam (x, y, theta, v, w), each of ``COMMANDS`` (v, w) and two that turn to face the goal is tracked
under the wheels' limits exactly as the env tracks it (`DifferentialDriveRobot.track`); a child is kept if the
robot's disc stays ``--margin`` clear of every obstacle at the period's substep instants and midpoints; of the
children, one per cell of (x, y, heading, speed) is kept, and the ``beam`` best by an estimate of the time left,
spread over regions of the plane so that the beam does not collapse into one place. The guides' states join the beam
every period whatever their rank, and the search stops at the fastest guide's arrival, which it cannot beat later.
Two rankings take turns over up to ``--passes`` passes, each guided also by the fastest plan so far: a space-time
field (`TimeField`: a point moving a cell a period among the obstacles' grown futures, computed backwards from the
goal) with the turn left, and at least the straight line's time at v_max plus what reaching v_max loses. Then dashes
for the goal from every state of the best plan replace its tail where they are faster. The best plan's commands are
replayed in the env itself from ``reset(seed)``: the oracle's time is the replay's, and a replay that does not
succeed counts as unsolved. Its time is a feasible plan's, an upper bound on the best possible, so a policy's ratio
to it is a lower bound on that policy's gap to the best possible.

    python benchmarks/oracle.py --scenario crossing --n-obstacles 12 --seeds 0 20 --beam 120 [--margin 0.005] \
        [--json results/oracle/crossing-12.json]
    python benchmarks/oracle.py --combine results/oracle/crossing-12_*.json   # the fastest of several runs per seed

On crossing-12, seeds 0-19, beam 120 (`results/oracle/crossing-12_best.md`): all 20 solved, the oracle faster than
the DOVS planner on 18 of 20; the planners' times over the oracle's, median: DOVS 1.016, DWA 1.110, VO 1.098, ORCA
1.110.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import dovs_gym
from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.evaluation import make_policy
from dovs_gym.geometry import PolygonEdges, point_polygon_distance, point_turned_polygon_distances
from dovs_gym.geometry import turned_polygons as rotate_polygons
from dovs_gym.robot import DifferentialDriveRobot, State, poses_along
from dovs_gym.scenarios import Scene
from dovs_gym.world import World

FloatArray = NDArray[np.float64]

MARGIN = 0.02
"""The clearance the search keeps [m], the allowance for interpolating the obstacles between periods."""


def commands(robot: DifferentialDriveRobot) -> list[tuple[float, float]]:
    """Return the commands (v [m/s], w [rad/s]) the search tries each period: 5 speeds by 9 turn rates."""
    speeds = np.linspace(0.0, robot.v_max, 5)
    turns = robot.w_max * np.array([-0.6, -0.3, -0.15, -0.05, 0.0, 0.05, 0.15, 0.3, 0.6])
    return [(float(v), float(w)) for v in speeds for w in turns]


@dataclass(frozen=True)
class Futures:
    """Every obstacle's pose at each period's end, for the episode's periods.

    Attributes:
        positions: (K + 1, N, 2) reference points at t = 0, dt, 2 dt, ... [m].
        angles: (K + 1, N) shape angles [rad].
        local: (N, V, 2) the shapes around their reference points [m]; ``edges`` their edges.
    """

    positions: FloatArray
    angles: FloatArray
    local: FloatArray
    edges: PolygonEdges

    def at(self, t: float, dt: float) -> tuple[FloatArray, FloatArray]:
        """Return the positions (N, 2) and angles (N,) at time ``t`` [s], interpolated between periods."""
        k = min(int(t / dt), len(self.positions) - 2)
        fraction = t / dt - k
        positions = (1.0 - fraction) * self.positions[k] + fraction * self.positions[k + 1]
        return positions, (1.0 - fraction) * self.angles[k] + fraction * self.angles[k + 1]


def futures(env: DynamicObstaclesEnv, periods: int) -> Futures:
    """Return the obstacles' futures of the env's current episode: a probe world of its scene, the robot parked
    far away (crowds here never see the robot), run for ``periods`` control periods."""
    world = env.world
    assert world is not None
    far = (1e6, 1e6, 0.0)
    probe = World(replace(world.scene, start=far), env.robot, env.dt, env.substeps, env.goal_radius)
    positions, angles = [probe.obstacle_positions().copy()], [probe.angles.copy()]
    for _ in range(periods):
        probe.step(0.0, 0.0)
        positions.append(probe.obstacle_positions().copy())
        angles.append(probe.angles.copy())
    return Futures(np.array(positions), np.array(angles), probe.local_vertices, PolygonEdges.of(probe.local_vertices))


Action = tuple[float, float]
"""An env action in [-1, 1]^2, as the float32 values the env receives."""


@dataclass(frozen=True)
class Node:
    """A state of the search at a period's end, with the actions that led there."""

    state: State
    plan: tuple[Action, ...]


@dataclass(frozen=True)
class Guide:
    """A policy's successful episode: its actions, the robot's state after each, and its time to the goal [s]."""

    policy: str
    actions: tuple[Action, ...]
    states: tuple[State, ...]
    time: float


def guide(env: gym.Env, seed: int, policy: str) -> tuple[str, Guide | None]:
    """Return the outcome of ``policy``'s episode of ``seed`` and the episode as a guide for the search (None if
    it does not reach the goal)."""
    planner = make_policy(policy, env)
    observation, _ = env.reset(seed=seed)
    world = env.unwrapped.world  # type: ignore[attr-defined]
    actions, states = [], []
    while True:
        action, _ = planner.predict(observation, episode_start=np.array([not actions]), deterministic=True)
        action = np.asarray(action, dtype=np.float32)
        observation, _, terminated, truncated, info = env.step(action)
        actions.append((float(action[0]), float(action[1])))
        states.append(world.state)
        if terminated or truncated:
            break
    if info["is_success"]:
        return "success", Guide(policy, tuple(actions), tuple(states), float(info["time"]))
    return ("collision" if info["collision"] else "timeout"), None


def follow(
    env: gym.Env, seed: int, name: str, plan: Sequence[Action], options: dict[str, Any] | None = None
) -> Guide | None:
    """Return a plan's episode of ``seed`` (reset with ``options``) as a guide, its actions replayed in the env;
    None if it does not reach the goal."""
    env.reset(seed=seed, options=options)
    world = env.unwrapped.world  # type: ignore[attr-defined]
    states = []
    for i, action in enumerate(plan):
        *_, terminated, truncated, info = env.step(np.array(action, dtype=np.float32))
        states.append(world.state)
        if terminated or truncated:
            done = info["is_success"] and i == len(plan) - 1
            return Guide(name, tuple(plan), tuple(states), float(info["time"])) if done else None
    return None


def search(
    env: DynamicObstaclesEnv,
    future: Futures,
    space: SpaceTime,
    beam: int,
    limit_periods: int,
    guides: Sequence[Guide] = (),
    straight: bool = False,
) -> tuple[Action, ...] | None:
    """Return the actions of the fastest plan the beam search finds to the goal of the env's episode, or None.

    The guides' states join the beam at every period whatever its ranking (they are known to be feasible), so
    that the search branches off them; it stops at the end of the fastest guide's last period, which it cannot
    beat later. The beam is ranked by the time field's estimate of the time left, plus the turn to face the goal;
    with ``straight``, the estimate is at least the straight line's at v_max (the field's diagonal moves are
    as fast as its straight ones), plus the time lost accelerating to v_max. The two rankings find different
    plans (neither is the better on every seed).
    """
    world = env.world
    assert world is not None
    robot, dt, goal = env.robot, env.dt, np.array(world.scene.goal)
    field = TimeField.of(space, robot, dt)
    fixed = [_exact(robot, robot.command_to_action(*command)) for command in commands(robot)]
    # The instants of a period at which contact is checked: every half substep; the goal, as the env does, at the
    # substeps' ends (the odd ones).
    checks = [dt * (i + 1) / (2 * env.substeps) for i in range(2 * env.substeps)]
    if guides:
        limit_periods = min(limit_periods, min(len(g.actions) for g in guides))
    frontier = [Node(world.state, ())]
    for period in range(limit_periods):
        t0 = period * dt
        children: dict[tuple[int, ...], tuple[float, Node]] = {}
        arrivals: list[tuple[int, Node]] = []
        obstacles = [future.at(t0 + c, dt) for c in checks]
        for node in frontier:
            v, w = node.state[3], node.state[4]
            for action, command in [*fixed, *_toward_goal(robot, node.state, goal, dt)]:
                segments, (v_end, w_end) = robot.track(v, w, *command, dt)
                poses = poses_along(node.state, segments, checks)
                arrived = _arrival(poses, obstacles, future, robot.radius + MARGIN, goal, env.goal_radius)
                if arrived is None:
                    continue
                child = Node((*poses[-1], v_end, w_end), (*node.plan, action))
                if arrived < len(checks):
                    arrivals.append((arrived, child))
                    continue
                cell = _cell(child.state)
                score = field.time_left(child.state, period + 1)
                if straight:
                    score = max(score, (math.dist(child.state[:2], goal) - env.goal_radius) / robot.v_max)
                    score += (robot.v_max - v_end) ** 2 / (2.0 * robot.a_v * robot.v_max)  # lost accelerating
                score += _catch_up(child.state, goal, robot)
                if cell not in children or score < children[cell][0]:
                    children[cell] = (score, child)
        if arrivals:
            return min(arrivals, key=lambda item: item[0])[1].plan
        frontier = _diverse(sorted(children.values(), key=lambda item: item[0]), beam)
        frontier += [Node(g.states[period], g.actions[: period + 1]) for g in guides if period < len(g.actions) - 1]
        if not frontier:
            return None
    return None


def rush(
    env: DynamicObstaclesEnv, future: Futures, start: Node, period: int, limit_periods: int, aim: float, speed: float
) -> Node | None:
    """Return the plan that follows ``start``'s with a dash for the goal: each period the command that turns to
    face a point ``aim`` [m] to the left of the goal (its offset shrinking as the robot nears) at ``speed`` [m/s];
    None where the dash meets an obstacle or runs out of time."""
    world = env.world
    assert world is not None
    robot, dt, goal = env.robot, env.dt, np.array(world.scene.goal)
    checks = [dt * (i + 1) / (2 * env.substeps) for i in range(2 * env.substeps)]
    node = start
    for k in range(period, limit_periods):
        x, y, theta, v, w = node.state
        ahead = goal - np.array([x, y])
        distance = float(np.hypot(*ahead))
        left = np.array([-ahead[1], ahead[0]]) / max(distance, 1e-9)
        target = goal + min(aim, 0.5 * distance) * left
        error = math.remainder(math.atan2(target[1] - y, target[0] - x) - theta, 2 * math.pi)
        action, command = _exact(robot, robot.command_to_action(speed, max(-robot.w_max, min(robot.w_max, error / dt))))
        segments, (v_end, w_end) = robot.track(v, w, *command, dt)
        poses = poses_along(node.state, segments, checks)
        obstacles = [future.at(k * dt + c, dt) for c in checks]
        arrived = _arrival(poses, obstacles, future, robot.radius + MARGIN, goal, env.goal_radius)
        if arrived is None:
            return None
        node = Node((*poses[-1], v_end, w_end), (*node.plan, action))
        if arrived < len(checks):
            return node
    return None


RUSH_AIMS = (0.0, -0.5, 0.5, -1.0, 1.0)
"""The offsets [m] to the left of the goal that the dashes of `improve` aim at."""


def improve(env: gym.Env, seed: int, future: Futures, best: Guide, limit_periods: int) -> Guide:
    """Return the fastest of ``best`` and the plans that follow it for some periods and then dash for the goal
    (`rush`, at v_max and at 0.85 v_max, at each of `RUSH_AIMS`), replayed in the env; again from each new best,
    until none is faster."""
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, DynamicObstaclesEnv)
    robot = unwrapped.robot
    while True:
        found = None
        env.reset(seed=seed)
        start = unwrapped.world.state  # type: ignore[union-attr]
        states = (start, *best.states)
        for k in range(len(best.actions)):
            node = Node(states[k], best.actions[:k])
            for aim in RUSH_AIMS:
                for speed in (robot.v_max, 0.85 * robot.v_max):
                    dash = rush(unwrapped, future, node, k, min(limit_periods, len(best.actions)), aim, speed)
                    if dash is not None and (found is None or len(dash.plan) < len(found.plan)):
                        found = dash
        replayed = follow(env, seed, "search", found.plan) if found is not None else None
        if replayed is None or replayed.time >= best.time:
            return best
        best = replayed


def _exact(robot: DifferentialDriveRobot, action: NDArray[np.float32]) -> tuple[Action, tuple[float, float]]:
    """Return an action with the command the env makes of it (the float32 action's, not the float64 wish)."""
    return (float(action[0]), float(action[1])), robot.action_to_command(action)


def _toward_goal(
    robot: DifferentialDriveRobot, state: State, goal: FloatArray, dt: float
) -> list[tuple[Action, tuple[float, float]]]:
    """Return the commands that turn to face the goal within a period, at full and three-quarter speed: the last
    approach, which the fixed commands' turn rates only roughly follow."""
    x, y, theta, _, _ = state
    error = math.remainder(math.atan2(goal[1] - y, goal[0] - x) - theta, 2 * math.pi)
    w = max(-robot.w_max, min(robot.w_max, error / dt))
    return [_exact(robot, robot.command_to_action(v, w)) for v in (robot.v_max, 0.75 * robot.v_max)]


def _arrival(
    poses: list[tuple[float, float, float]],
    obstacles: list[tuple[FloatArray, FloatArray]],
    future: Futures,
    reach: float,
    goal: FloatArray,
    goal_radius: float,
) -> int | None:
    """Return None if the robot comes within ``reach`` [m] of an obstacle at one of the instants before it reaches
    the goal; else the index of the instant it reaches the goal, ``len(poses)`` where it does not this period."""
    for i, (pose, (positions, angles)) in enumerate(zip(poses, obstacles, strict=True)):
        point = np.array(pose[:2])
        gaps = point_turned_polygon_distances(
            point, positions, angles, future.local, future.edges.vectors, future.edges.inverse_length_sq
        )
        if gaps.size and gaps.min() <= reach:
            return None
        if i % 2 == 1 and math.hypot(*(goal - point)) <= goal_radius - 1e-6:
            return i
    return len(poses)


def _diverse(ranked: list[tuple[float, Node]], beam: int, per_region: int = 3) -> list[Node]:
    """Return up to ``beam`` of the ranked nodes, best first, but at most ``per_region`` from each region (0.5 m
    and 45 degrees) until every region has had its turn: a beam of the greedy best alone collapses into one place
    that the obstacles then close."""
    chosen: list[Node] = []
    taken: dict[tuple[int, int, int], int] = {}
    rest: list[Node] = []
    for _, node in ranked:
        x, y, theta, _, _ = node.state
        region = (math.floor(x / 0.5), math.floor(y / 0.5), round(math.remainder(theta, 2 * math.pi) / (math.pi / 4)))
        if taken.get(region, 0) < per_region:
            taken[region] = taken.get(region, 0) + 1
            chosen.append(node)
        else:
            rest.append(node)
        if len(chosen) == beam:
            return chosen
    return (chosen + rest)[:beam]


def _cell(state: State) -> tuple[int, ...]:
    """Return the cell of a state: 5 cm, 10 degrees and 0.1 m/s."""
    x, y, theta, v, _ = state
    return (
        round(x / 0.05),
        round(y / 0.05),
        round(math.remainder(theta, 2 * math.pi) / math.radians(10)),
        round(v / 0.1),
    )


def _catch_up(state: State, goal: FloatArray, robot: DifferentialDriveRobot) -> float:
    """Return the time [s] the robot loses to a point facing the goal: turning toward the goal at w_max (a
    penalty for the speed below v_max, tried too, made the beam collapse onto fast states the obstacles close)."""
    x, y, theta, _, _ = state
    turn = abs(math.remainder(math.atan2(goal[1] - y, goal[0] - x) - theta, 2 * math.pi)) / robot.w_max
    return turn


@dataclass(frozen=True)
class SpaceTime:
    """The plane around the start and the goal in cells of v_max dt (the farthest the robot moves in a period),
    with every cell centre's gap to the obstacles at every period's end.

    Attributes:
        origin: the (x, y) of cell (0, 0) [m]; ``cell`` the cells' size [m].
        gaps: (K + 1, nx, ny) the gap from each cell's centre to the nearest obstacle at t = 0, dt, ... [m].
        goal: (nx, ny) the cells that hold a point within the goal radius.
        start: the start's cell (i, j).
    """

    origin: tuple[float, float]
    cell: float
    gaps: NDArray[np.float32]
    goal: NDArray[np.bool_]
    start: tuple[int, int]

    @classmethod
    def of(
        cls, future: Futures, scene: Scene, robot: DifferentialDriveRobot, dt: float, goal_radius: float
    ) -> SpaceTime:
        cell = robot.v_max * dt
        (sx, sy, _), (gx, gy) = scene.start, scene.goal
        lo = (min(sx, gx) - 3.0, min(sy, gy) - 3.0)
        xs = np.arange(lo[0], max(sx, gx) + 3.0 + cell, cell)
        ys = np.arange(lo[1], max(sy, gy) + 3.0 + cell, cell)
        points = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 1, 2)
        shape = (len(xs), len(ys))
        gaps = np.full((len(future.positions), *shape), np.inf, dtype=np.float32)
        for k in range(len(future.positions)) if len(future.local) else ():
            turned = rotate_polygons(future.local, future.angles[k]) + future.positions[k][:, None, :]
            gaps[k] = point_polygon_distance(points, turned[None]).min(axis=1).reshape(shape)
        half_diagonal = cell / math.sqrt(2.0)
        goal = (np.hypot(points[:, 0, 0] - gx, points[:, 0, 1] - gy) <= goal_radius + half_diagonal).reshape(shape)
        start = (round((sx - lo[0]) / cell), round((sy - lo[1]) / cell))
        return cls(lo, cell, gaps, goal, start)

    def index(self, x: float, y: float) -> tuple[int, int] | None:
        """Return the cell (i, j) of a point [m], None outside the grid."""
        i, j = round((x - self.origin[0]) / self.cell), round((y - self.origin[1]) / self.cell)
        return (i, j) if 0 <= i < self.gaps.shape[1] and 0 <= j < self.gaps.shape[2] else None


def _neighbourhood(grid: NDArray[np.generic], reduce: Callable[..., NDArray[np.generic]], edge: object) -> NDArray:
    """Return each cell's ``reduce`` (np.minimum, np.logical_or) over itself and its eight neighbours, the cells
    beyond the grid's edge taken as ``edge``."""
    padded = np.pad(grid, 1, constant_values=edge)
    nx, ny = grid.shape
    out = grid.copy()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            out = reduce(out, padded[1 + dx : 1 + dx + nx, 1 + dy : 1 + dy + ny])
    return out


@dataclass(frozen=True)
class TimeField:
    """The least time to the goal from every cell of the plane at every period, for a point that moves one cell (or
    one diagonal cell) a period among the obstacles' futures, each grown by the robot's radius: the search's
    obstacle-aware estimate of the time left, so that its beam keeps the states from which the goal can be
    reached soon, not those merely near it.

    Attributes:
        space: the cells and the obstacles' gaps (`SpaceTime`).
        periods: (K + 1, nx, ny) the periods left to the goal from each cell at each period (a large number
            where the goal cannot be reached).
        dt: the control period [s].
    """

    space: SpaceTime
    periods: NDArray[np.int32]
    dt: float

    @classmethod
    def of(cls, space: SpaceTime, robot: DifferentialDriveRobot, dt: float) -> TimeField:
        far = np.int32(1_000_000)
        periods = np.full(space.gaps.shape, far, dtype=np.int32)
        periods[-1][space.goal] = 0
        for k in range(len(periods) - 2, -1, -1):
            step = np.minimum(_neighbourhood(periods[k + 1], np.minimum, far) + 1, far)
            periods[k] = np.where(space.goal, 0, np.where(space.gaps[k + 1] <= robot.radius, far, step))
        return cls(space, periods, dt)

    def time_left(self, state: State, period: int) -> float:
        """Return the estimated time [s] from the state's position at ``period`` to the goal."""
        cell = self.space.index(state[0], state[1])
        if cell is None:
            return 1e6
        return float(self.periods[min(period, len(self.periods) - 1), *cell]) * self.dt


def doomed(space: SpaceTime, robot: DifferentialDriveRobot) -> bool:
    """Return True where no plan of the robot avoids contact until it reaches the goal or the time runs out: a
    proof, on a relaxation of the robot. At every period's end its disc must be clear of the obstacles; a cell is
    counted blocked only where its whole square is (its centre's gap at most the radius less half the cell's
    diagonal); in a period the robot moves to a neighbouring cell at most (it moves v_max dt at most), in any
    direction, without its wheels' limits; contact between periods' ends is not looked for; beyond the grid every
    cell counts as safe. If even so no sequence of cells from the start stays clear to the last period or to a goal
    cell, the robot cannot."""
    free = space.gaps > robot.radius - space.cell / math.sqrt(2.0)
    alive = free[-1]
    for k in range(len(free) - 2, -1, -1):
        alive = free[k] & (space.goal | _neighbourhood(alive, np.logical_or, True))
    return not bool(alive[space.start])


@dataclass(frozen=True)
class SeedResult:
    """The oracle on one seed.

    Attributes:
        seed: the episode's seed.
        time: the oracle's time to the goal [s] (NaN: no plan found), the fastest of the search's replayed plan
            and the guides'; ``by`` which one it was (``"search"`` or a policy's name).
        doomed: proved that no plan avoids contact (`doomed`).
        outcomes: each policy's outcome; ``times`` the time of each that reached the goal [s].
    """

    seed: int
    time: float
    by: str
    doomed: bool
    outcomes: dict[str, str]
    times: dict[str, float]


def solve(env: gym.Env, seed: int, beam: int, policies: Sequence[str], passes: int = 4) -> SeedResult:
    """Return the oracle's result on ``seed``: the policies' episodes, then passes of the search guided by them and
    by the fastest plan so far, the two rankings in turn, until a pass finds nothing faster (or ``passes``)."""
    outcomes, guides = {}, []
    for policy in policies:
        outcomes[policy], found = guide(env, seed, policy)
        guides += [found] if found is not None else []
    policy_times = {g.policy: g.time for g in guides}
    env.reset(seed=seed)
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, DynamicObstaclesEnv) and unwrapped.world is not None
    limit = unwrapped.max_episode_steps
    future = futures(unwrapped, limit + 1)
    space = SpaceTime.of(future, unwrapped.world.scene, unwrapped.robot, unwrapped.dt, unwrapped.goal_radius)
    best = min(guides, key=lambda g: g.time, default=None)
    for attempt in range(passes):
        env.reset(seed=seed)
        plan = search(unwrapped, future, space, beam, limit, guides, straight=attempt % 2 == 0)
        found = follow(env, seed, "search", plan) if plan is not None else None
        if found is None or (best is not None and found.time >= best.time):
            if attempt > 0:
                break
            continue
        best = found
        guides = [*guides, found]
    if best is not None:
        best = improve(env, seed, future, best, limit)
    time_ = best.time if best is not None else math.nan
    by = best.policy if best is not None else "search"
    return SeedResult(seed, time_, by, doomed(space, unwrapped.robot), outcomes, policy_times)


def report(results: Sequence[SeedResult], policies: Sequence[str]) -> str:
    """Return the markdown table of each policy's time over the oracle's, paired per seed, and its success among
    the seeds not proved doomed."""
    solved = [r for r in results if math.isfinite(r.time)]
    survivable = [r for r in results if not r.doomed]
    lines = [
        f"{len(results)} seeds: the oracle solved {len(solved)}, proved {len(results) - len(survivable)} doomed "
        f"(no plan avoids contact); the search itself beat every policy on {sum(r.by == 'search' for r in solved)}.",
        "",
        "| policy | success | success, survivable seeds | both solved | policy / oracle, median | mean | "
        "oracle faster on |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for policy in policies:
        ratios = np.array([r.times[policy] / r.time for r in solved if policy in r.times])
        success = np.mean([r.outcomes[policy] == "success" for r in results])
        kept = np.mean([r.outcomes[policy] == "success" for r in survivable]) if survivable else math.nan
        if len(ratios):
            paired = f"{len(ratios)} | {np.median(ratios):.3f} | {ratios.mean():.3f} | {np.mean(ratios > 1 + 1e-9):.0%}"
        else:
            paired = "0 | - | - | -"
        lines.append(f"| {policy} | {success:.0%} | {kept:.0%} | {paired} |")
    return "\n".join(lines)


def combined(paths: Sequence[str]) -> list[SeedResult]:
    """Return, per seed, the fastest of the results of several runs' JSON files (each a feasible plan, replayed),
    with every run's policy outcomes; a seed is doomed if any run proved it so."""
    best: dict[int, SeedResult] = {}
    worlds = set()
    for path in paths:
        with open(path) as f:
            document = json.load(f)
        worlds.add(json.dumps([document["scenario"], document["n_obstacles"], document["env_kwargs"]], sort_keys=True))
        if len(worlds) > 1:
            raise SystemExit(f"--combine: {path} holds another world's seeds than {paths[0]}")
        for row in document["results"]:
            new = SeedResult(**row)
            old = best.get(new.seed)
            if old is None:
                best[new.seed] = new
                continue
            faster = new if math.isfinite(new.time) and not new.time >= old.time else old
            best[new.seed] = replace(
                faster,
                doomed=old.doomed or new.doomed,
                outcomes={**old.outcomes, **new.outcomes},
                times={**old.times, **new.times},
            )
    return [best[seed] for seed in sorted(best)]


def main() -> None:
    global MARGIN
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="crossing")
    parser.add_argument("--n-obstacles", type=int, default=12)
    parser.add_argument("--seeds", type=int, nargs=2, default=(0, 12), metavar=("FIRST", "END"))
    parser.add_argument("--beam", type=int, default=160)
    parser.add_argument("--passes", type=int, default=4, help="search passes at most")
    parser.add_argument("--margin", type=float, default=MARGIN, help="the clearance the search keeps [m]")
    parser.add_argument("--policies", nargs="*", default=["dovs", "dwa", "vo", "orca"], help="guides, and compared")
    parser.add_argument("--env-kwargs", default="{}", help="more arguments of the env, as JSON")
    parser.add_argument("--json", help="write every seed's result here")
    parser.add_argument("--combine", nargs="+", metavar="JSON", help="report the fastest of these runs per seed")
    args = parser.parse_args()
    if args.combine:
        results = combined(args.combine)
        ran = {policy for result in results for policy in result.outcomes}
        print(report(results, [p for p in args.policies if p in ran] + sorted(ran - set(args.policies))))
        return
    MARGIN = args.margin
    env_kwargs = json.loads(args.env_kwargs)
    env = gym.make(dovs_gym.ENV_ID, scenario=args.scenario, n_obstacles=args.n_obstacles, **env_kwargs)
    results = []
    for seed in range(*args.seeds):
        started = time.perf_counter()
        results.append(solve(env, seed, args.beam, args.policies, args.passes))
        r = results[-1]
        print(f"seed {seed}: {r.time:.2f} s by {r.by}, doomed {r.doomed}, {time.perf_counter() - started:.0f} s")
        if args.json:
            document = {"scenario": args.scenario, "n_obstacles": args.n_obstacles, "env_kwargs": env_kwargs}
            document |= {"beam": args.beam, "margin": args.margin, "results": [asdict(r) for r in results]}
            with open(args.json, "w") as f:
                json.dump(document, f, indent=1)
    print()
    print(report(results, args.policies))


if __name__ == "__main__":
    main()
