"""ORCA's linear programs, compiled, against RVO2's own step: the same velocities, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from planners import orca_program
from planners.orca_program import orca_lines

pytest.importorskip("pyrvo")


@pytest.mark.parametrize("crowded", [False, True])
def test_the_programs_give_rvo2s_velocities(crowded: bool) -> None:
    """Agents among each other and a static obstacle, some overlapping where ``crowded`` (so that no velocity keeps
    every line and the third program decides): for random preferred velocities, the velocities of one RVO2 step,
    exactly."""
    from dovs_gym.crowd import OrcaSettings, add_agent, add_polygons, new_simulator

    rng = np.random.default_rng(11 + crowded)
    settings, dt = OrcaSettings(), 0.25
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    infeasible = total = 0
    for scene in range(40):
        n = int(rng.integers(2, 13))
        spread = 1.2 if crowded else 4.0
        centres, velocities = rng.uniform(-spread, spread, (n, 2)), rng.uniform(-1.0, 1.0, (n, 2))
        radii, speeds = rng.uniform(0.2, 0.5, n), rng.uniform(0.5, 1.5, n)
        sim = new_simulator(settings, dt)
        agents = [add_agent(sim, settings, *row) for row in zip(centres, radii, speeds, velocities, strict=True)]
        add_polygons(sim, [square + rng.uniform(-3.0, 3.0, 2)] if scene % 2 else [])
        sim.do_step()
        lines = orca_lines(sim, agents, speeds.tolist())
        for _ in range(5):
            preferred = rng.uniform(-2.0, 2.0, (n, 2))
            for agent, centre, velocity, prefer in zip(agents, centres, velocities, preferred, strict=True):
                sim.set_agent_position(agent, tuple(centre))
                sim.set_agent_velocity(agent, tuple(velocity))
                sim.set_agent_pref_velocity(agent, tuple(prefer))
            sim.do_step()
            stepped = np.array([sim.get_agent_velocity(agent).to_tuple() for agent in agents])
            assert np.array_equal(lines.velocities(np.arange(n), preferred), stepped)
        for a in range(n):
            start, end = lines.starts[a], lines.starts[a + 1]
            fail, *_ = orca_program._program2(
                lines.directions[start:end],
                lines.points[start:end],
                end - start,
                lines.max_speeds[a],
                np.float32(0.0),
                np.float32(1.0),
                False,
            )
            infeasible += fail < end - start
            total += 1
    # The crowded scenes reach the third program (no velocity keeps every line), the others mostly do not.
    assert (infeasible > total // 4) if crowded else (infeasible < total // 4), (infeasible, total)


def test_no_lines_leave_the_preferred_velocity_within_the_top_speed() -> None:
    """An agent alone keeps its preferred velocity, or that velocity's direction at its top speed."""
    lines = orca_program.OrcaLines(
        np.zeros((0, 2), np.float32),
        np.zeros((0, 2), np.float32),
        np.array([0, 0, 0]),
        np.array([0, 0]),
        np.array([1.0, 1.0], np.float32),
    )
    velocities = lines.velocities(np.array([0, 1]), np.array([[0.5, 0.25], [3.0, 4.0]]))
    assert np.allclose(velocities, [[0.5, 0.25], [0.6, 0.8]])
