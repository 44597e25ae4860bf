"""Compiled CPU kernels for soft-DTW: value, expected alignment and Hessian-vector product.

Layout. The cost matrices come in as one ``(batch, m, n)`` array. The batch is cut into chunks
of ``lanes`` matrices, one chunk per parallel task. Inside a chunk, cell
``(i, j)`` of every matrix lives at row ``t = i + j + 2``, position ``w = i + 1`` of a skewed
array, and the ``lanes`` values of one cell are contiguous: row ``t`` holds one anti-diagonal of
all the chunk's matrices as one contiguous run. The cells of an anti-diagonal do not depend on
each other, so each diagonal is one long loop without loop-carried dependencies, which LLVM
vectorises; ``exp`` and ``log`` are written out as polynomials (below) so that they vectorise
too (a libm call would not). Rows ``t`` are ``m + n + 3`` long in ``t`` (two padding rows on each
side) and ``m + 2`` wide in ``w`` (one padding column on each side); only the cells next to a
diagonal's valid range are ever read outside it, and those are set explicitly (``inf`` for the
accumulated cost, ``0`` for probabilities and derivatives), so the arrays need no initialisation.

``P[t, k, w]`` holds the soft-min probability that cell ``(t, w)`` comes from its predecessor
``k`` (0: up ``(i-1, j)``, 1: left ``(i, j-1)``, 2: diagonal ``(i-1, j-1)``); the backward pass
and the Hessian-vector product read only ``P``, no ``exp``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

_LOG2E = 1.4426950408889634
_LN2_HI = 0.693147180369123816490
_LN2_LO = 1.90821492927058770002e-10
_EXP_UNDERFLOW = -700.0  # exp below this is returned as 0 (no denormals downstream)
_LN3 = math.log(3.0)
_LOG_SPLIT_1 = 3.0 ** (1.0 / 3.0)
_LOG_SPLIT_2 = 3.0 ** (2.0 / 3.0)


@njit(inline="always", error_model="numpy")
def _exp_nonpositive(x):  # pragma: no cover - compiled
    """``exp(x)`` for ``x <= 0`` (``-inf`` allowed) to ~1 ulp; vectorisable (no libm call)."""
    xc = max(x, _EXP_UNDERFLOW)
    k = np.floor(xc * _LOG2E + 0.5)
    r = xc - k * _LN2_HI - k * _LN2_LO  # |r| <= ln(2) / 2
    p = 1.0 / 6227020800.0  # Taylor series of exp(r) to r**13, Horner form
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    two_k = np.int64((np.int64(k) + 1023) << 52).view(np.float64)
    return p * two_k if x >= _EXP_UNDERFLOW else 0.0


@njit(inline="always", error_model="numpy")
def _log_1_to_3(t):  # pragma: no cover - compiled
    """``log(t)`` for ``t`` in ``[1, 3]`` (a soft-min's normaliser) to ~1e-16 absolute.

    ``[1, 3]`` is cut at ``3**(1/3)`` and ``3**(2/3)``; on each piece ``t = c * u`` with ``c`` the
    piece's geometric centre and ``log(u) = 2 atanh(s)``, ``s = (u - 1) / (u + 1)``, ``|s| < 0.092``.
    """
    if t < _LOG_SPLIT_1:
        inv_c = 3.0 ** (-1.0 / 6.0)
        log_c = _LN3 / 6.0
    elif t < _LOG_SPLIT_2:
        inv_c = 3.0 ** (-0.5)
        log_c = _LN3 / 2.0
    else:
        inv_c = 3.0 ** (-5.0 / 6.0)
        log_c = 5.0 * _LN3 / 6.0
    u = t * inv_c
    s = (u - 1.0) / (u + 1.0)
    s2 = s * s
    p = 1.0 / 17.0
    p = p * s2 + 1.0 / 15.0
    p = p * s2 + 1.0 / 13.0
    p = p * s2 + 1.0 / 11.0
    p = p * s2 + 1.0 / 9.0
    p = p * s2 + 1.0 / 7.0
    p = p * s2 + 1.0 / 5.0
    p = p * s2 + 1.0 / 3.0
    p = p * s2 + 1.0
    return log_c + 2.0 * s * p


# ------------------------------------------------------------------------------------------------
# one anti-diagonal (a contiguous run of cells x lanes); all arguments are 1-D views


@njit(error_model="numpy", nogil=True, cache=True)
def _forward_row(
    up, left, diag, cost, out, p_up, p_left, p_diag, inv_gamma, gamma
):  # pragma: no cover
    for k in range(out.shape[0]):
        a, b, c = up[k], left[k], diag[k]
        low = min(a, min(b, c))
        e_a = _exp_nonpositive((low - a) * inv_gamma)
        e_b = _exp_nonpositive((low - b) * inv_gamma)
        e_c = _exp_nonpositive((low - c) * inv_gamma)
        total = e_a + e_b + e_c  # in [1, 3]: the smallest predecessor has weight 1
        out[k] = cost[k] + low - gamma * _log_1_to_3(total)
        scale = 1.0 / total
        p_up[k] = e_a * scale
        p_left[k] = e_b * scale
        p_diag[k] = e_c * scale


@njit(error_model="numpy", nogil=True, cache=True)
def _alignment_row(e_down, p_down, e_right, p_right, e_diag, p_diag, out):  # pragma: no cover
    for k in range(out.shape[0]):
        out[k] = e_down[k] * p_down[k] + e_right[k] * p_right[k] + e_diag[k] * p_diag[k]


@njit(error_model="numpy", nogil=True, cache=True)
def _hvp_forward_row(
    z, p_up, p_left, p_diag, d_up, d_left, d_diag, d_out, q_out
):  # pragma: no cover
    for k in range(d_out.shape[0]):
        q = p_up[k] * d_up[k] + p_left[k] * d_left[k] + p_diag[k] * d_diag[k]
        d_out[k] = z[k] + q
        q_out[k] = q


@njit(error_model="numpy", nogil=True, cache=True)
def _hvp_backward_term(here, p, e, q, de, inv_gamma, out):  # pragma: no cover
    for k in range(out.shape[0]):
        out[k] += p[k] * (de[k] - e[k] * inv_gamma * (here[k] - q[k]))


# ------------------------------------------------------------------------------------------------
# one chunk of the batch


@njit(inline="always")
def _diagonal(t, m, n):  # pragma: no cover - compiled
    """First and last row index ``i`` of the anti-diagonal stored at row ``t``."""
    d = t - 2
    return max(0, d - n + 1), min(m - 1, d)


@njit(error_model="numpy", nogil=True, cache=True)
def _gather_diagonal(X, t, b0, lanes, out):  # pragma: no cover - compiled
    """Copy anti-diagonal ``t`` of ``X[b0:b0+lanes]`` into its skewed row ``out``.

    Consecutive diagonals read neighbouring elements of the same rows of ``X``, so the rows of a
    chunk stay in cache while the sweep crosses them.
    """
    m, n = X.shape[1], X.shape[2]
    i_lo, i_hi = _diagonal(t, m, n)
    for i in range(i_lo, i_hi + 1):
        j = t - 2 - i
        offset = (i + 1) * lanes
        for b in range(lanes):
            out[offset + b] = X[b0 + b, i, j]


@njit(error_model="numpy", nogil=True, cache=True)
def _scatter_diagonal(row, t, b0, lanes, X):  # pragma: no cover - compiled
    """Inverse of :func:`_gather_diagonal`: write skewed row ``t`` back into ``X``."""
    m, n = X.shape[1], X.shape[2]
    i_lo, i_hi = _diagonal(t, m, n)
    for i in range(i_lo, i_hi + 1):
        j = t - 2 - i
        offset = (i + 1) * lanes
        for b in range(lanes):
            X[b0 + b, i, j] = row[offset + b]


@njit(error_model="numpy", nogil=True, cache=True)
def _forward_chunk(D, b0, lanes, gamma, P, E, E_out, value, with_alignment):  # pragma: no cover
    m, n = D.shape[1], D.shape[2]
    width = (m + 2) * lanes
    inv_gamma = 1.0 / gamma
    r_back2 = np.full(width, np.inf)  # accumulated cost of diagonal t-2, t-1 and t
    r_back2[0:lanes] = 0.0  # the virtual cell (-1, -1)
    r_back1 = np.full(width, np.inf)
    r_here = np.empty(width)
    cost = np.empty(width)
    for t in range(2, m + n + 1):
        i_lo, i_hi = _diagonal(t, m, n)
        a, z = (i_lo + 1) * lanes, (i_hi + 2) * lanes
        _gather_diagonal(D, t, b0, lanes, cost)
        _forward_row(
            r_back1[a - lanes : z - lanes],
            r_back1[a:z],
            r_back2[a - lanes : z - lanes],
            cost[a:z],
            r_here[a:z],
            P[t, 0, a:z],
            P[t, 1, a:z],
            P[t, 2, a:z],
            inv_gamma,
            gamma,
        )
        r_here[a - lanes : a] = np.inf
        r_here[z : z + lanes] = np.inf
        P[t, :, a - lanes : a] = 0.0
        P[t, :, z : z + lanes] = 0.0
        r_back2, r_back1, r_here = r_back1, r_here, r_back2
    value[b0 : b0 + lanes] = r_back1[m * lanes : (m + 1) * lanes]
    if not with_alignment:
        return
    last = m + n
    P[last + 1 :, :, :width] = 0.0
    E[last + 1 :, :width] = 0.0
    E[last, (m - 1) * lanes : (m + 2) * lanes] = 0.0
    E[last, m * lanes : (m + 1) * lanes] = 1.0
    _scatter_diagonal(E[last], last, b0, lanes, E_out)
    for t in range(last - 1, 1, -1):
        i_lo, i_hi = _diagonal(t, m, n)
        a, z = (i_lo + 1) * lanes, (i_hi + 2) * lanes
        _alignment_row(
            E[t + 1, a + lanes : z + lanes],
            P[t + 1, 0, a + lanes : z + lanes],
            E[t + 1, a:z],
            P[t + 1, 1, a:z],
            E[t + 2, a + lanes : z + lanes],
            P[t + 2, 2, a + lanes : z + lanes],
            E[t, a:z],
        )
        E[t, a - lanes : a] = 0.0
        E[t, z : z + lanes] = 0.0
        _scatter_diagonal(E[t], t, b0, lanes, E_out)


@njit(error_model="numpy", nogil=True, cache=True)
def _hvp_chunk(P, E, Z, b0, lanes, gamma, dE_out):  # pragma: no cover - compiled
    m, n = Z.shape[1], Z.shape[2]
    rows, width = m + n + 3, (m + 2) * lanes
    inv_gamma = 1.0 / gamma
    dR = np.empty((rows, width))  # directional derivative of the accumulated cost
    Q = np.empty((rows, width))  # its P-weighted mean over each cell's predecessors
    z_row = np.empty(width)
    dR[0:2, :] = 0.0
    for t in range(2, m + n + 1):
        i_lo, i_hi = _diagonal(t, m, n)
        a, z = (i_lo + 1) * lanes, (i_hi + 2) * lanes
        _gather_diagonal(Z, t, b0, lanes, z_row)
        _hvp_forward_row(
            z_row[a:z],
            P[t, 0, a:z],
            P[t, 1, a:z],
            P[t, 2, a:z],
            dR[t - 1, a - lanes : z - lanes],
            dR[t - 1, a:z],
            dR[t - 2, a - lanes : z - lanes],
            dR[t, a:z],
            Q[t, a:z],
        )
        for X in (dR, Q):
            X[t, a - lanes : a] = 0.0
            X[t, z : z + lanes] = 0.0
    last = m + n
    Q[last + 1 :, :] = 0.0
    d_back2 = np.zeros(width)  # dE of diagonals t+2, t+1 and t
    d_back1 = np.zeros(width)
    d_here = np.empty(width)
    _scatter_diagonal(d_back1, last, b0, lanes, dE_out)
    for t in range(last - 1, 1, -1):
        i_lo, i_hi = _diagonal(t, m, n)
        a, z = (i_lo + 1) * lanes, (i_hi + 2) * lanes
        out = d_here[a:z]
        out[:] = 0.0
        here = dR[t, a:z]
        s, e = a + lanes, z + lanes  # the successor below (i+1, j) and diagonal (i+1, j+1)
        _hvp_backward_term(
            here, P[t + 1, 0, s:e], E[t + 1, s:e], Q[t + 1, s:e], d_back1[s:e], inv_gamma, out
        )
        _hvp_backward_term(
            here, P[t + 1, 1, a:z], E[t + 1, a:z], Q[t + 1, a:z], d_back1[a:z], inv_gamma, out
        )
        _hvp_backward_term(
            here, P[t + 2, 2, s:e], E[t + 2, s:e], Q[t + 2, s:e], d_back2[s:e], inv_gamma, out
        )
        d_here[a - lanes : a] = 0.0
        d_here[z : z + lanes] = 0.0
        _scatter_diagonal(d_here, t, b0, lanes, dE_out)
        d_back2, d_back1, d_here = d_back1, d_here, d_back2


# ------------------------------------------------------------------------------------------------
# drivers: one parallel task per chunk


@njit(parallel=True, cache=True)
def _forward_all(D, gamma, lanes, P, E, E_out, value, with_alignment):  # pragma: no cover
    batch = D.shape[0]
    for c in prange(P.shape[0]):
        b0 = c * lanes
        _forward_chunk(
            D, b0, min(lanes, batch - b0), gamma, P[c], E[c], E_out, value, with_alignment
        )


@njit(parallel=True, cache=True)
def _hvp_all(P, E, Z, gamma, lanes, dE_out):  # pragma: no cover
    batch = Z.shape[0]
    for c in prange(P.shape[0]):
        b0 = c * lanes
        _hvp_chunk(P[c], E[c], Z, b0, min(lanes, batch - b0), gamma, dE_out)


def chunk_lanes(batch: int, n_threads: int) -> int:
    """Batch columns per parallel chunk: enough chunks for every thread, at most 16 lanes
    (the rows of a chunk then stay in cache)."""
    return max(1, min(16, -(-batch // max(1, n_threads))))


def forward(
    D: np.ndarray, gamma: float, lanes: int, with_alignment: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Soft-DTW of the ``(batch, m, n)`` costs ``D`` (``m <= n`` keeps the skewed rows short).

    Returns ``value`` ``(batch,)`` float64, the skewed probabilities ``P`` and alignments ``E``
    (kept for :func:`hvp`; ``E`` is empty without ``with_alignment``) and ``E_out`` ``(batch, m,
    n)`` (the expected alignment, empty without ``with_alignment``), in ``D``'s dtype.
    """
    batch, m, n = D.shape
    chunks = -(-batch // lanes)
    rows, width = m + n + 3, (m + 2) * lanes
    P = np.empty((chunks, rows, 3, width), dtype=D.dtype)
    shape = (chunks, rows, width) if with_alignment else (chunks, 0, 0)
    E = np.empty(shape, dtype=D.dtype)
    E_out = np.empty((batch, m, n) if with_alignment else (0, 0, 0), dtype=D.dtype)
    value = np.empty(batch)
    _forward_all(D, float(gamma), lanes, P, E, E_out, value, with_alignment)
    return value, P, E, E_out


def hvp(P: np.ndarray, E: np.ndarray, Z: np.ndarray, gamma: float, lanes: int) -> np.ndarray:
    """Directional derivative ``(batch, m, n)`` of the expected alignment along ``Z``
    ``(batch, m, n)`` (= Hessian of the soft-DTW value times ``Z``), from :func:`forward`'s
    ``P`` and ``E``."""
    dE = np.empty(Z.shape, dtype=Z.dtype)
    _hvp_all(P, E, np.ascontiguousarray(Z, dtype=P.dtype), float(gamma), lanes, dE)
    return dE
