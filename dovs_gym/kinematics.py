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
  never appears alone and the ``1 / dw`` of the second integral cancels analytically.

Against DOP853 integration the positions agree to a few 1e-12 m over 30 s in every regime and at every seam.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import fresnel

__all__ = ["propagate", "propagate_chain", "propagate_chain_at"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

# Below |q| = |dw| t^2 / 2 = _Q_FRESNEL the series in q need at most _Q_TERMS terms (q^10 / 10! < 3e-20);
# above it the Fresnel form loses at most ~1e-13 relative to cancellation.
_Q_FRESNEL = 0.05
_Q_TERMS = 10
# _Q_LIMITS[n]: the largest |q| for which the terms q^j / j! with j > n are below 1e-17 (n + 1 terms suffice).
_Q_LIMITS = [(1e-17 * math.factorial(n + 1)) ** (1.0 / (n + 1)) for n in range(_Q_TERMS)]
_Q_COEF = np.array([1j**n / math.factorial(n) for n in range(_Q_TERMS)])

# Below |phi| = |w0 t| = _PHI_SERIES the arc's moments are power series in phi, of which _PHI_TERMS terms reach
# 1e-18.
_PHI_SERIES = 1.0
_PHI_TERMS = 19


def _double_series_coef() -> FloatArray:
    """Return the real matrix [k, (n, part)] of the double series of the sums S0, S1 (see `_double_series`).

    Term (n, k) of S_j is (i q)^n / n! (i phi)^k / k! / (2n + k + j + 1); the parts are Re S0, Im S0, Re S1,
    Im S1.
    """
    coef = np.empty((_PHI_TERMS, _Q_TERMS, 4))
    for k in range(_PHI_TERMS):
        for n in range(_Q_TERMS):
            unit = 1j ** (n + k) / (math.factorial(n) * math.factorial(k))
            for j in range(2):
                term = unit / (2 * n + k + j + 1)
                coef[k, n, 2 * j : 2 * j + 2] = term.real, term.imag
    return coef.reshape(_PHI_TERMS, -1)


_DOUBLE_SERIES_COEF = _double_series_coef()

# Fresnel tails above _XI_ASYMPTOTIC come from their asymptotic series, 20 terms of which reach 1e-18.
_XI_ASYMPTOTIC = 6.0
_TAIL_COEF = np.array([math.prod(range(1, 2 * n, 2)) * (-1j) ** n if n else 0.0 for n in range(21)])


def _powers(x: FloatArray, count: int) -> FloatArray:
    """Return x^0, ..., x^(count - 1) along a new last axis (a running product: ``**`` is slow here)."""
    power = np.empty((*x.shape, count))
    power[..., 0] = 1.0
    power[..., 1:] = x[..., None]
    return np.multiply.accumulate(power, axis=-1, out=power)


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
    q = 0.5 * dw * t * t
    phi = w * t
    dz = _displacement((theta, v, w, dv, dw, t, q, phi))
    state = (x + dz.real, y + dz.imag, theta + phi + q, v + dv * t, w + dw * t)
    # x's part and y's part broadcast every argument between them.
    shape = state[0].shape
    if shape == state[1].shape == state[2].shape == state[3].shape == state[4].shape:
        return state
    shape = np.broadcast_shapes(shape, state[1].shape)
    full = tuple(np.array(np.broadcast_to(part, shape)) for part in state)
    return full[0], full[1], full[2], full[3], full[4]


def propagate_chain(start: ArrayLike, dv: ArrayLike, dw: ArrayLike, durations: ArrayLike) -> FloatArray:
    """Return the states at the ends of a chain of stretches of constant accelerations, driven one after another.

    Every stretch's motion in its own start frame comes from one vectorised `propagate` call (a stretch's start
    velocities are the sums of the velocity changes before it); the chain then turns and adds them up.

    Args:
        start: ``(..., 5)`` the state (x [m], y [m], theta [rad], v [m/s], w [rad/s]) the chain starts from.
        dv: ``(..., K)`` each stretch's linear acceleration [m/s^2].
        dw: ``(..., K)`` each stretch's angular acceleration [rad/s^2].
        durations: ``(..., K)`` each stretch's duration [s]; the leading axes are a batch of chains.

    Returns:
        ``(..., K + 1, 5)``: the start state, then the state at the end of each stretch.
    """
    chain = _Chain(start, dv, dw, durations)
    chain.compose(*propagate(0.0, 0.0, 0.0, chain.v, chain.w, chain.dv, chain.dw, chain.durations)[:3])
    return chain.ends


def propagate_chain_at(
    start: ArrayLike, dv: ArrayLike, dw: ArrayLike, durations: ArrayLike, times: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return the states at the ends of a chain of stretches (`propagate_chain`) and at the given times along it.

    The times' motions from the start of the stretch each falls in join the stretches' in the one `propagate`
    call.

    Args:
        start, dv, dw, durations: the chain, as in `propagate_chain`.
        times: ``(T,)`` times since the chain's start [s], clamped into [0, its duration]; at a boundary between
            two stretches the state is the next one's start.

    Returns:
        ``(..., K + 1, 5)`` the states at the stretches' ends, and ``(..., T, 5)`` the states at ``times``.
    """
    chain = _Chain(start, dv, dw, durations)
    times = np.asarray(times, dtype=np.float64)
    k = chain.durations.shape[-1]
    if not k:
        return chain.ends, np.array(np.broadcast_to(chain.ends[..., :1, :], (*chain.ends.shape[:-2], len(times), 5)))
    begins = np.concatenate([np.zeros((*chain.durations.shape[:-1], 1)), np.cumsum(chain.durations, axis=-1)], -1)
    at = np.minimum(times, begins[..., -1:])
    # The stretch each time falls in, as a flat index into the (..., K) arrays of the stretches.
    within = np.minimum((at[..., :, None] >= begins[..., None, 1:]).sum(axis=-1), k - 1)
    batch = math.prod(within.shape[:-1])
    flat = (within.reshape(batch, -1) + k * np.arange(batch)[:, None]).reshape(within.shape)

    def pick(values: FloatArray) -> FloatArray:
        """The values (..., K) of the stretch each time falls in, (..., T)."""
        return np.ravel(values)[flat]

    offsets = at - pick(begins[..., :-1])
    v0, w0, dv0, dw0 = (np.concatenate([part, pick(part)], axis=-1) for part in (chain.v, chain.w, chain.dv, chain.dw))
    x, y, turn, v, w = propagate(0.0, 0.0, 0.0, v0, w0, dv0, dw0, np.concatenate([chain.durations, offsets], axis=-1))
    chain.compose(x[..., :k], y[..., :k], turn[..., :k])
    ends = chain.ends
    heading = pick(ends[..., :-1, 2])
    origin = pick(ends[..., :-1, 0]) + 1j * pick(ends[..., :-1, 1])
    sampled = origin + (x[..., k:] + 1j * y[..., k:]) * np.exp(1j * heading)
    states = np.stack([sampled.real, sampled.imag, heading + turn[..., k:], v[..., k:], w[..., k:]], axis=-1)
    return ends, states


class _Chain:
    """A batch of chains of stretches: the start velocities of every stretch, and the states at their ends once
    `compose` has their motions."""

    def __init__(self, start: ArrayLike, dv: ArrayLike, dw: ArrayLike, durations: ArrayLike) -> None:
        start, dv, dw, durations = (np.asarray(a, dtype=np.float64) for a in (start, dv, dw, durations))
        shape = durations.shape
        if not (dv.shape == dw.shape == shape and start.shape[:-1] == shape[:-1]):
            shape = np.broadcast_shapes((*start.shape[:-1], 1), dv.shape, dw.shape, shape)
        # Read-only views where an argument needs broadcasting: nothing here writes to them.
        self.dv, self.dw, self.durations = (
            a if a.shape == shape else np.broadcast_to(a, shape) for a in (dv, dw, durations)
        )
        self.ends = np.empty((*shape[:-1], shape[-1] + 1, 5))
        self.ends[..., 0, :] = start
        # Velocities: v_i = v_0 + sum_{j < i} dv_j t_j, the sums in order, as stretch after stretch gives them.
        self.ends[..., 1:, 3] = start[..., 3:4] + np.cumsum(self.dv * self.durations, axis=-1)
        self.ends[..., 1:, 4] = start[..., 4:5] + np.cumsum(self.dw * self.durations, axis=-1)
        self.v, self.w = self.ends[..., :-1, 3], self.ends[..., :-1, 4]

    def compose(self, x: FloatArray, y: FloatArray, turn: FloatArray) -> None:
        """Fill in the end positions and headings from each stretch's displacement (x, y) [m] and turn [rad] in
        its own start frame."""
        start = self.ends[..., 0, :]
        self.ends[..., 1:, 2] = start[..., 2:3] + np.cumsum(turn, axis=-1)
        step = (x + 1j * y) * np.exp(1j * self.ends[..., :-1, 2])
        z = (start[..., 0:1] + 1j * start[..., 1:2]) + np.cumsum(step, axis=-1)
        self.ends[..., 1:, 0] = z.real
        self.ends[..., 1:, 1] = z.imag


def _displacement(motion: tuple[FloatArray, ...]) -> ComplexArray:
    """Return the displacement x + i y [m], each element by the form accurate for its q = dw t^2 / 2 and
    phi = w0 t.

    Args:
        motion: (theta0, v0, w0, dv, dw, t, q, phi), as the forms take them.
    """
    q, phi = motion[-2:]
    near = np.abs(q) < _Q_FRESNEL
    short = near & (np.abs(phi) < _PHI_SERIES)
    if short.all():  # the common case: one env step
        return _double_series(*motion)
    arc, far = near & ~short, ~near
    if arc.all():
        return _arc_series(*motion)
    if far.all():
        return _fresnel(*motion)
    shape = np.broadcast_shapes(*(a.shape for a in motion))
    # A scalar argument (a chain's stretches all start at heading 0) goes to every form as it is.
    motion = tuple(a if a.shape in (shape, ()) else np.broadcast_to(a, shape) for a in motion)
    dz = np.empty(shape, dtype=np.complex128)
    for form, mask in ((_double_series, short), (_arc_series, arc), (_fresnel, far)):
        mask = mask if mask.shape == shape else np.broadcast_to(mask, shape)
        if mask.any():
            dz[mask] = form(*(a[mask] if a.shape else a for a in motion))
    return dz


def _double_series(
    theta: FloatArray,
    v: FloatArray,
    w: FloatArray,
    dv: FloatArray,
    dw: FloatArray,
    t: FloatArray,
    q: FloatArray,
    phi: FloatArray,
) -> ComplexArray:
    """Return the displacement x + i y [m] as a double power series in q and phi, for |q| < _Q_FRESNEL and
    |phi| < _PHI_SERIES.

    z - z0 = t exp(i theta0) (v0 S0 + dv t S1) with S_j = int_0^1 s^j exp(i (phi s + q s^2)) ds.
    """
    if q.any():
        partial = (_powers(phi, _PHI_TERMS) @ _DOUBLE_SERIES_COEF).reshape((*phi.shape, _Q_TERMS, 4))
        sums = (_powers(q[..., None], _Q_TERMS) @ partial)[..., 0, :].view(np.complex128)
    else:  # only the terms n = 0 are left
        sums = (_powers(phi, _PHI_TERMS) @ _DOUBLE_SERIES_COEF[:, :4]).view(np.complex128)
    return _from_sums(theta, v, dv, t, sums)


def _from_sums(theta: FloatArray, v: FloatArray, dv: FloatArray, t: FloatArray, sums: ComplexArray) -> ComplexArray:
    """Return the displacement z - z0 = t exp(i theta0) (v0 S0 + dv t S1) [m] from sums = (S0, S1) along a
    last axis."""
    return (v * sums[..., 0] + (dv * t) * sums[..., 1]) * (np.exp(1j * theta) * t)


def _arc_series(
    theta: FloatArray,
    v: FloatArray,
    w: FloatArray,
    dv: FloatArray,
    dw: FloatArray,
    t: FloatArray,
    q: FloatArray,
    phi: FloatArray,
) -> ComplexArray:
    """Return the displacement x + i y [m] as a series in q around the arc, for |q| < _Q_FRESNEL and
    |phi| >= _PHI_SERIES.

    z - z0 = t exp(i theta0) sum_n (i q)^n / n! (v0 E_2n(phi) + dv t E_2n+1(phi)), with the moments
    E_m(phi) = int_0^1 s^m exp(i phi s) ds from the recurrence E_m = (exp(i phi) - m E_m-1) / (i phi), stable
    for |phi| >= 1 up to the m the q^n / n! leave to matter. Only the first term is left when dw = 0.
    """
    terms = bisect.bisect_left(_Q_LIMITS, float(np.abs(q).max())) + 1
    turn = np.exp(1j * phi)
    inverse = -1j / phi
    moments = np.empty((*phi.shape, terms, 2), dtype=np.complex128)
    moments[..., 0, 0] = previous = (turn - 1.0) * inverse
    for m in range(1, 2 * terms):
        previous = (turn - m * previous) * inverse
        moments[..., m // 2, m % 2] = previous
    sums = np.sum(moments * (_powers(q, terms) * _Q_COEF[:terms])[..., None], axis=-2)
    return _from_sums(theta, v, dv, t, sums)


def _fresnel(
    theta: FloatArray,
    v: FloatArray,
    w: FloatArray,
    dv: FloatArray,
    dw: FloatArray,
    t: FloatArray,
    q: FloatArray,
    phi: FloatArray,
) -> ComplexArray:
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
    s = np.sign(dw)
    root = np.sqrt(np.pi * np.abs(dw))
    k = root / np.pi
    kt = k * t
    xi0 = s * w / root
    # The two ends u = 0 and u = t along a first axis.
    xi = xi0 + np.stack((np.zeros_like(kt), kt))
    tail, rest = _fresnel_tails(xi, s)
    sign = np.where(xi < 0.0, -1.0, 1.0)
    turned = phi + q
    turn = np.exp(1j * (theta + np.stack((np.zeros_like(turned), turned))))
    signed = sign * tail * turn
    k_i0 = signed[0] - signed[1]
    k2_i1 = turn[1] * rest[1] - kt * signed[1] - turn[0] * rest[0]
    crossing = sign[0] != sign[1]
    if crossing.any():
        vertex = (0.5 * (sign[1] - sign[0])) * (1.0 + 1j * s) * np.exp(1j * (theta - 0.5 * w * w / dw))
        k_i0 += vertex
        k2_i1 -= xi0 * vertex
    return (v * k_i0 + dv * k2_i1 / k) / k


def _fresnel_tails(xi: FloatArray, s: FloatArray) -> tuple[ComplexArray, ComplexArray]:
    """Return the Fresnel tails T = exp(-i s pi x^2 / 2) int_x^inf exp(i s pi u^2 / 2) du and
    R = 1 / (i s pi) + x T at x = |xi|.

    Below _XI_ASYMPTOTIC they come from scipy's Fresnel integrals, above it from the asymptotic series
    T = (i s / (pi x)) (1 + P), R = (i s / pi) P, P = sum_{n=1}^{20} (2n - 1)!! (-i s / (pi x^2))^n.
    """
    x = np.abs(xi)
    sine, cosine = fresnel(x)
    tail = np.exp((-0.5j * np.pi) * s * x * x) * ((0.5 - cosine) + 1j * s * (0.5 - sine))
    rest = x * tail - (1j / np.pi) * s
    large = x >= _XI_ASYMPTOTIC
    if large.any():
        x_large = np.where(large, x, _XI_ASYMPTOTIC)
        series = _powers(1.0 / (np.pi * x_large * x_large), len(_TAIL_COEF)) @ _TAIL_COEF
        series = series.real + 1j * s * series.imag
        tail = np.where(large, (1j / np.pi) * s * (1.0 + series) / x_large, tail)
        rest = np.where(large, (1j / np.pi) * s * series, rest)
    return tail, rest
