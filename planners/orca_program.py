"""ORCA's last step, compiled: the velocity an agent takes, given its ORCA half-planes, for many preferred velocities.

RVO2 makes an agent's new velocity in two parts (``Agent::computeNewVelocity``): the half-planes of velocities
that keep clear of each neighbour and obstacle for its time horizon (its ORCA lines), built from where the agents
are and how they move, and a linear program that picks, within those half-planes and its top speed, the velocity
nearest its preferred one (``linearProgram2``; where no velocity keeps every half-plane, ``linearProgram3`` takes
the one that violates the agents' least, keeping the obstacles'). Only the program reads the preferred velocity. So
the velocities of many candidate preferences (`planners.crowd_prediction.preferred_velocities` runs ORCA's step
backwards by trying many) need one RVO2 step for the lines (``get_agent_orca_line``) and one program each.

The programs are RVO2's (``Agent.cc``), operation for operation in single precision as RVO2 computes: the
velocities are RVO2's own, bit for bit (`tests/planners/test_orca_program.py`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["OrcaLines", "orca_lines"]

Float32Array = NDArray[np.float32]

_EPSILON = np.float32(1e-5)
"""RVO2's ``RVO_EPSILON``: lines this near to parallel are taken as parallel."""


@dataclass(frozen=True)
class OrcaLines:
    """The ORCA lines of some agents of an RVO2 simulation after a step, and the new velocities they give.

    Attributes:
        directions: ``(K, 2)`` every line's direction, the agents' lines one after another (float32, RVO2's).
        points: ``(K, 2)`` a point of each line [m/s]; the velocities allowed are those to the line's left.
        starts: ``(A + 1,)`` where each agent's lines start among them (the last entry: K).
        obstacle_lines: ``(A,)`` how many of each agent's lines, its first, are the static obstacles'.
        max_speeds: ``(A,)`` each agent's top speed [m/s] (float32).
    """

    directions: Float32Array
    points: Float32Array
    starts: NDArray[np.intp]
    obstacle_lines: NDArray[np.intp]
    max_speeds: Float32Array

    def velocities(self, agents: NDArray[np.intp], preferred: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return ``(Q, 2)`` the new velocity [m/s] of agent ``agents[q]`` (an index among these agents) for the
        preferred velocity ``preferred[q]`` [m/s] (rounded to single precision, as RVO2 takes it)."""
        result = _new_velocities(
            self.directions,
            self.points,
            self.starts,
            self.obstacle_lines,
            self.max_speeds,
            np.asarray(agents, dtype=np.intp),
            np.asarray(preferred, dtype=np.float32).reshape(-1, 2),
        )
        return result.astype(np.float64)


def orca_lines(sim: Any, agents: list[int], max_speeds: list[float]) -> OrcaLines:
    """Return the ORCA lines of the ``agents`` of an RVO2 simulator ``sim`` after its last ``do_step``, with their
    top speeds ``max_speeds`` [m/s] (each agent's lines: one per obstacle edge it does not already keep clear of,
    then one per neighbouring agent)."""
    directions: list[tuple[float, float]] = []
    points: list[tuple[float, float]] = []
    starts, obstacle_lines = [0], []
    for agent in agents:
        count = sim.get_agent_num_orca_lines(agent)
        for k in range(count):
            direction, point = sim.get_agent_orca_line(agent, k)
            directions.append(direction)
            points.append(point)
        starts.append(starts[-1] + count)
        obstacle_lines.append(count - sim.get_agent_num_agent_neighbors(agent))
    return OrcaLines(
        np.array(directions, dtype=np.float32).reshape(-1, 2),
        np.array(points, dtype=np.float32).reshape(-1, 2),
        np.array(starts, dtype=np.intp),
        np.array(obstacle_lines, dtype=np.intp),
        np.array(max_speeds, dtype=np.float32),
    )


@numba.njit(cache=True)
def _new_velocities(
    directions: Float32Array,
    points: Float32Array,
    starts: NDArray[np.intp],
    obstacle_lines: NDArray[np.intp],
    max_speeds: Float32Array,
    agents: NDArray[np.intp],
    preferred: Float32Array,
) -> Float32Array:  # pragma: no cover - compiled
    """Return ``(Q, 2)`` RVO2's new velocity of each query's agent for its preferred velocity (see `OrcaLines`)."""
    result = np.empty((len(agents), 2), dtype=np.float32)
    for q in range(len(agents)):
        a = agents[q]
        d = directions[starts[a] : starts[a + 1]]
        p = points[starts[a] : starts[a + 1]]
        fail, x, y = _program2(d, p, len(d), max_speeds[a], preferred[q, 0], preferred[q, 1], False)
        if fail < len(d):
            x, y = _program3(d, p, obstacle_lines[a], fail, max_speeds[a], x, y)
        result[q, 0], result[q, 1] = x, y
    return result


@numba.njit(cache=True)
def _program1(
    d: Float32Array,
    p: Float32Array,
    line: int,
    radius: np.float32,
    opt_x: np.float32,
    opt_y: np.float32,
    direction_opt: bool,
) -> tuple[bool, np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2's ``linearProgram1``: the best velocity on line ``line`` within the speed circle and lines before it
    (success, x, y)."""
    zero = np.float32(0.0)
    dot = p[line, 0] * d[line, 0] + p[line, 1] * d[line, 1]
    discriminant = dot * dot + radius * radius - (p[line, 0] * p[line, 0] + p[line, 1] * p[line, 1])
    if discriminant < zero:
        return False, zero, zero
    root = np.sqrt(discriminant)
    t_left = -dot - root
    t_right = -dot + root
    for i in range(line):
        denominator = d[line, 0] * d[i, 1] - d[line, 1] * d[i, 0]
        numerator = d[i, 0] * (p[line, 1] - p[i, 1]) - d[i, 1] * (p[line, 0] - p[i, 0])
        if np.fabs(denominator) <= _EPSILON:
            if numerator < zero:
                return False, zero, zero
            continue
        t = numerator / denominator
        if denominator >= zero:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False, zero, zero
    if direction_opt:
        t = t_right if opt_x * d[line, 0] + opt_y * d[line, 1] > zero else t_left
    else:
        t = d[line, 0] * (opt_x - p[line, 0]) + d[line, 1] * (opt_y - p[line, 1])
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    return True, p[line, 0] + t * d[line, 0], p[line, 1] + t * d[line, 1]


@numba.njit(cache=True)
def _program2(
    d: Float32Array,
    p: Float32Array,
    count: int,
    radius: np.float32,
    opt_x: np.float32,
    opt_y: np.float32,
    direction_opt: bool,
) -> tuple[int, np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2's ``linearProgram2`` over the first ``count`` lines: (the line it fails on, or ``count``; x, y). Where
    it fails, the result is the one before that line."""
    if direction_opt:
        x, y = opt_x * radius, opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        inverse = np.float32(1.0) / np.sqrt(opt_x * opt_x + opt_y * opt_y)
        x, y = opt_x * inverse * radius, opt_y * inverse * radius
    else:
        x, y = opt_x, opt_y
    for i in range(count):
        if d[i, 0] * (p[i, 1] - y) - d[i, 1] * (p[i, 0] - x) > np.float32(0.0):
            ok, new_x, new_y = _program1(d, p, i, radius, opt_x, opt_y, direction_opt)
            if not ok:
                return i, x, y
            x, y = new_x, new_y
    return count, x, y


@numba.njit(cache=True)
def _program3(
    d: Float32Array,
    p: Float32Array,
    obstacle_lines: int,
    begin: int,
    radius: np.float32,
    x: np.float32,
    y: np.float32,
) -> tuple[np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2's ``linearProgram3``: from the line ``begin`` on, the velocity that violates the agents' lines least
    while keeping the obstacles' (x, y)."""
    half = np.float32(0.5)
    distance = np.float32(0.0)
    projected_d = np.empty_like(d)
    projected_p = np.empty_like(p)
    projected_d[:obstacle_lines] = d[:obstacle_lines]
    projected_p[:obstacle_lines] = p[:obstacle_lines]
    for i in range(begin, len(d)):
        if d[i, 0] * (p[i, 1] - y) - d[i, 1] * (p[i, 0] - x) <= distance:
            continue
        count = obstacle_lines
        for j in range(obstacle_lines, i):
            determinant = d[i, 0] * d[j, 1] - d[i, 1] * d[j, 0]
            if np.fabs(determinant) <= _EPSILON:
                if d[i, 0] * d[j, 0] + d[i, 1] * d[j, 1] > np.float32(0.0):
                    continue
                point_x, point_y = half * (p[i, 0] + p[j, 0]), half * (p[i, 1] + p[j, 1])
            else:
                s = (d[j, 0] * (p[i, 1] - p[j, 1]) - d[j, 1] * (p[i, 0] - p[j, 0])) / determinant
                point_x, point_y = p[i, 0] + s * d[i, 0], p[i, 1] + s * d[i, 1]
            dx, dy = d[j, 0] - d[i, 0], d[j, 1] - d[i, 1]
            inverse = np.float32(1.0) / np.sqrt(dx * dx + dy * dy)
            projected_d[count, 0], projected_d[count, 1] = dx * inverse, dy * inverse
            projected_p[count, 0], projected_p[count, 1] = point_x, point_y
            count += 1
        fail, new_x, new_y = _program2(projected_d, projected_p, count, radius, -d[i, 1], d[i, 0], True)
        if fail >= count:
            x, y = new_x, new_y
        distance = d[i, 0] * (p[i, 1] - y) - d[i, 1] * (p[i, 0] - x)
    return x, y
