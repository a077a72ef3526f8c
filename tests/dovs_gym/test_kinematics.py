"""Tests of `dovs_gym.kinematics.propagate` against numerical integration, exact cases and symmetries."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from dovs_gym.kinematics import (
    _FRESNEL_TAILS,
    _fresnel_tails,
    chain_ends,
    chains_into,
    evaluate_table,
    fresnel_tail_table,
    propagate,
    propagate_chain,
    propagate_chain_at,
    propagate_scalar,
)

TOLERANCE = 1e-9  # [m], [rad]

Motion = dict[str, NDArray[np.float64]]


def integrate(motion: Motion) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the positions (x, y) [m] of many motions at their times, by one DOP853 integration of all.

    Each motion runs in the normalised time s = u / t in [0, 1], so all of them end together.
    """
    theta, v, w, dv, dw, t = (motion[k] for k in ("theta", "v", "w", "dv", "dw", "t"))

    def rhs(s: float, _: NDArray[np.float64]) -> NDArray[np.float64]:
        u = s * t
        heading = theta + (w + 0.5 * dw * u) * u
        speed = t * (v + dv * u)
        return np.concatenate((speed * np.cos(heading), speed * np.sin(heading)))

    start = np.concatenate((motion["x"], motion["y"]))
    solution = solve_ivp(rhs, (0.0, 1.0), start, method="DOP853", rtol=1e-13, atol=1e-13)
    assert solution.success
    end = solution.y[:, -1]
    return end[: len(t)], end[len(t) :]


def random_motion(rng: np.random.Generator, count: int, **fixed: NDArray[np.float64] | float) -> Motion:
    """Return ``count`` random motions in the robot's ranges, with the arguments in ``fixed`` imposed."""
    motion = {
        "x": rng.uniform(-5.0, 5.0, count),
        "y": rng.uniform(-5.0, 5.0, count),
        "theta": rng.uniform(-np.pi, np.pi, count),
        "v": rng.uniform(0.0, 1.0, count),
        "w": rng.uniform(-3.2, 3.2, count),
        "dv": rng.uniform(-0.5, 0.5, count),
        "dw": rng.uniform(-2.0, 2.0, count),
        "t": 30.0 * rng.uniform(0.0, 1.0, count) ** 2,
    }
    for key, value in fixed.items():
        motion[key] = np.broadcast_to(np.asarray(value, dtype=np.float64), (count,)).copy()
    return motion


def position_error(motion: Motion) -> float:
    """Return the largest distance [m] between `propagate` and the numerical integration over ``motion``."""
    x, y, *_ = propagate(**motion)
    x_ref, y_ref = integrate(motion)
    return float(np.max(np.hypot(x - x_ref, y - y_ref)))


def _signs(rng: np.random.Generator, count: int) -> NDArray[np.float64]:
    return rng.choice([-1.0, 1.0], count)


def _regimes() -> dict[str, Motion]:
    """Return named sets of motions: the paper's kinds of stretch and every seam between the closed forms."""
    rng = np.random.default_rng(20240611)
    n = 200
    regimes = {
        "general (C_ac)": random_motion(rng, n),
        "clothoid (Cl)": random_motion(rng, n, dv=0.0),
        "anti-clothoid (ACl)": random_motion(rng, n, dw=0.0),
        "uniform arc (C_un)": random_motion(rng, n, dv=0.0, dw=0.0),
        "straight line (S)": random_motion(rng, n, w=0.0, dw=0.0),
        "w = 0": random_motion(rng, n, w=0.0),
        "v = 0": random_motion(rng, n, v=0.0),
        "v = 0, w = 0": random_motion(rng, n, v=0.0, w=0.0),
        "tiny w": random_motion(rng, n, w=_signs(rng, n) * 10.0 ** rng.uniform(-14, -2, n)),
        "tiny w, dw = 0": random_motion(rng, n, w=_signs(rng, n) * 10.0 ** rng.uniform(-14, -2, n), dw=0.0),
        "tiny t": random_motion(rng, n, t=10.0 ** rng.uniform(-12, -1, n)),
        "short t (one env step)": random_motion(rng, n, t=rng.uniform(0.0, 0.2, n)),
    }
    for scale in (1e-12, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2):
        dw = _signs(rng, n) * scale * rng.uniform(0.5, 2.0, n)
        regimes[f"dw ~ +-{scale:g}"] = random_motion(rng, n, dw=dw)
    # The seam between the series in q = dw t^2 / 2 and the Fresnel form, at q = 0.05.
    t = 30.0 * rng.uniform(0.05, 1.0, n)
    regimes["|q| near 0.05"] = random_motion(rng, n, t=t, dw=_signs(rng, n) * 0.1 * rng.uniform(0.9, 1.1, n) / t**2)
    # The seam of the arc moments at |w t| = 1, with a small dw.
    regimes["|w t| near 1"] = random_motion(
        rng, n, t=t, w=_signs(rng, n) * rng.uniform(0.9, 1.1, n) / t, dw=rng.uniform(-1e-4, 1e-4, n)
    )
    # The seam of the Fresnel tails' two interpolants at |xi0| = |w0| / sqrt(pi |dw|) = 2, and |xi0| near 6.
    for seam in (2.0, 6.0):
        dw = rng.uniform(-0.3, 0.3, n)
        regimes[f"|xi| near {seam:g}"] = random_motion(
            rng, n, dw=dw, w=_signs(rng, n) * seam * np.sqrt(np.pi * np.abs(dw)) * rng.uniform(0.8, 1.2, n)
        )
    # w changes sign during the stretch: the Fresnel form passes the vertex of theta(t).
    dw = _signs(rng, n) * rng.uniform(0.01, 2.0, n)
    regimes["w through 0"] = random_motion(rng, n, dw=dw, w=-dw * t * rng.uniform(0.0, 1.0, n), t=t)
    return regimes


REGIMES = _regimes()


@pytest.mark.parametrize("name", list(REGIMES))
def test_position_matches_numerical_integration(name: str) -> None:
    assert position_error(REGIMES[name]) < TOLERANCE


def test_heading_and_velocities_are_the_polynomials() -> None:
    motion = REGIMES["general (C_ac)"]
    _, _, theta, v, w = propagate(**motion)
    t = motion["t"]
    np.testing.assert_array_equal(v, motion["v"] + motion["dv"] * t)
    np.testing.assert_array_equal(w, motion["w"] + motion["dw"] * t)
    np.testing.assert_allclose(theta, motion["theta"] + motion["w"] * t + 0.5 * motion["dw"] * t**2, atol=1e-12)


def test_zero_time_returns_the_initial_state() -> None:
    motion = random_motion(np.random.default_rng(1), 200, t=0.0)
    state = propagate(**motion)
    for value, key in zip(state, ("x", "y", "theta", "v", "w"), strict=True):
        np.testing.assert_array_equal(value, motion[key])


def test_straight_line_is_exact() -> None:
    t = np.linspace(0.0, 5.0, 11)
    x, y, theta, v, w = propagate(1.0, -2.0, 0.7, 0.4, 0.0, 0.1, 0.0, t)
    distance = 0.4 * t + 0.05 * t**2
    np.testing.assert_allclose(x, 1.0 + distance * np.cos(0.7), atol=1e-14)
    np.testing.assert_allclose(y, -2.0 + distance * np.sin(0.7), atol=1e-14)
    np.testing.assert_array_equal(theta, 0.7)
    np.testing.assert_array_equal(w, 0.0)
    np.testing.assert_allclose(v, 0.4 + 0.1 * t, atol=1e-15)


@pytest.mark.parametrize("w", [-2.5, -0.3, 1e-3, 0.8, 3.2])
def test_uniform_arc_is_a_circle(w: float) -> None:
    t = np.linspace(0.0, 20.0, 41)
    x0, y0, theta0, v0 = 0.5, 1.5, -1.0, 0.6
    x, y, *_ = propagate(x0, y0, theta0, v0, w, 0.0, 0.0, t)
    radius = v0 / w
    np.testing.assert_allclose(x, x0 + radius * (np.sin(theta0 + w * t) - np.sin(theta0)), atol=1e-12)
    np.testing.assert_allclose(y, y0 - radius * (np.cos(theta0 + w * t) - np.cos(theta0)), atol=1e-12)


def test_clothoid_of_zero_initial_curvature_is_the_fresnel_curve() -> None:
    # From rest in w with theta0 = 0: x = v sqrt(pi / dw) C(sqrt(dw / pi) t), y = v sqrt(pi / dw) S(...).
    from scipy.special import fresnel

    dw, v0 = 1.3, 0.7
    t = np.linspace(0.0, 6.0, 25)
    x, y, *_ = propagate(0.0, 0.0, 0.0, v0, 0.0, 0.0, dw, t)
    sine, cosine = fresnel(np.sqrt(dw / np.pi) * t)
    np.testing.assert_allclose(x, v0 * np.sqrt(np.pi / dw) * cosine, atol=1e-12)
    np.testing.assert_allclose(y, v0 * np.sqrt(np.pi / dw) * sine, atol=1e-12)


def test_fresnel_tail_table_is_the_interpolant_it_says() -> None:
    np.testing.assert_allclose(fresnel_tail_table(), _FRESNEL_TAILS, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("s", [1.0, -1.0])
def test_fresnel_tails_match_scipy_and_the_asymptotic_series(s: float) -> None:
    """T and R of the interpolants against scipy's Fresnel integrals up to x = 6, and against 20 terms of the
    asymptotic series (below 1e-18 there) beyond, where 0.5 - C(x) in scipy's loses digits."""
    from scipy.special import fresnel

    x = np.linspace(0.0, 6.0, 6001)
    sine, cosine = fresnel(x)
    tail = np.exp(-0.5j * s * np.pi * x * x) * ((0.5 - cosine) + 1j * s * (0.5 - sine))
    got = np.array([_fresnel_tails(value, s) for value in x])
    assert np.abs(got[:, 0] - tail).max() < 3e-15
    assert np.abs(got[:, 1] - (x * tail - 1j * s / np.pi)).max() < 2e-14
    x = np.geomspace(6.0, 1e6, 2001)
    n = np.arange(1, 21)
    double_factorial = np.cumprod(2.0 * n - 1.0)
    series = (double_factorial * (-1j * s / (np.pi * x[:, None] ** 2)) ** n).sum(axis=1)
    got = np.array([_fresnel_tails(value, s) for value in x])
    np.testing.assert_allclose(got[:, 0], 1j * s * (1.0 + series) / (np.pi * x), rtol=2e-15, atol=0.0)
    np.testing.assert_allclose(got[:, 1], 1j * s * series / np.pi, rtol=0.0, atol=1e-15)


def test_broadcasting_and_types() -> None:
    t = np.linspace(0.0, 1.0, 4)
    state = propagate(np.zeros((3, 1)), 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, t)
    assert all(part.shape == (3, 4) and part.dtype == np.float64 for part in state)
    scalar = propagate(0, 0, 0, 1, 0, 0, 0, 2)
    assert all(np.shape(part) == () for part in scalar)
    assert float(scalar[0]) == 2.0
    # A mix of regimes in one call gives the same as each element alone, whatever broadcasts with what.
    theta = np.array([0.1, -2.0])[:, None, None]
    dw = np.array([0.0, 1e-9, 1e-3, 0.5, -2.0])[:, None]
    t = np.array([0.05, 0.5, 5.0, 20.0])
    together = propagate(0.3, -0.2, theta, 0.5, 0.9, 0.2, dw, t)
    assert all(part.shape == (2, 5, 4) for part in together)
    for i, j, k in np.ndindex(2, 5, 4):
        alone = propagate(0.3, -0.2, theta[i, 0, 0], 0.5, 0.9, 0.2, dw[j, 0], t[k])
        for part, single in zip(together, alone, strict=True):
            np.testing.assert_allclose(part[i, j, k], single, rtol=0, atol=1e-14)


accel_w = st.one_of(
    st.floats(-2.0, 2.0),
    st.sampled_from([0.0, 1e-12, -1e-12, 1e-8, -1e-8, 1e-4, -1e-4]),
    st.floats(-1e-6, 1e-6),
)
accel_v = st.one_of(st.floats(-0.5, 0.5), st.just(0.0))
omega = st.one_of(st.floats(-3.2, 3.2), st.just(0.0), st.floats(-1e-6, 1e-6))


@settings(max_examples=300, deadline=None)
@given(
    theta=st.floats(-np.pi, np.pi),
    v=st.floats(0.0, 1.0),
    w=omega,
    dv=accel_v,
    dw=accel_w,
    t1=st.floats(0.0, 15.0),
    t2=st.floats(0.0, 15.0),
)
def test_two_stretches_chain_into_one(
    theta: float, v: float, w: float, dv: float, dw: float, t1: float, t2: float
) -> None:
    """Propagating t1 and then t2 is propagating t1 + t2: each call may take a different closed form."""
    middle = propagate(0.0, 0.0, theta, v, w, dv, dw, t1)
    chained = propagate(*middle, dv, dw, t2)
    direct = propagate(0.0, 0.0, theta, v, w, dv, dw, t1 + t2)
    np.testing.assert_allclose(np.array(chained[:2]), np.array(direct[:2]), rtol=0, atol=TOLERANCE)


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-10.0, 10.0),
    y=st.floats(-10.0, 10.0),
    theta=st.floats(-np.pi, np.pi),
    v=st.floats(0.0, 1.0),
    w=omega,
    dv=accel_v,
    dw=accel_w,
    t=st.floats(0.0, 30.0),
)
def test_rigid_motions_and_mirror(
    x: float, y: float, theta: float, v: float, w: float, dv: float, dw: float, t: float
) -> None:
    """The motion from any pose is the rotated, shifted one from the origin; turning the other way mirrors."""
    moved = propagate(x, y, theta, v, w, dv, dw, t)
    local = propagate(0.0, 0.0, 0.0, v, w, dv, dw, t)
    c, s = np.cos(theta), np.sin(theta)
    np.testing.assert_allclose(moved[0], x + c * local[0] - s * local[1], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(moved[1], y + s * local[0] + c * local[1], rtol=0, atol=TOLERANCE)
    mirrored = propagate(0.0, 0.0, 0.0, v, -w, dv, -dw, t)
    np.testing.assert_allclose(mirrored[0], local[0], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(mirrored[1], -local[1], rtol=0, atol=TOLERANCE)


def test_propagate_chain_matches_stretch_after_stretch() -> None:
    """A chain of stretches, one vectorised call, ends where propagating stretch after stretch does, for a batch
    of chains with every form (series, arc, Fresnel) among their stretches."""
    rng = np.random.default_rng(3)
    dv = np.array([0.3, 0.0, -0.2, 0.1, 0.0])
    dw = np.array([0.0, 1.3, -0.9, 0.4, 0.0])
    durations = rng.uniform(0.0, 3.0, size=(4, 5))
    start = np.array([0.5, -1.0, 0.3, 0.2, -0.4])
    chained = propagate_chain(start, dv, dw, durations)
    assert chained.shape == (4, 6, 5)
    for m in range(4):
        state = tuple(start)
        np.testing.assert_array_equal(chained[m, 0], start)
        for j in range(5):
            state = tuple(float(c) for c in propagate(*state, dv[j], dw[j], durations[m, j]))
            np.testing.assert_allclose(chained[m, j + 1], state, rtol=0.0, atol=1e-12)


def test_propagate_chain_at_times_along_the_chain() -> None:
    """The states at times along a batch of chains are those of propagating from the start of the stretch each
    time falls in; a time at a boundary gives the next stretch's start, and times past the end give the end."""
    dv = np.array([0.3, 0.0, -0.2])
    dw = np.array([0.0, 1.3, 0.4])
    durations = np.array([[1.0, 2.0, 0.5], [0.0, 1.5, 2.5]])
    start = np.array([0.2, 0.1, -0.5, 0.1, 0.3])
    times = np.array([0.0, 0.4, 1.0, 2.2, 3.4, 10.0])
    ends, states = propagate_chain_at(start, dv, dw, durations, times)
    np.testing.assert_allclose(ends, propagate_chain(start, dv, dw, durations), rtol=0.0, atol=1e-15)
    assert states.shape == (2, 6, 5)
    for m in range(2):
        begins = np.concatenate(([0.0], np.cumsum(durations[m])))
        for t, state in zip(times, states[m], strict=True):
            t = min(t, begins[-1])
            i = min(int(np.searchsorted(begins, t, side="right")) - 1, 2)
            expected = propagate(*ends[m, i], dv[i], dw[i], t - begins[i])
            np.testing.assert_allclose(state, expected, rtol=0.0, atol=1e-12)
    _, still = propagate_chain_at(start, np.zeros(0), np.zeros(0), np.zeros(0), times)
    np.testing.assert_array_equal(still, np.broadcast_to(start, (6, 5)))


def test_chains_sharing_their_first_stretches_match_each_computed_alone() -> None:
    """The optimiser's finite-difference variants (each row one duration a step longer) share their first stretches
    with the first row, whose states they reuse: every row's ends and samples are those of the row computed alone,
    to the bit; a row that starts elsewhere shares nothing, not even its state at a time before the start."""
    dv = np.array([0.3, 0.0, -0.2, 0.0])
    dw = np.array([0.0, 1.3, 0.4, 0.0])
    durations = np.array([1.0, 2.0, 0.5, 3.0])
    rows = np.vstack([durations, durations + 1e-6 * np.eye(4)])
    start = np.array([0.2, 0.1, -0.5, 0.1, 0.3])
    times = np.linspace(0.0, 8.0, 41)
    ends, states = propagate_chain_at(start, dv, dw, rows, times)
    for m, row in enumerate(rows):
        alone_ends, alone_states = propagate_chain_at(start, dv, dw, row, times)
        np.testing.assert_array_equal(ends[m], alone_ends)
        np.testing.assert_array_equal(states[m], alone_states)
    turned = start.copy()
    turned[2] += 0.1
    starts = np.array([start, turned])
    times = np.concatenate(([-0.5], times))  # clamped to the start
    ends, states = propagate_chain_at(starts, dv, dw, durations, times)
    np.testing.assert_array_equal(states[:, 0], starts)
    np.testing.assert_array_equal(ends[1], propagate_chain_at(starts[1], dv, dw, durations, times)[0])
    np.testing.assert_array_equal(states[1], propagate_chain_at(starts[1], dv, dw, durations, times)[1])


def test_compiled_shortcuts_give_the_same_numbers() -> None:
    """`chain_ends`, `chains_into`, `propagate_scalar` and `evaluate_table`, the planner's shortcuts past numpy's
    cost per call, give bit for bit the numbers of `propagate_chain`, `propagate_chain_at` and `propagate` (the
    published episodes rest on them)."""
    rng = np.random.default_rng(11)
    dv = np.array([0.3, 0.0, -0.2, 0.1, 0.0])
    dw = np.array([0.0, 1.3, -0.9, 0.4, 0.0])
    durations = rng.uniform(0.0, 3.0, size=5)
    start = np.array([0.5, -1.0, 0.3, 0.2, -0.4])
    ends = chain_ends(start, dv, dw, durations)
    np.testing.assert_array_equal(ends, propagate_chain(start, dv, dw, durations))
    # The optimiser's family: one chain and its variants a step longer in one stretch each.
    rows = np.vstack([durations, durations + 1e-6 * np.eye(5)])
    sample_times = np.linspace(-0.5, rows.sum(axis=1).max() + 0.5, 30)
    chains_ends, chains_states = np.empty((6, 6, 5)), np.empty((6, 30, 5))
    chains_into(
        np.tile(start, (6, 1)), np.tile(dv, (6, 1)), np.tile(dw, (6, 1)), rows, sample_times, chains_ends, chains_states
    )
    expected_ends, expected_states = propagate_chain_at(start, dv, dw, rows, sample_times)
    np.testing.assert_array_equal(chains_ends, expected_ends)
    np.testing.assert_array_equal(chains_states, expected_states)
    for motion in rng.uniform(-2.0, 2.0, size=(50, 8)):
        np.testing.assert_array_equal(propagate_scalar(*motion), [float(c) for c in propagate(*motion)])
    # The table of the chain (each stretch's start time, start state, dv, dw; then the end), at times that fall
    # inside stretches, on their boundaries and outside the chain.
    begins = np.concatenate(([0.0], np.cumsum(durations)))
    table = np.vstack([begins, ends.T, np.append(dv, 0.0), np.append(dw, 0.0)])
    times = np.concatenate([rng.uniform(-1.0, begins[-1] + 1.0, size=40), begins])
    column = np.searchsorted(begins, np.clip(times, 0.0, begins[-1]), side="right") - 1
    offset = np.clip(times, 0.0, begins[-1]) - begins[column]
    expected = propagate(
        *ends[column].T, dv[np.minimum(column, 4)] * (column < 5), dw[np.minimum(column, 4)] * (column < 5), offset
    )
    np.testing.assert_array_equal(evaluate_table(table, times), np.array(expected))
