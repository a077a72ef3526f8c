"""The exact motion of a unicycle that holds constant linear and angular accelerations.

The robot's motion equations (the paper's Appendix A) are

    x(t) = x0 + int_0^t v(u) cos(theta(u)) du,   y(t) = y0 + int_0^t v(u) sin(theta(u)) du,
    theta(t) = theta0 + int_0^t w(u) du,

and with constant accelerations ``dv``, ``dw`` the velocities are ``v(t) = v0 + dv t``,
``w(t) = w0 + dw t`` and the heading is ``theta(t) = theta0 + phi + q`` with ``phi = w0 t`` and
``q = dw t^2 / 2``. Writing the position as the complex number ``z = x + i y``, the displacement is

    z(t) - z0 = int_0^t (v0 + dv u) exp(i theta(u)) du = t exp(i theta0) (v0 S0 + dv t S1),
    S_j = int_0^1 s^j exp(i (phi s + q s^2)) ds.

The paper's kinds of stretch (Appendix B-D) are the cases of these integrals: the clothoid Cl (``dv = 0``),
the anti-clothoid ACl (``dw = 0``), the arc with both accelerations C_ac, the uniform arc C_un
(``dv = dw = 0``) and the straight line S (``w0 = dw = 0``). Each element is computed by the form that is
accurate for its ``(q, phi)``, whatever the kind:

* ``|q| < 0.05`` and ``|phi| < 1``: ``S_j`` as a double power series in ``q`` and ``phi``. This covers short
  times (one env step) and every seam where the closed forms divide by a small ``w0`` or ``dw``.
* ``|q| < 0.05`` and ``|phi| >= 1``: ``exp(i q s^2)`` expanded in powers of ``q`` leaves the moments
  ``E_m(phi) = int_0^1 s^m exp(i phi s) ds`` of the arc, by the recurrence
  ``E_m = (exp(i phi) - m E_{m-1}) / (i phi)``. With ``dw = 0`` only the first term is left: the closed forms
  of ACl, ``z = z0 + exp(i theta0) [((v0 + dv t) e^{i phi} - v0) / (i w0) + dv (e^{i phi} - 1) / w0^2]``,
  and of C_un (``dv = 0``).
* ``|q| >= 0.05`` (Cl and C_ac): completing the square, ``theta(u) = theta_c + s pi xi(u)^2 / 2`` with
  ``s = sign(dw)``, ``xi(u) = s (w0 + dw u) / sqrt(pi |dw|)`` and ``theta_c = theta0 - w0^2 / (2 dw)``, turns
  ``int exp(i theta)`` into Fresnel integrals, and ``u exp(i theta) = [(w0 + dw u) - w0] exp(i theta) / dw``
  turns ``int u exp(i theta)`` into them and ``exp(i theta)`` itself. They are written through the Fresnel
  tails ``int_xi^inf exp(i pi u^2 / 2) du``, so that the phase ``w0^2 / (2 dw)``, huge for small ``dw``,
  never appears alone and the ``1 / dw`` of the second integral cancels analytically. The tails, which do not
  oscillate, come from two Chebyshev interpolants of degree 24 (`fresnel_tail_table`).

The forms are compiled by numba into one ufunc (`_displacement`) that picks each element's form: a call costs a
few microseconds whatever the mix of forms, where numpy's cost per call on the planner's small arrays dominated.
Chains of stretches (`propagate_chain_at`) are driven in one compiled loop over the same scalar form (`_motion`);
`chain_ends`, `chains_into`, `propagate_scalar` and `evaluate_table` give the same numbers as `propagate_chain` and
`propagate` for one chain or one motion, without numpy's cost per call (the planner builds dozens of chains a period).
The compiled code is cached beside the module, so only the first use after a change compiles it (the ufunc on
import, about 2 s; the chain loop on its first call, a few seconds more).

Against DOP853 integration the positions agree to a few 1e-12 m over 30 s in every regime and at every seam.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.polynomial import chebyshev
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "chain_ends",
    "chains_into",
    "evaluate_table",
    "propagate",
    "propagate_chain",
    "propagate_chain_at",
    "propagate_scalar",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

# Below |q| = |dw| t^2 / 2 = _Q_FRESNEL the series in q need at most _Q_TERMS terms (q^10 / 10! < 3e-20);
# above it the Fresnel form loses at most ~1e-13 relative to cancellation.
_Q_FRESNEL = 0.05
_Q_TERMS = 10
# _Q_LIMITS[n]: the largest |q| for which the terms q^j / j! with j > n are below 1e-17 (n + 1 terms suffice).
_Q_LIMITS = np.array([(1e-17 * math.factorial(n + 1)) ** (1.0 / (n + 1)) for n in range(_Q_TERMS)])

# Below |phi| = |w0 t| = _PHI_SERIES the arc's moments are power series in phi, of which _PHI_TERMS terms reach
# 1e-18.
_PHI_SERIES = 1.0
_PHI_TERMS = 19


def _double_series_coef() -> FloatArray:
    """Return the real coefficients [n, part, k] of the double series of the sums S0, S1 (see `_double_series`).

    Term (n, k) of S_j is (i q)^n / n! (i phi)^k / k! / (2n + k + j + 1); the parts are Re S0, Im S0, Re S1,
    Im S1.
    """
    coef = np.empty((_Q_TERMS, 4, _PHI_TERMS))
    for n in range(_Q_TERMS):
        for k in range(_PHI_TERMS):
            unit = 1j ** (n + k) / (math.factorial(n) * math.factorial(k))
            for j in range(2):
                term = unit / (2 * n + k + j + 1)
                coef[n, 2 * j, k], coef[n, 2 * j + 1, k] = term.real, term.imag
    return coef


_DOUBLE_SERIES_COEF = _double_series_coef()

# The Fresnel tails' interpolants (`fresnel_tail_table`): T on [0, _XI_NEAR] in x, P on [_XI_NEAR, inf) in 1 / x.
_XI_NEAR = 2.0
_TAIL_DEGREE = 24
# Column by column: Re T, Im T, Re P, Im P; row k multiplies the Chebyshev polynomial T_k.
_FRESNEL_TAILS_TEXT = """
         0.15173421985325583      0.31101936471247255    -0.004602537052731872     -0.02847157247086727
        -0.21173398113202702       -0.182571725058304    -0.007270717941760649    -0.037468668162894535
         0.09729300319313718     0.024911503551807462   -0.0034540460252797845    -0.008557635272182387
        -0.03184064820002615      0.00803125969431413   -0.0008326922042670646    0.0005593636208671512
        0.007118396724453512    -0.006921838263384598    -2.09870327630169e-05   0.00013036772472684626
      -0.0007076158841444636     0.002717275826901477    2.834579105290719e-05    6.893877212620075e-06
      -0.0002256942354354026   -0.0007142255321170665   1.8683647082702438e-06   -4.337615455938022e-06
       0.0001462489035712059   0.00012085686265596288   -8.134589175323248e-07   -6.378411438304678e-07
     -4.5613999083445035e-05   -4.823381442762883e-06   -1.529461060396713e-07   1.7161193704229516e-07
        9.38180065537048e-06   -4.997686254153424e-06    3.404720971498528e-08    3.764530664469641e-08
      -1.090589542456092e-06   2.1039451162454503e-06    9.808052390965925e-09   -7.578372500596104e-09
      -6.718144945932666e-08   -5.053068195431517e-07  -1.8255432549499605e-09   -2.474755618823423e-09
       7.222634469076673e-08    7.767701382692118e-08    -6.37324779968299e-10    4.533793325959723e-10
      -2.097399186652857e-08   -4.231191320397245e-09   1.2139668049823767e-10   1.6799902726431378e-10
       3.812890089137939e-09  -1.7433979959969589e-09    4.432819213223217e-11   -3.437805648588905e-11
      -3.897010769541739e-10    6.979089957155021e-10  -1.0097570961502196e-11  -1.1780012538347776e-11
      -1.892477994323294e-11  -1.4729913799276698e-10   -3.138242305899895e-12   3.0777957825110084e-12
      1.8719753758603453e-11   1.9351157261922284e-11    9.623977117067252e-13    8.272616676767149e-13
      -4.709875622444057e-12   -7.466232208563133e-13   2.1349752244762965e-13  -3.0529603842484094e-13
       7.285226160361549e-13  -3.8953345385180144e-13   -9.805344124688794e-14   -5.282962177889459e-14
      -5.827853105429909e-14    1.274055188408646e-13  -1.2132773200965588e-14   3.1854771012435557e-14
      -4.990915245106633e-15   -2.252230642313771e-14   1.0134408548287388e-14   2.5187297745486992e-15
      2.6243102516379306e-15   1.9324578640315366e-15   2.3326149059518717e-16  -3.4497140450843808e-15
     -2.3394109934405877e-16   2.6703381960035436e-16    -9.82700894777812e-16   1.1884568841019983e-16
     -3.2209546455144573e-16    -6.15839656844624e-16    1.375690595849266e-16    8.220668335976381e-16
"""
_FRESNEL_TAILS = np.array([float(c) for c in _FRESNEL_TAILS_TEXT.split()]).reshape(-1, 4).T.copy()


def fresnel_tail_table() -> FloatArray:
    """Return the Chebyshev coefficients of `_fresnel_tails`, shape (4, _TAIL_DEGREE + 1): Re T, Im T in
    ``u = x - 1`` on x in [0, 2], then Re P, Im P in ``u = 4 / x - 1`` on x in [2, inf) (see `_fresnel_tails`).

    They interpolate scipy's Fresnel integrals below x = 6 and 20 terms of the asymptotic series
    ``P = sum_{n=1}^{20} (2n - 1)!! (-i / (pi x^2))^n`` above it (below 1e-18 there); `_FRESNEL_TAILS` holds them,
    written out so that the compiled code does not depend on scipy's version. The tests rebuild them.
    """
    from scipy.special import fresnel

    asymptotic = np.array([math.prod(range(1, 2 * n, 2)) * (-1j) ** n if n else 0.0 for n in range(21)])

    def tail(x: FloatArray) -> ComplexArray:
        sine, cosine = fresnel(x)
        return np.exp(-0.5j * np.pi * x * x) * ((0.5 - cosine) + 1j * (0.5 - sine))

    def rest(x: FloatArray) -> ComplexArray:
        large = np.maximum(x, 6.0)
        series = (1.0 / (np.pi * large * large))[..., None] ** np.arange(len(asymptotic)) @ asymptotic
        return np.where(x >= 6.0, series, -1j * np.pi * x * tail(x) - 1.0)

    def near(u: FloatArray) -> ComplexArray:
        return tail(u + 1.0)

    def far(u: FloatArray) -> ComplexArray:
        return rest(4.0 / (u + 1.0))

    def interpolants(piece: Callable[[FloatArray], ComplexArray]) -> list[FloatArray]:
        # numpy's stubs type chebinterpolate's function as returning a scalar; it gets and returns arrays.
        def real(u: FloatArray) -> Any:
            return piece(u).real

        def imag(u: FloatArray) -> Any:
            return piece(u).imag

        return [chebyshev.chebinterpolate(part, _TAIL_DEGREE) for part in (real, imag)]

    return np.array([*interpolants(near), *interpolants(far)])


def propagate(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    v: ArrayLike,
    w: ArrayLike,
    dv: ArrayLike,
    dw: ArrayLike,
    t: ArrayLike,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return the state (x, y, theta, v, w) at time ``t`` of a unicycle holding constant accelerations.

    The closed forms of the paper's Appendix B-D, accurate to ~1e-11 m in every regime (see the module's
    docstring). All arguments broadcast together; the results are float64 arrays of the broadcast shape.
    ``v(t) = v + dv t`` is not clamped at 0.

    Args:
        x, y: initial position [m].
        theta: initial heading theta0 [rad].
        v: initial linear velocity v0 [m/s].
        w: initial angular velocity w0 [rad/s].
        dv: linear acceleration [m/s^2].
        dw: angular acceleration [rad/s^2].
        t: time since the initial state [s] (either sign).
    """
    x, y, theta, v, w, dv, dw, t = (np.asarray(a, dtype=np.float64) for a in (x, y, theta, v, w, dv, dw, t))
    dz = _displacement(theta, v, w, dv, dw, t)
    state = (x + dz.real, y + dz.imag, theta + w * t + 0.5 * dw * t * t, v + dv * t, w + dw * t)
    # x's part and y's part broadcast every argument between them.
    shape = state[0].shape
    if shape == state[1].shape == state[2].shape == state[3].shape == state[4].shape:
        return state
    shape = np.broadcast_shapes(shape, state[1].shape)
    full = tuple(np.array(np.broadcast_to(part, shape)) for part in state)
    return full[0], full[1], full[2], full[3], full[4]


def propagate_chain(start: ArrayLike, dv: ArrayLike, dw: ArrayLike, durations: ArrayLike) -> FloatArray:
    """Return the states at the ends of a chain of stretches of constant accelerations, driven one after another.

    Args:
        start: ``(..., 5)`` the state (x [m], y [m], theta [rad], v [m/s], w [rad/s]) the chain starts from.
        dv: ``(..., K)`` each stretch's linear acceleration [m/s^2].
        dw: ``(..., K)`` each stretch's angular acceleration [rad/s^2].
        durations: ``(..., K)`` each stretch's duration [s]; the leading axes are a batch of chains.

    Returns:
        ``(..., K + 1, 5)``: the start state, then the state at the end of each stretch.
    """
    return propagate_chain_at(start, dv, dw, durations, np.zeros(0))[0]


_NO_TIMES = np.zeros(0)
_NO_STATES = np.zeros((1, 0, 5))


def chain_ends(start: FloatArray, dv: FloatArray, dw: FloatArray, durations: FloatArray) -> FloatArray:
    """Return `propagate_chain` of one chain, without its broadcasting: ``start`` (5,) and ``dv``, ``dw``,
    ``durations`` (K,), all float64, give the (K + 1, 5) states at the stretches' ends, the same numbers a few
    microseconds sooner (the planner's seeds build dozens of chains a period)."""
    k = len(durations)
    ends = np.empty((1, k + 1, 5))
    chains_into(
        start.reshape(1, 5), dv.reshape(1, k), dw.reshape(1, k), durations.reshape(1, k), _NO_TIMES, ends, _NO_STATES
    )
    return ends[0]


def propagate_chain_at(
    start: ArrayLike, dv: ArrayLike, dw: ArrayLike, durations: ArrayLike, times: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return the states at the ends of a chain of stretches (`propagate_chain`) and at the given times along it.

    Each stretch's motion in its own start frame is `propagate`'s (its start velocities are the sums of the
    velocity changes before it); the chain turns and adds them up, in one compiled loop (`chains_into`).

    Args:
        start, dv, dw, durations: the chain, as in `propagate_chain`.
        times: ``(T,)`` times since the chain's start [s], clamped into [0, its duration]; at a boundary between
            two stretches the state is the next one's start.

    Returns:
        ``(..., K + 1, 5)`` the states at the stretches' ends, and ``(..., T, 5)`` the states at ``times``.
    """
    start, dv, dw, durations = (np.asarray(a, dtype=np.float64) for a in (start, dv, dw, durations))
    times = np.ascontiguousarray(times, dtype=np.float64)
    shape = durations.shape
    if not (dv.shape == dw.shape == shape and start.shape[:-1] == shape[:-1]):
        shape = np.broadcast_shapes((*start.shape[:-1], 1), dv.shape, dw.shape, shape)
    batch, k = math.prod(shape[:-1]), shape[-1]

    def flat(a: FloatArray, last: int) -> FloatArray:
        full = a if a.shape[:-1] == shape[:-1] and a.shape[-1] == last else np.broadcast_to(a, (*shape[:-1], last))
        return np.ascontiguousarray(full).reshape(batch, last)

    ends = np.empty((batch, k + 1, 5))
    states = np.empty((batch, len(times), 5))
    chains_into(flat(start, 5), flat(dv, k), flat(dw, k), flat(durations, k), times, ends, states)
    return ends.reshape(*shape[:-1], k + 1, 5), states.reshape(*shape[:-1], len(times), 5)


@numba.njit(cache=True)
def chains_into(
    start: FloatArray,
    dv: FloatArray,
    dw: FloatArray,
    durations: FloatArray,
    times: FloatArray,
    ends: FloatArray,
    states: FloatArray,
) -> None:
    """Fill ``ends`` (M, K + 1, 5) and ``states`` (M, T, 5) for the chains ``start`` (M, 5), ``dv``, ``dw``,
    ``durations`` (M, K) at ``times`` (T,), all float64 and C-contiguous: `propagate_chain_at` without its
    broadcasting and allocation (the planner's optimiser evaluates one family of chains many times).

    The sums run in the order of the stretches: the velocities ``v_i = v_0 + sum_{j < i} dv_j t_j``, the headings
    and the positions, each stretch's displacement turned by the heading it starts with. A chain that starts as the
    first one does (the same start and first stretches, as the optimiser's finite-difference variants do) copies
    the first one's states over those stretches instead of computing them again: the same numbers.
    """
    k = durations.shape[1]
    # The first chain's running sums after each stretch: its displacement, turn, gains of v and w, and duration.
    moved0 = np.zeros(k + 1, dtype=np.complex128)
    sums0 = np.zeros((k + 1, 4))
    for m in range(durations.shape[0]):
        shared = _shared_stretches(start, dv, dw, durations, m)
        ends[m, 0, :] = start[m]
        ends[m, 1 : shared + 1, :] = ends[0, 1 : shared + 1, :]
        moved = moved0[shared]
        turned, gained_v, gained_w, total = sums0[shared, 0], sums0[shared, 1], sums0[shared, 2], sums0[shared, 3]
        x, y, theta, v, w = start[m, 0], start[m, 1], start[m, 2], start[m, 3], start[m, 4]
        for i in range(shared, k):
            t = durations[m, i]
            v_i, w_i = ends[m, i, 3], ends[m, i, 4]
            moved += _motion(0.0, v_i, w_i, dv[m, i], dw[m, i], t) * _unit(ends[m, i, 2])
            turned += w_i * t + 0.5 * dw[m, i] * t * t
            gained_v += dv[m, i] * t
            gained_w += dw[m, i] * t
            total += t
            ends[m, i + 1, 0] = x + moved.real
            ends[m, i + 1, 1] = y + moved.imag
            ends[m, i + 1, 2] = theta + turned
            ends[m, i + 1, 3] = v + gained_v
            ends[m, i + 1, 4] = w + gained_w
            if m == 0:
                moved0[i + 1] = moved
                sums0[i + 1, 0], sums0[i + 1, 1], sums0[i + 1, 2], sums0[i + 1, 3] = turned, gained_v, gained_w, total
        if not k:
            states[m, :, :] = start[m]
            continue
        for j in range(times.shape[0]):
            # Before the first stretch this chain does not share, its states are the first chain's.
            if shared and times[j] < sums0[shared, 3]:
                states[m, j, :] = states[0, j, :]
                continue
            _sample(ends[m], dv[m], dw[m], durations[m], total, times[j], states[m, j])


@numba.njit(cache=True)
def _shared_stretches(start: FloatArray, dv: FloatArray, dw: FloatArray, durations: FloatArray, m: int) -> int:
    """Return how many first stretches chain ``m`` has in common with chain 0 (none if it starts elsewhere)."""
    if m == 0:
        return 0
    for c in range(5):
        if start[m, c] != start[0, c]:
            return 0
    shared = 0
    while shared < durations.shape[1] and (
        durations[m, shared] == durations[0, shared]
        and dv[m, shared] == dv[0, shared]
        and dw[m, shared] == dw[0, shared]
    ):
        shared += 1
    return shared


@numba.njit(cache=True)
def _sample(
    ends: FloatArray, dv: FloatArray, dw: FloatArray, durations: FloatArray, total: float, time: float, out: FloatArray
) -> None:
    """Fill ``out`` (5,) with the state of the chain (its ``ends`` (K + 1, 5), ``dv``, ``dw``, ``durations`` (K,),
    ``total`` [s] long) at ``time`` [s], clamped into [0, total]."""
    k = durations.shape[0]
    at = min(max(time, 0.0), total)
    # The stretch the time falls in: past every stretch that ends by then, ``begin`` its start time (the running sum
    # of the durations before it).
    i, begin = 0, 0.0
    while i < k - 1 and at >= begin + durations[i]:
        begin += durations[i]
        i += 1
    offset = at - begin
    v_i, w_i, dv_i, dw_i, heading = ends[i, 3], ends[i, 4], dv[i], dw[i], ends[i, 2]
    place = complex(ends[i, 0], ends[i, 1]) + _motion(0.0, v_i, w_i, dv_i, dw_i, offset) * _unit(heading)
    out[0] = place.real
    out[1] = place.imag
    out[2] = heading + (w_i * offset + 0.5 * dw_i * offset * offset)
    out[3] = v_i + dv_i * offset
    out[4] = w_i + dw_i * offset


@numba.njit(cache=True)
def _unit(angle: float) -> complex:
    """Return exp(i angle)."""
    return complex(math.cos(angle), math.sin(angle))


@numba.njit(cache=True)
def _q_terms(q: float) -> int:
    """Return how many terms of a series in q = dw t^2 / 2 reach 1e-17 (`_Q_LIMITS`)."""
    terms = 1
    while terms < _Q_TERMS and _Q_LIMITS[terms - 1] < abs(q):
        terms += 1
    return terms


@numba.njit(cache=True)
def _double_series(q: float, phi: float) -> tuple[complex, complex]:
    """Return the sums S_j = int_0^1 s^j exp(i (phi s + q s^2)) ds, j = 0, 1, as a double power series in q and
    phi (Horner's scheme in each), for |q| < _Q_FRESNEL and |phi| < _PHI_SERIES.

    z - z0 = t exp(i theta0) (v0 S0 + dv t S1).
    """
    s0 = s1 = 0j
    for n in range(_q_terms(q) - 1, -1, -1):
        s0 = s0 * q + complex(_horner(_DOUBLE_SERIES_COEF[n, 0], phi), _horner(_DOUBLE_SERIES_COEF[n, 1], phi))
        s1 = s1 * q + complex(_horner(_DOUBLE_SERIES_COEF[n, 2], phi), _horner(_DOUBLE_SERIES_COEF[n, 3], phi))
    return s0, s1


@numba.njit(cache=True)
def _horner(coef: FloatArray, x: float) -> float:
    """Return sum_k coef[k] x^k by Horner's scheme."""
    value = 0.0
    for c in coef[::-1]:
        value = value * x + c
    return value


@numba.njit(cache=True)
def _arc_series(q: float, phi: float) -> tuple[complex, complex]:
    """Return the sums S0, S1 of `_double_series` as a series in q around the arc, for |q| < _Q_FRESNEL and
    |phi| >= _PHI_SERIES.

    S_j = sum_n (i q)^n / n! E_2n+j(phi), with the moments E_m(phi) = int_0^1 s^m exp(i phi s) ds from the
    recurrence E_m = (exp(i phi) - m E_m-1) / (i phi), stable for |phi| >= 1 up to the m the q^n / n! leave to
    matter. Only the first term is left when dw = 0.
    """
    turn = _unit(phi)
    inverse = -1j / phi
    moment = (turn - 1.0) * inverse
    weight = 1.0 + 0j  # (i q)^n / n!
    s0, s1 = moment, 0j
    for m in range(1, 2 * _q_terms(q)):
        moment = (turn - m * moment) * inverse
        if m % 2:
            s1 += weight * moment
        else:
            weight *= 1j * q / (m // 2)
            s0 += weight * moment
    return s0, s1


@numba.njit(cache=True)
def _fresnel(theta: float, v: float, w: float, dv: float, dw: float, t: float, q: float, phi: float) -> complex:
    """Return the displacement x + i y [m] by Fresnel integrals, for |dw| t^2 / 2 >= _Q_FRESNEL.

    With s = sign(dw), k = sqrt(|dw| / pi) and xi(u) = s (w0 + dw u) / sqrt(pi |dw|) (so that
    theta(u) = theta_c + s pi xi(u)^2 / 2 with theta_c = theta0 - w0^2 / (2 dw)), the integrals
    I0 = int_0^t exp(i theta) du and I1 = int_0^t u exp(i theta) du are, in terms of the tails T and
    R = 1 / (i s pi) + |xi| T of `_fresnel_tails` at xi0 = xi(0) and xi1 = xi(t), with their signs sg0, sg1:

        k I0 = sg0 T0 e^{i theta0} - sg1 T1 e^{i theta(t)} + (sg1 - sg0) (1 + i s) / 2 e^{i theta_c}
        k^2 I1 = e^{i theta(t)} (R1 - sg1 k t T1) - e^{i theta0} R0
                 + (sg0 - sg1) xi0 (1 + i s) / 2 e^{i theta_c}

    and z - z0 = v0 I0 + dv I1. The terms in theta_c are there only when w changes sign, where w0^2 / |dw| is
    at most |dw| t^2.
    """
    s = 1.0 if dw > 0.0 else -1.0
    root = math.sqrt(math.pi * abs(dw))
    k = root / math.pi
    kt = k * t
    xi0 = s * w / root
    xi1 = xi0 + kt
    tail0, rest0 = _fresnel_tails(abs(xi0), s)
    tail1, rest1 = _fresnel_tails(abs(xi1), s)
    sign0 = -1.0 if xi0 < 0.0 else 1.0
    sign1 = -1.0 if xi1 < 0.0 else 1.0
    turn0, turn1 = _unit(theta), _unit(theta + (phi + q))
    signed0, signed1 = sign0 * tail0 * turn0, sign1 * tail1 * turn1
    k_i0 = signed0 - signed1
    k2_i1 = turn1 * rest1 - kt * signed1 - turn0 * rest0
    if sign0 != sign1:
        vertex = (0.5 * (sign1 - sign0)) * complex(1.0, s) * _unit(theta - 0.5 * w * w / dw)
        k_i0 += vertex
        k2_i1 -= xi0 * vertex
    return (v * k_i0 + dv * k2_i1 / k) / k


@numba.njit(cache=True)
def _fresnel_tails(x: float, s: float) -> tuple[complex, complex]:
    """Return the Fresnel tails T = exp(-i s pi x^2 / 2) int_x^inf exp(i s pi u^2 / 2) du and
    R = 1 / (i s pi) + x T at x >= 0, to ~1e-15.

    T does not oscillate (its factor cancels the integral's oscillation) and goes like i s (1 + P) / (pi x), with
    P = sum_n (2n - 1)!! (-i s / (pi x^2))^n asymptotically. Below x = _XI_NEAR, T is a Chebyshev interpolant in
    x; above, P is one in 1 / x, and R = i s P / pi without cancellation (`fresnel_tail_table`). The tails of
    s = -1 are the conjugates of those of s = +1.
    """
    if x < _XI_NEAR:
        u = x - 1.0
        tail = complex(_chebyshev(_FRESNEL_TAILS[0], u), _chebyshev(_FRESNEL_TAILS[1], u))
        rest = x * tail - 1j / math.pi
    else:
        u = 4.0 / x - 1.0
        p = complex(_chebyshev(_FRESNEL_TAILS[2], u), _chebyshev(_FRESNEL_TAILS[3], u))
        tail = 1j * (1.0 + p) / (math.pi * x)
        rest = 1j * p / math.pi
    if s < 0.0:
        return tail.conjugate(), rest.conjugate()
    return tail, rest


@numba.njit(cache=True)
def _chebyshev(coef: FloatArray, u: float) -> float:
    """Return sum_k coef[k] T_k(u) by Clenshaw's recurrence."""
    later, latest = 0.0, 0.0
    for c in coef[:0:-1]:
        later, latest = latest, 2.0 * u * latest - later + c
    return u * latest - later + coef[0]


@numba.njit(cache=True)
def _motion(theta: float, v: float, w: float, dv: float, dw: float, t: float) -> complex:
    """Return the displacement x + i y [m] of one motion (theta0, v0, w0, dv, dw, t), by the form accurate for its
    q = dw t^2 / 2 and phi = w0 t."""
    q = 0.5 * dw * t * t
    phi = w * t
    if abs(q) >= _Q_FRESNEL:
        return _fresnel(theta, v, w, dv, dw, t, q, phi)
    if abs(phi) < _PHI_SERIES:
        s0, s1 = _double_series(q, phi)
    else:
        s0, s1 = _arc_series(q, phi)
    return (v * s0 + (dv * t) * s1) * (_unit(theta) * t)


@numba.njit(cache=True)
def propagate_scalar(
    x: float, y: float, theta: float, v: float, w: float, dv: float, dw: float, t: float
) -> tuple[float, float, float, float, float]:
    """Return `propagate` of one motion, as floats: the same numbers without numpy's cost per call."""
    dz = _motion(theta, v, w, dv, dw, t)
    return x + dz.real, y + dz.imag, theta + w * t + 0.5 * dw * t * t, v + dv * t, w + dw * t


@numba.njit(cache=True)
def evaluate_table(table: FloatArray, times: FloatArray) -> FloatArray:
    """Return the states (5, T) of a chain of stretches at ``times`` (T,) [s], clamped into [0, its duration], from
    its table (8, K + 1): each stretch's start time, start state, dv and dw, one column per stretch, then a column
    of the end time and end state. At a boundary the state is the next stretch's start (`propagate` of each time
    from the start of its stretch: the same numbers)."""
    starts = table[0]
    end = starts[starts.shape[0] - 1]
    out = np.empty((5, times.shape[0]))
    for j in range(times.shape[0]):
        at = min(max(times[j], 0.0), end)
        i = np.searchsorted(starts, at, side="right") - 1
        t = at - starts[i]
        state = propagate_scalar(
            table[1, i], table[2, i], table[3, i], table[4, i], table[5, i], table[6, i], table[7, i], t
        )
        for c in range(5):
            out[c, j] = state[c]
    return out


# Compiled on import (or loaded from numba's cache), after the functions it calls.
@numba.vectorize(["complex128(float64, float64, float64, float64, float64, float64)"], cache=True)
def _displacement(theta: float, v: float, w: float, dv: float, dw: float, t: float) -> complex:
    """`_motion` as a compiled ufunc, so a call costs microseconds whatever the mix of forms."""
    return _motion(theta, v, w, dv, dw, t)
