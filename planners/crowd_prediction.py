"""The paths of obstacles that react to each other, predicted by simulating them as an ORCA crowd (RVO2).

An obstacle whose velocity keeps changing in ways that no line or arc explains (the tracker's reactive ones,
`planners.tracking.Estimates.reactive`) is taken to be an agent that avoids the others as ORCA does, as the
crowds of CrowdNav and of this env do: heading at its preferred velocity, it turns and slows for the other agents,
and speeds up again once past them. Its path over the horizon
is that of an RVO2 simulation of every obstacle in view, stepped once per control period as the env steps its
crowds. The other moving obstacles are agents too, but held to their lines or arcs (the reactive ones avoid them;
they avoid nobody); the static ones are RVO2 obstacles. The robot is not in the simulation: agents that do not see
it (CrowdNav's test) are the ones that can hit it, and a prediction that has them give way to it would be
optimistic where they do not.

The preferred velocity is what the observation lacks. ORCA makes an agent's new velocity from where the agents are,
how they moved over the last period and its own preferred velocity, so the preferred velocity is estimated by
running ORCA's step backwards (`preferred_velocities`): of the velocities within 90 degrees of the agent's heading,
at its top speed, at a walking speed or at its speed now, the one whose ORCA step gives the velocity observed. Where
an agent's constraints leave several that do (any preferred velocity beyond the constraint it moves along gives the
same step), the one nearest the last estimate and the walking speed is taken: an agent heads for a goal, its
preference turns slowly, and an agent seen only while slowed has not shown how fast it would go.

What the simulation cannot know (each agent's true goal and parameters) is left to the margins that the tracker's
velocity errors set (`planners.rollout.prediction_spread`). RVO2's parameters are CrowdNav's (`OrcaSettings`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dovs_gym.crowd import OrcaSettings, add_agent, add_polygons, distinct_vertices, new_simulator
from dovs_gym.geometry import rotate
from planners.orca_program import OrcaLines, orca_lines
from planners.rollout import ObstacleSet, PredictedPaths

__all__ = ["Preferences", "crowd_paths", "held_paths", "preferred_velocities"]

FloatArray = NDArray[np.float64]

CANDIDATE_TURNS = np.radians(np.arange(-90.0, 90.1, 7.5))
"""The preferred velocities tried for an agent: its heading turned by these [rad]."""

WALKING_SPEED = 1.0
"""The speed [m/s] an agent is taken to prefer at least while it is slowed (CrowdNav's humans': a brisk walk): an
agent that has only been seen slowed has not shown its preferred speed."""

PRIOR_WEIGHT = 0.1
"""What turning a preferred velocity from its last estimate costs beside the step's velocity error [(m/s)^2 / rad^2]."""

SLOW_WEIGHT = 0.5
"""What each (m/s)^2 that a preferred speed falls short of the walking speed costs beside the step's velocity error
(below 1, so that an agent that walks free and slower than `WALKING_SPEED` keeps its own speed)."""


class Preferences(NamedTuple):
    """What running ORCA's step backwards finds (`preferred_velocities`).

    Attributes:
        velocities: ``(N, 2)`` each agent's preferred velocity [m/s].
        expected: ``(N, 2)`` the velocity [m/s] that ORCA's step from the prior preferred velocities gives: the crowd
            model's prediction, a period ago, of the velocity now (where estimated; else the velocity now).
    """

    velocities: FloatArray
    expected: FloatArray


def preferred_velocities(
    centres: FloatArray,
    radii: FloatArray,
    last_velocities: FloatArray,
    velocities: FloatArray,
    speeds: FloatArray,
    priors: FloatArray,
    estimate: NDArray[np.bool_],
    dt: float,
    settings: OrcaSettings | None = None,
    fixed: tuple[NDArray[np.bool_], FloatArray] | None = None,
) -> Preferences:
    """Return the preferred velocities [m/s] of the agents where ``estimate`` (their ``velocities`` elsewhere), by
    ORCA's step run backwards, and what the ``priors`` [m/s] (the last estimates) predicted.

    For each, the candidates are its heading turned by `CANDIDATE_TURNS`, at its top speed ``speeds`` [m/s], at
    `WALKING_SPEED` (where that is faster) and at its speed now (it slows for a goal, say); the one chosen is the
    one whose ORCA step from ``centres`` [m] and ``last_velocities`` [m/s] (every agent's, ``radii`` [m] its radius)
    comes nearest to its velocity now, where turning from its prior costs `PRIOR_WEIGHT` and falling short of the
    walking speed `SLOW_WEIGHT`.

    Of an agent's step, only its last part, a linear program over its ORCA lines, reads its preferred velocity: one
    RVO2 step gives every agent's lines, and each candidate costs one program (`planners.orca_program`, RVO2's
    own, bit for bit). Agents that stand (zero last velocity and velocity) are in the step like the others, but for
    those of ``fixed`` (a mask, and every obstacle's polygon ``(N, V, 2)`` [m]: the static obstacles), which are in
    it as RVO2's polygon obstacles, as the env's crowd and `crowd_paths` have them.
    """
    preferred, expected = np.array(velocities, dtype=np.float64), np.array(velocities, dtype=np.float64)
    rows = np.flatnonzero(estimate)
    if not rows.size:
        return Preferences(preferred, expected)
    walking = np.maximum(speeds, WALKING_SPEED)
    lines = _orca_lines(
        centres, radii, np.maximum(walking, np.hypot(*velocities.T)), last_velocities, rows, dt, settings, fixed
    )
    agents = np.arange(len(rows))
    expected[rows] = lines.velocities(agents, priors[rows])
    headings = np.arctan2(velocities[rows, 1], velocities[rows, 0])
    turns = headings[None, :] + CANDIDATE_TURNS[:, None]  # (J, R)
    levels = np.stack([speeds[rows], walking[rows], np.hypot(*velocities[rows].T)])  # (L, R)
    directions = np.stack([np.cos(turns), np.sin(turns)], axis=-1)  # (J, R, 2)
    candidates = levels[None, :, :, None] * directions[:, None, :, :]  # (J, L, R, 2)
    steps = lines.velocities(np.broadcast_to(agents, candidates.shape[:-1]).ravel(), candidates.reshape(-1, 2))
    steps = steps.reshape(candidates.shape)
    miss = np.sum((steps - velocities[rows]) ** 2, axis=-1)  # (J, L, R)
    prior = np.arctan2(priors[rows, 1], priors[rows, 0])
    turn_from_prior = np.remainder(turns - prior + math.pi, 2.0 * math.pi) - math.pi  # (J, R)
    cost = miss + PRIOR_WEIGHT * turn_from_prior[:, None, :] ** 2 + SLOW_WEIGHT * (walking[rows] - levels[None]) ** 2
    j, level = np.divmod(np.argmin(cost.reshape(-1, len(rows)), axis=0), len(levels))
    columns = np.arange(len(rows))
    chosen = turns[j, columns] + _vertex_offset(cost[:, level, columns], j) * (CANDIDATE_TURNS[1] - CANDIDATE_TURNS[0])
    preferred[rows] = levels[level, columns, None] * np.stack([np.cos(chosen), np.sin(chosen)], axis=1)
    return Preferences(preferred, expected)


def _vertex_offset(cost: FloatArray, best: NDArray[np.intp]) -> FloatArray:
    """Return, for each column of ``cost`` (J, R) and its least row ``best`` (R,), where between its neighbours the
    parabola through the three has its vertex, in rows from ``best`` (within half a row; 0 at the grid's ends or
    where the parabola does not open upward)."""
    inner = (best > 0) & (best < len(cost) - 1)
    j = np.clip(best, 1, len(cost) - 2)
    columns = np.arange(cost.shape[1])
    left, mid, right = cost[j - 1, columns], cost[j, columns], cost[j + 1, columns]
    curvature = left - 2.0 * mid + right
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = np.where(inner & (curvature > 0.0), 0.5 * (left - right) / curvature, 0.0)
    return np.clip(offset, -0.5, 0.5)


def _orca_lines(
    centres: FloatArray,
    radii: FloatArray,
    max_speeds: FloatArray,
    last_velocities: FloatArray,
    rows: NDArray[np.intp],
    dt: float,
    settings: OrcaSettings | None,
    fixed: tuple[NDArray[np.bool_], FloatArray] | None = None,
) -> OrcaLines:
    """Return the ORCA lines of the ``rows`` agents in a step of every agent from where they are (``centres`` [m],
    ``radii`` [m]) and how they last moved (``last_velocities`` [m/s]), each at its top speed ``max_speeds`` [m/s],
    the ``fixed`` ones (a mask and the polygons, `preferred_velocities`) RVO2's polygon obstacles instead: what fixes
    the rows' step for any preferred velocities (`planners.orca_program`)."""
    settings = settings if settings is not None else OrcaSettings()
    sim = new_simulator(settings, dt)
    walls = np.zeros(len(centres), dtype=bool) if fixed is None else fixed[0]
    agents = {
        k: add_agent(sim, settings, centres[k], radii[k], max_speeds[k], last_velocities[k])
        for k in np.flatnonzero(~walls).tolist()
    }
    if fixed is not None and walls.any():
        add_polygons(sim, [distinct_vertices(polygon) for polygon in fixed[1][walls]])
    sim.do_step()
    return orca_lines(sim, [agents[k] for k in rows.tolist()], max_speeds[rows].tolist())


def held_paths(obstacles: ObstacleSet, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the centres ``(N, T, 2)`` [m] of the obstacles at ``times`` [s] along their lines or arcs (their
    `ObstacleSet` prediction), and their velocities ``(N, T, 2)`` [m/s] then."""
    turn = obstacles.turn_rates[:, None] * times[None, :]
    shape = (len(obstacles), len(times), 2)
    velocities = rotate(np.broadcast_to(obstacles.velocities[:, None, :], shape), turn)
    # A turning one turns rigidly about its pivot (the pivot is 0, unused, where it does not turn).
    arcs = obstacles.pivots[:, None, :] + rotate(
        np.broadcast_to((obstacles.centres - obstacles.pivots)[:, None], shape), turn
    )
    lines = obstacles.centres[:, None, :] + times[None, :, None] * obstacles.velocities[:, None, :]
    return np.where((obstacles.turn_rates != 0.0)[:, None, None], arcs, lines), velocities


def crowd_paths(
    obstacles: ObstacleSet,
    preferred_velocities: FloatArray,
    reactive: NDArray[np.bool_],
    dt: float,
    horizon: float,
    settings: OrcaSettings | None = None,
) -> PredictedPaths:
    """Return the paths of the reactive obstacles over ``horizon`` [s], sampled every ``dt`` [s] (the control
    period, the crowd's step), from an RVO2 simulation of all of them (see the module's docstring).

    Args:
        obstacles: the obstacles now (their centres are the agents', their bounding radii the agents' radii).
        preferred_velocities: ``(N, 2)`` the velocity each one prefers [m/s] (its top speed the larger of that
            velocity's and its own).
        reactive: ``(N,)`` the ones to simulate; the others keep to their lines or arcs.
        dt: the control period [s].
        horizon: how far ahead to predict [s].
        settings: RVO2's parameters (None: CrowdNav's).
    """
    n = len(obstacles)
    reactive = np.asarray(reactive, dtype=bool)
    if not reactive.any():
        return PredictedPaths.none(n)
    times = PredictedPaths.sample_times(dt, horizon)
    steps = len(times)
    held, held_velocities = held_paths(obstacles, times)
    moving = reactive | np.any(obstacles.velocities != 0.0, axis=1)
    settings = settings if settings is not None else OrcaSettings()
    sim = new_simulator(settings, dt)
    # Each agent starts one period on: the velocity observed now is the one it holds over the first period.
    start = obstacles.centres + dt * obstacles.velocities
    agents = {}
    for k in np.flatnonzero(moving).tolist():
        speed = max(float(np.hypot(*preferred_velocities[k])), float(np.hypot(*obstacles.velocities[k])))
        agents[k] = add_agent(sim, settings, start[k], obstacles.radii[k], speed, obstacles.velocities[k])
    add_polygons(sim, [distinct_vertices(polygon) for polygon in obstacles.polygons[~moving]])
    centres = held.copy()
    centres[reactive, 1] = start[reactive]
    for step in range(1, steps - 1):
        for k, agent in agents.items():
            if reactive[k]:
                preferred = (float(preferred_velocities[k, 0]), float(preferred_velocities[k, 1]))
                sim.set_agent_pref_velocity(agent, preferred)
            else:  # held to its line or arc
                sim.set_agent_position(agent, (float(held[k, step, 0]), float(held[k, step, 1])))
                sim.set_agent_velocity(agent, (float(held_velocities[k, step, 0]), float(held_velocities[k, step, 1])))
        sim.do_step()
        for k in np.flatnonzero(reactive).tolist():
            centres[k, step + 1] = sim.get_agent_position(agents[k]).to_tuple()
    return PredictedPaths(centres - obstacles.centres[:, None, :], dt, reactive)
