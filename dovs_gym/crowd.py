"""Reactive crowds: `CrowdMotion` obstacles driven by ORCA from the RVO2 library (PyPI ``pyrvo``, the ``crowd`` extra).

Each agent heads for its current goal at its preferred speed; RVO2's ORCA turns that preferred velocity into one
that avoids the other agents and the static obstacles (RVO2's polygonal obstacles, the scene's static polygons)
and, with ``robot_visible``, the robot (an agent whose velocity RVO2 is told and never changes). ORCA is stepped
once per control period, at its end, as CrowdNav steps it once per time step: every agent then holds the new
velocity for the whole next period, so within a substep it moves on a straight line, which the world's contact
check follows exactly. An agent within its own radius of its goal takes its next goal; after its last it stops.

The agents' parameters are RVO2's, named as RVO2 names them (`OrcaSettings`); an agent's radius is its shape's
farthest vertex from its reference point, and its ``max_speed`` its preferred speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dovs_gym.motion import CrowdMotion, MotionDriver

__all__ = [
    "CrowdDriver",
    "OrcaSettings",
    "add_agent",
    "add_polygons",
    "distinct_vertices",
    "new_simulator",
    "require_pyrvo",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class OrcaSettings:
    """RVO2's parameters shared by a scene's crowd agents (the defaults are CrowdNav's ORCA parameters).

    Attributes:
        neighbor_dist: how far an agent looks for other agents [m].
        max_neighbors: how many of them it takes into account.
        time_horizon: how far ahead it avoids other agents [s].
        time_horizon_obst: how far ahead it avoids static obstacles [s].
        robot_visible: whether the agents avoid the robot too (CrowdNav's tests: no).
        arrival_time: [s] an agent heads for its goal at its preferred speed, and from where it is nearer than
            that speed times ``arrival_time`` at its distance over ``arrival_time``: it slows onto its goal. 0
            (the default) slows it over its last period only; CrowdNav's humans (the ``circle_crossing``
            family) slow over 1 s, their last metre.
    """

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    time_horizon_obst: float = 5.0
    robot_visible: bool = False
    arrival_time: float = 0.0


def require_pyrvo(needed_by: str = "crowd motion") -> Any:
    """Return the ``pyrvo`` module, or raise a one-line error that names what needs it and the extra to install."""
    try:
        import pyrvo
    except ImportError as error:
        raise ImportError(
            f"{needed_by} needs RVO2's Python bindings: pip install 'dovs-gym[crowd]' (the pyrvo package)"
        ) from error
    return pyrvo


def new_simulator(settings: OrcaSettings, time_step: float) -> Any:
    """Return an empty RVO2 simulator stepping ``time_step`` [s] (its agents' parameters are given per agent)."""
    s = settings
    return require_pyrvo().RVOSimulator(
        time_step, s.neighbor_dist, s.max_neighbors, s.time_horizon, s.time_horizon_obst, 0.3, 1.0
    )


def add_agent(
    sim: Any,
    settings: OrcaSettings,
    position: Sequence[float] | FloatArray,
    radius: float,
    max_speed: float,
    velocity: Sequence[float] | FloatArray = (0.0, 0.0),
) -> int:
    """Add an agent of ``radius`` [m] and ``max_speed`` [m/s] at ``position`` [m] moving at ``velocity`` [m/s] to
    an RVO2 simulator, with the shared ``settings``; return its number."""
    s = settings
    agent: int = sim.add_agent(
        (float(position[0]), float(position[1])),
        s.neighbor_dist,
        s.max_neighbors,
        s.time_horizon,
        s.time_horizon_obst,
        float(radius),
        float(max_speed),
    )
    sim.set_agent_velocity(agent, (float(velocity[0]), float(velocity[1])))
    return agent


def add_polygons(sim: Any, polygons: Sequence[FloatArray]) -> None:
    """Add counter-clockwise polygons [m] to an RVO2 simulator as its obstacles (and build its obstacle tree)."""
    for polygon in polygons:
        sim.add_obstacle([(float(x), float(y)) for x, y in polygon])
    if len(polygons):
        sim.process_obstacles()


def distinct_vertices(polygon: FloatArray) -> FloatArray:
    """Return a padded polygon's vertices without the repeats of its last one (RVO2 wants each vertex once)."""
    keep = np.ones(len(polygon), dtype=bool)
    keep[1:] = np.any(np.diff(polygon, axis=0) != 0.0, axis=1)
    if len(polygon) > 1 and np.all(polygon[-1] == polygon[0]):
        keep[-1] = False
    return polygon[keep]


class CrowdDriver(MotionDriver):
    """Drives `CrowdMotion` obstacles with one RVO2 simulator (steady: they hold their velocities for a period).

    Args:
        indices: the world's indices of the agents.
        positions: (n, 2) their reference points at t = 0 [m].
        radii: (n,) their shapes' farthest vertices: their ORCA radii [m].
        motions: their motions.
        settings: RVO2's shared parameters.
        period: the control period, ORCA's time step [s].
        static_polygons: the scene's static obstacles, counter-clockwise vertices in the world frame [m].
        robot: the robot's radius [m] and (x, y) start, when the agents see it.
    """

    def __init__(
        self,
        indices: Sequence[int],
        positions: FloatArray,
        radii: FloatArray,
        motions: Sequence[CrowdMotion],
        settings: OrcaSettings,
        period: float,
        static_polygons: Sequence[FloatArray],
        robot: tuple[float, tuple[float, float]] | None,
    ) -> None:
        super().__init__(indices, positions, radii)
        self.steady = True
        most = max(len(m.goals) for m in motions)
        # (n, most, 2) each agent's goals in turn, padded with its last.
        self._goal_table = np.array([[*m.goals, *[m.goals[-1]] * (most - len(m.goals))] for m in motions], dtype=float)
        self._last_goal = np.array([len(m.goals) - 1 for m in motions], dtype=np.intp)
        self.goal_index = np.zeros(len(self.indices), dtype=np.intp)
        self.preferred_speeds = np.array([m.preferred_speed for m in motions], dtype=np.float64)
        self.settings = settings
        self._period = period
        self._static_polygons = [np.asarray(p, dtype=np.float64) for p in static_polygons]
        self._robot = robot
        self._sim = self._simulator()
        self._plan(None)

    def _simulator(self) -> Any:
        """Return a new RVO2 simulator of the agents where they are now, the robot's agent and the obstacles."""
        sim = new_simulator(self.settings, self._period)
        for position, velocity, radius, speed in zip(
            self.positions, self.velocities, self.radii, self.preferred_speeds, strict=True
        ):
            add_agent(sim, self.settings, position, radius, speed, velocity)
        self._robot_agent: int | None = None
        if self._robot is not None:
            radius, start = self._robot
            self._robot_agent = add_agent(sim, self.settings, start, radius, 0.0)
        add_polygons(sim, self._static_polygons)
        return sim

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        del state["_sim"]  # native: rebuilt on unpickling from the agents' positions and velocities
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._sim = self._simulator()

    @property
    def current_goals(self) -> FloatArray:
        """(n, 2) each agent's current goal [m]."""
        return self._goal_table[np.arange(len(self.indices)), self.goal_index]

    def _plan(self, robot_state: tuple[float, ...] | None) -> None:
        """Take each agent's next goal where it has reached its current one, and step ORCA once."""
        sim = self._sim
        # An agent within its radius of its goal takes the next (each goal list padded with its last goal).
        while True:
            offsets = self.current_goals - self.positions
            distances = np.hypot(offsets[:, 0], offsets[:, 1])
            advance = (distances <= self.radii) & (self.goal_index < self._last_goal)
            if not advance.any():
                break
            self.goal_index = self.goal_index + advance
        # Head for the goal at the preferred speed, slowing down onto it over the arrival time (at least a period,
        # so as not to overshoot it within one).
        speeds = np.minimum(self.preferred_speeds, distances / max(self.settings.arrival_time, sim.get_time_step()))
        preferred = offsets * np.divide(speeds, distances, out=np.zeros_like(speeds), where=distances > 1e-9)[:, None]
        for k, (position, velocity) in enumerate(zip(self.positions.tolist(), preferred.tolist(), strict=True)):
            sim.set_agent_position(k, position)
            sim.set_agent_pref_velocity(k, velocity)
        if self._robot_agent is not None and robot_state is not None:
            x, y, theta, v = robot_state[:4]
            robot_velocity = (v * math.cos(theta), v * math.sin(theta))
            sim.set_agent_position(self._robot_agent, (x, y))
            sim.set_agent_velocity(self._robot_agent, robot_velocity)
            sim.set_agent_pref_velocity(self._robot_agent, robot_velocity)
        sim.do_step()
        self.velocities[:] = [sim.get_agent_velocity(k).to_tuple() for k in range(len(self.indices))]

    def end_period(self, robot_state: tuple[float, ...]) -> None:
        self._plan(robot_state)

    def advance(self, h: float) -> None:
        self._substep = h
        self.positions += h * self.velocities
        self.time += h

    def trace(self, k: int, times: FloatArray) -> tuple[FloatArray, FloatArray]:
        start = self.positions[k] - self._substep * self.velocities[k]
        return start + times[:, None] * self.velocities[k], np.zeros(len(times))

    def point_speeds(self) -> FloatArray:
        return np.hypot(self.velocities[:, 0], self.velocities[:, 1])

    def speed_bound(self) -> float:
        # RVO2 keeps every agent's speed within its max_speed (up to its float32 arithmetic).
        return float(self.preferred_speeds.max(initial=0.0)) * (1.0 + 1e-5)
