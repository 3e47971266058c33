"""Modes of the hover three ways — Floquet, averaged, analytic — and rates measured from a flight.

Pure functions on arrays (no force model here): the experiment layer
(``flight``) supplies monodromy eigenvectors, averaged system matrices and the
simulated states at each stroke reversal.

* :func:`match_modes` pairs the modes of two models by their eigenvectors (the real invariant
  subspace of a real eigenvalue or a complex pair, states scaled, the largest principal cosine
  between subspaces, best overall assignment by ``scipy.optimize.linear_sum_assignment``), so a
  mode is set beside "the same" mode of the other model even where their eigenvalues differ a
  lot (which is the point of the comparison).
* :func:`fit_mode_rates` projects the departure from the periodic orbit at each wingbeat onto the
  Floquet eigenvectors, ``δx_k = Σ c_j,k v_j``, and fits ``ln |c_j,k|`` (and the unwrapped phase)
  against k by least squares over the wingbeats where the mode stands above round-off and the
  flight is still near the orbit: rate [1/s] = slope × n.
* :func:`identified_exponents` fits the one-wingbeat map itself to the flight's departures
  (least squares), without the Floquet eigenvectors: a check that does not share them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LONGITUDINAL8", "LATERAL8", "mode_group", "mode_kind", "match_modes", "ModeRate", "fit_mode_rates", "identified_exponents"]

#: State indices of the free-flight 8-vector (u, v, w, p, q, r, φ, θ).
LONGITUDINAL8 = (0, 2, 4, 7)
LATERAL8 = (1, 3, 5, 6)


def mode_group(vector: np.ndarray, scales: np.ndarray) -> str:
    """``longitudinal`` or ``lateral``: where most of the scaled eigenvector lies."""
    v = np.abs(np.asarray(vector) / scales)
    lon = np.linalg.norm(v[list(LONGITUDINAL8)])
    lat = np.linalg.norm(v[list(LATERAL8)])
    return "longitudinal" if lon >= lat else "lateral"


def mode_kind(lam: complex, tol: float = 1e-9) -> str:
    """subsidence, divergence, oscillation (stable/unstable) or neutral."""
    lam = complex(lam)
    if abs(lam.imag) > tol * max(1.0, abs(lam)):
        return "stable oscillation" if lam.real < 0 else "unstable oscillation"
    if abs(lam.real) <= tol:
        return "neutral"
    return "subsidence" if lam.real < 0 else "divergence"


def _mode_sets(lam: np.ndarray, tol: float = 1e-9) -> list[list[int]]:
    """Eigenvalue indices grouped into modes: a real eigenvalue alone, a complex pair together."""
    used, out = set(), []
    for i, z in enumerate(lam):
        if i in used:
            continue
        group = [i]
        if abs(z.imag) > tol * max(1.0, abs(z)):
            partner = min((k for k in range(len(lam)) if k not in used and k != i), key=lambda k: abs(lam[k] - np.conj(z)), default=None)
            if partner is not None:
                group.append(partner)
        used.update(group)
        out.append(group)
    return out


def _subspace(vectors: np.ndarray, group: list[int], scales: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, 1|2) of a mode's real invariant subspace, states scaled."""
    v = vectors[:, group[0]] / scales
    B = np.stack([v.real, v.imag], axis=1) if len(group) == 2 else np.real(v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))])))[:, None]
    q, _ = np.linalg.qr(B)
    return q


def match_modes(lam_a, vectors_a, lam_b, vectors_b, scales) -> tuple[np.ndarray, np.ndarray]:
    """For each eigenvalue of model a, the eigenvalue of model b that is the same mode.

    Modes (a real eigenvalue, or a complex pair) are compared by their real invariant subspaces
    (states scaled by ``scales``; the largest principal cosine between the subspaces) and
    assigned one to one by ``scipy.optimize.linear_sum_assignment``; a pair's two members map to
    the matched pair's members of the same sign of Im (or both to a matched real eigenvalue).
    Returns (index into b for each eigenvalue of a, or −1 when unmatched (n,), overlap (n,)).
    """
    lam_a, lam_b = np.asarray(lam_a), np.asarray(lam_b)
    sa, sb = _mode_sets(lam_a), _mode_sets(lam_b)
    Qa = [_subspace(np.asarray(vectors_a), g, scales) for g in sa]
    Qb = [_subspace(np.asarray(vectors_b), g, scales) for g in sb]
    cos = np.array([[np.linalg.svd(qa.T @ qb, compute_uv=False)[0] for qb in Qb] for qa in Qa])
    from scipy.optimize import linear_sum_assignment  # here: scipy.optimize costs ~0.7 s to import

    rows, cols = linear_sum_assignment(-cos)
    out = np.full(lam_a.size, -1)
    ov = np.zeros(lam_a.size)
    for r, c in zip(rows, cols):
        ga, gb = sa[r], sb[c]
        for i in ga:
            if len(gb) == 2:
                j = gb[0] if np.sign(lam_b[gb[0]].imag) == np.sign(lam_a[i].imag) else gb[1]
            else:
                j = gb[0]
            out[i] = j
            ov[i] = cos[r, c]
    return out, ov


@dataclass(frozen=True)
class ModeRate:
    """A mode's rate measured from a simulated flight: ``rate_1_s`` (growth > 0, decay < 0),
    ``omega_rad_s`` the fitted phase rate (0 for a real mode), over wingbeats ``first``…``last``
    (``n_points`` of them; 0 when the mode never stood above round-off: then NaN), ``rms_log``
    the fit's rms residual in ln |c|."""

    rate_1_s: float
    omega_rad_s: float
    first: int
    last: int
    n_points: int
    rms_log: float


def fit_mode_rates(deviation_beats: np.ndarray, vectors: np.ndarray, scales: np.ndarray, freq_hz: float, floor_rel: float = 1e-6, linear_limit: float = 0.05, min_points: int = 3) -> list[ModeRate]:
    """Rates of every mode (columns of ``vectors``, (8, 8) complex) from ``deviation_beats``
    (B+1, 8): the flight's departure from the periodic orbit at each stroke reversal.

    Samples used for mode j: its share |c_j,k| max|v_j/scale| above ``floor_rel`` of the
    initial scaled deviation (below, round-off and the eigenvectors' own errors dominate) and
    above 10 × (scaled deviation)² (the order of the map's quadratic terms, which feed every
    mode once a growing one is large), and the scaled deviation below ``linear_limit``.
    """
    d = np.asarray(deviation_beats, dtype=float)
    V = np.asarray(vectors)
    c = np.linalg.solve(V, d.T.astype(complex)).T  # (B+1, n)
    size = np.max(np.abs(d / scales), axis=1)
    floor = max(floor_rel * float(size[0]), 1e-13)
    out = []
    for jm in range(V.shape[1]):
        # The mode's share of the scaled deviation: |c_j| |v_j/scale|.
        share = np.abs(c[:, jm]) * np.max(np.abs(V[:, jm] / scales))
        # Quadratic terms of the map are of order size² (scaled units): the mode must stand
        # above them (and above round-off) for its own rate to show.
        ok = (share > floor) & (share > 10.0 * size**2) & (size < linear_limit)
        k = np.flatnonzero(ok)
        # The longest run of consecutive usable wingbeats from the first.
        if k.size:
            breaks = np.flatnonzero(np.diff(k) != 1)
            k = k[: breaks[0] + 1] if breaks.size else k
        if k.size < min_points:
            out.append(ModeRate(float("nan"), float("nan"), int(k[0]) if k.size else -1, int(k[-1]) if k.size else -1, int(k.size), float("nan")))
            continue
        y = np.log(np.abs(c[k, jm]))
        ph = np.unwrap(np.angle(c[k, jm]))
        G = np.stack([np.ones(k.size), k.astype(float)], axis=1)
        coef, *_ = np.linalg.lstsq(G, y, rcond=None)
        cph, *_ = np.linalg.lstsq(G, ph, rcond=None)
        rms = float(np.sqrt(np.mean((G @ coef - y) ** 2)))
        out.append(ModeRate(float(coef[1] * freq_hz), float(cph[1] * freq_hz), int(k[0]), int(k[-1]), int(k.size), rms))
    return out


def identified_exponents(deviation_beats: np.ndarray, scales: np.ndarray, freq_hz: float, linear_limit: float = 1e-3, max_beats: int = 12) -> np.ndarray:
    """Exponents [1/s] of the one-wingbeat map identified from a flight alone, without the
    Floquet eigenvectors: least squares ``δx_{k+1} = A δx_k`` over the first wingbeats (at most
    ``max_beats``, while the scaled deviation stays below ``linear_limit``), then ``ln eig(A) · n``.
    Needs a perturbation that excites every mode; NaN when fewer than 9 wingbeats qualify."""
    d = np.asarray(deviation_beats, dtype=float) / scales
    size = np.max(np.abs(d), axis=1)
    k = int(np.argmax(size >= linear_limit)) if np.any(size >= linear_limit) else d.shape[0]
    k = min(k, max_beats + 1)
    n = d.shape[1]
    if k < n + 1:
        return np.full(n, np.nan + 0j)
    X0, X1 = d[: k - 1], d[1:k]
    At, *_ = np.linalg.lstsq(X0, X1, rcond=None)
    mu = np.linalg.eigvals(At.T)
    return np.log(mu.astype(complex)) * freq_hz
