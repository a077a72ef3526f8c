"""Tests of the compound trajectories of `planners.dovs.trajectories`."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from dovs_gym import kinematics
from planners.dovs import trajectories
from planners.dovs.trajectories import Stretch, StretchKind, Trajectory, propagate

Kind = StretchKind
START = (0.5, -1.0, 0.3, 0.4, 0.0)


def s1_trajectory() -> Trajectory:
    """Return an S1 trajectory Cl-C_ac-C_un-Cl-S whose last clothoid brings w back to 0 for the line."""
    w_after_cac = 0.5 + 0.3 * 1.0  # [rad/s]: Cl brings w to 0.5, C_ac adds 0.3 over 1 s
    return Trajectory(
        START,
        [
            Stretch(Kind.CLOTHOID, 0.0, 1.0, 0.5),
            Stretch(Kind.ARC_ACCELERATED, 0.2, 0.3, 1.0),
            Stretch(Kind.ARC_UNIFORM, 0.0, 0.0, 2.0),
            Stretch(Kind.CLOTHOID, 0.0, -w_after_cac / 0.6, 0.6),
            Stretch(Kind.STRAIGHT, 0.0, 0.0, 3.0),
        ],
    )


def s2_trajectory() -> Trajectory:
    """Return an S2 trajectory ACl-Cl-C_ac-C_un, with a long clothoid that turns w through 0."""
    return Trajectory(
        (0.0, 0.0, -2.0, 0.1, 1.2),
        [
            Stretch(Kind.ANTI_CLOTHOID, 0.3, 0.0, 1.5),
            Stretch(Kind.CLOTHOID, 0.0, -1.3, 2.0),
            Stretch(Kind.ARC_ACCELERATED, -0.1, 0.4, 1.2),
            Stretch(Kind.ARC_UNIFORM, 0.0, 0.0, 4.0),
        ],
    )


def integrate(trajectory: Trajectory, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the states (5, len(t)) along ``trajectory`` by one DOP853 integration of the piecewise system."""
    starts = trajectory.start_times
    dv = np.array([stretch.dv for stretch in trajectory.stretches])
    dw = np.array([stretch.dw for stretch in trajectory.stretches])

    def rhs(time: float, state: NDArray[np.float64]) -> NDArray[np.float64]:
        i = min(int(np.searchsorted(starts, time, side="right")) - 1, len(dv) - 1)
        _, _, theta, v, w = state
        return np.array([v * np.cos(theta), v * np.sin(theta), w, dv[i], dw[i]])

    # Steps no longer than the shortest stretch keep each acceleration switch inside one rejected step.
    max_step = float(np.min([stretch.duration for stretch in trajectory.stretches])) / 4.0
    solution = solve_ivp(
        rhs,
        (0.0, trajectory.total_duration),
        trajectory.start_states[0],
        method="DOP853",
        t_eval=t,
        rtol=1e-13,
        atol=1e-13,
        max_step=max_step,
    )
    assert solution.success
    return solution.y


def test_propagate_is_the_simulators() -> None:
    assert trajectories.propagate is kinematics.propagate


@pytest.mark.parametrize("build", [s1_trajectory, s2_trajectory])
def test_chained_stretches_match_one_integration(build: type[Trajectory]) -> None:
    trajectory = build()
    t = np.linspace(0.0, trajectory.total_duration, 97)
    np.testing.assert_allclose(np.array(trajectory.evaluate(t)), integrate(trajectory, t), rtol=0, atol=1e-9)


@pytest.mark.parametrize("build", [s1_trajectory, s2_trajectory])
def test_state_is_continuous_at_the_boundaries(build: type[Trajectory]) -> None:
    trajectory = build()
    boundaries = trajectory.start_times[1:-1]
    epsilon = 1e-7  # [s]
    before = np.array(trajectory.evaluate(boundaries - epsilon))
    after = np.array(trajectory.evaluate(boundaries + epsilon))
    # Over 2 epsilon the position moves at most 2 epsilon v, the velocities 2 epsilon |accelerations|.
    np.testing.assert_allclose(after, before, rtol=0, atol=4 * epsilon)
    at = np.array(trajectory.evaluate(boundaries))
    np.testing.assert_array_equal(at.T, trajectory.start_states[1:-1])


@pytest.mark.parametrize("build", [s1_trajectory, s2_trajectory])
def test_evaluate_at_the_boundaries_and_clamps(build: type[Trajectory]) -> None:
    trajectory = build()
    states = trajectory.start_states
    for i, stretch in enumerate(trajectory.stretches):
        end = propagate(*states[i], stretch.dv, stretch.dw, stretch.duration)
        np.testing.assert_allclose(np.array(end), states[i + 1], rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(np.array(trajectory.evaluate(-1.0)), states[0])
    np.testing.assert_array_equal(np.array(trajectory.evaluate(0.0)), states[0])
    np.testing.assert_array_equal(np.array(trajectory.evaluate(trajectory.total_duration)), states[-1])
    np.testing.assert_array_equal(np.array(trajectory.evaluate(trajectory.total_duration + 5.0)), states[-1])
    assert trajectory.end_state == tuple(states[-1])
    assert trajectory.total_duration == pytest.approx(sum(s.duration for s in trajectory.stretches), abs=1e-15)
    t = np.linspace(-1.0, trajectory.total_duration + 1.0, 12).reshape(3, 4)
    assert all(part.shape == (3, 4) for part in trajectory.evaluate(t))
    x, y, *_ = trajectory.evaluate(t.ravel())
    np.testing.assert_array_equal(trajectory.positions(t.ravel()), np.stack([x, y], axis=-1))


def test_s1_curvature_is_continuous_and_ends_straight() -> None:
    trajectory = s1_trajectory()
    t = np.linspace(0.0, trajectory.total_duration, 2001)
    kappa = trajectory.curvature(t)
    _, _, _, v, w = trajectory.evaluate(t)
    np.testing.assert_allclose(kappa, w / v, rtol=1e-15)
    # Sampled every ~3.5 ms, the curvature never jumps: the largest step is the slope times the spacing.
    assert np.max(np.abs(np.diff(kappa))) < 0.01
    boundaries = trajectory.start_times[1:-1]
    np.testing.assert_allclose(
        trajectory.curvature(boundaries + 1e-9), trajectory.curvature(boundaries - 1e-9), atol=1e-8
    )
    # The last clothoid brings w to 0: the final stretch is a straight line along the last heading.
    line = t[t >= trajectory.start_times[-2]]
    np.testing.assert_allclose(trajectory.curvature(line), 0.0, atol=1e-14)
    x, y, theta, *_ = trajectory.evaluate(line)
    np.testing.assert_allclose(theta, theta[0], atol=1e-14)
    heading = np.arctan2(np.diff(y), np.diff(x))
    np.testing.assert_allclose(heading, theta[0], atol=1e-9)


def test_curvature_at_rest() -> None:
    spin = Trajectory((0.0, 0.0, 0.0, 0.0, 0.5), [Stretch(Kind.ARC_UNIFORM, 0.0, 0.0, 1.0)])
    assert spin.curvature(0.5) == np.inf
    start = Trajectory((0.0, 0.0, 0.0, 0.0, 0.0), [Stretch(Kind.ARC_ACCELERATED, 0.2, -0.5, 1.0)])
    assert start.curvature(0.0) == pytest.approx(-2.5)
    assert start.curvature(0.5) == pytest.approx(-2.5)
    still = Trajectory((0.0, 0.0, 0.0, 0.0, 0.0), [Stretch(Kind.ARC_UNIFORM, 0.0, 0.0, 1.0)])
    assert still.curvature(0.3) == 0.0


def test_empty_trajectory_stays_at_its_start() -> None:
    trajectory = Trajectory(START, [])
    assert trajectory.total_duration == 0.0
    assert trajectory.end_state == START
    np.testing.assert_array_equal(np.array(trajectory.evaluate([0.0, 2.0])).T, [START, START])


def test_zero_duration_stretches_are_skipped() -> None:
    trajectory = Trajectory(START, [Stretch(Kind.CLOTHOID, 0.0, 1.0, 0.0), Stretch(Kind.ANTI_CLOTHOID, 0.1, 0.0, 1.0)])
    *_, v, w = trajectory.evaluate(0.5)
    assert (float(v), float(w)) == pytest.approx((0.45, 0.0))


@pytest.mark.parametrize(
    ("kind", "dv", "dw", "duration"),
    [
        (Kind.CLOTHOID, 0.1, 1.0, 1.0),
        (Kind.ANTI_CLOTHOID, 0.1, 1.0, 1.0),
        (Kind.ARC_UNIFORM, 0.0, 1.0, 1.0),
        (Kind.STRAIGHT, 0.1, 0.0, 1.0),
        (Kind.ARC_ACCELERATED, 0.1, 1.0, -1.0),
        (Kind.ARC_ACCELERATED, np.nan, 1.0, 1.0),
        (Kind.ARC_ACCELERATED, 0.1, np.inf, 1.0),
        (Kind.ARC_ACCELERATED, 0.1, 1.0, np.inf),
        ("Cl", 0.0, 1.0, 1.0),
    ],
)
def test_stretch_validation(kind: StretchKind, dv: float, dw: float, duration: float) -> None:
    with pytest.raises(ValueError, match=r"[Ss]tretch"):
        Stretch(kind, dv, dw, duration)


def test_stretch_accepts_finite_numbers_whose_sum_overflows() -> None:
    assert Stretch(Kind.ARC_ACCELERATED, 1e308, 1e308, 1.0).dv == 1e308


def test_trajectory_validation() -> None:
    with pytest.raises(ValueError, match="start"):
        Trajectory((0.0, 0.0, 0.0), [])
    with pytest.raises(ValueError, match="Stretch"):
        Trajectory(START, [(0.0, 1.0, 1.0)])  # type: ignore[list-item]
