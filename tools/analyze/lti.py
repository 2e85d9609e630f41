"""Linear-systems numerics for the hover analysis, independent of the vehicle.

Central-difference Jacobians; frequency responses of state-space models; minimal realisation (balanced,
reachable then observable part) and the zeros, poles and gain of a SISO state space; gain and phase
margins and the -3 dB bandwidth of a sampled frequency response.
"""

from __future__ import annotations

import math

import numpy as np


def jacobian(fun, x0, eps_rel: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of fun (R^n -> R^m) at x0; steps eps_rel * max(1, |x_j|)."""
    x0 = np.asarray(x0, dtype=float)
    f0 = np.asarray(fun(x0), dtype=float)
    out = np.zeros((len(f0), len(x0)))
    for j in range(len(x0)):
        h = eps_rel * max(1.0, abs(x0[j]))
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        out[:, j] = (np.asarray(fun(xp)) - np.asarray(fun(xm))) / (2.0 * h)
    return out


def freq_response(A, B, C, D, pts) -> np.ndarray:
    """C (pI - A)^-1 B + D at each point p: (len(pts), n_out) for one input column... or the sum over inputs."""
    A = np.atleast_2d(A)
    n = A.shape[0]
    out = np.zeros((len(pts), C.shape[0] if B.shape[1] == 1 else B.shape[1]), dtype=complex)
    eye = np.eye(n)
    for k, p in enumerate(pts):
        if n:
            X = np.linalg.solve(p * eye - A, B.astype(complex))
            G = C @ X + D
        else:
            G = D.astype(complex)
        out[k] = G[:, 0] if B.shape[1] == 1 else G[0, :]
    return out


def _orth(M: np.ndarray, tol: float) -> np.ndarray:
    if M.size == 0:
        return M
    u, sv, _ = np.linalg.svd(M, full_matrices=False)
    if not len(sv) or sv[0] == 0.0:
        return u[:, :0]
    return u[:, sv > tol * sv[0]]


def _reachable_basis(A: np.ndarray, B: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the reachable subspace span[B, AB, A^2 B, ...] (grown one block at a time)."""
    n = A.shape[0]
    scale = max(1.0, float(np.max(np.abs(A))))
    Q = _orth(B, tol)
    for _ in range(n):
        grown = _orth(np.hstack([Q, (A / scale) @ Q]), tol)
        if grown.shape[1] == Q.shape[1]:
            break
        Q = grown
    return Q


def minreal_ss(A, B, C, D, tol: float = 1e-8):
    """Minimal realisation of (A, B, C, D): balance, keep the reachable then the observable part."""
    from scipy.linalg import matrix_balance

    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.shape[0] == 0:
        return A, B, C, D
    Ab, Tb = matrix_balance(A, permute=False)
    Ti = np.linalg.inv(Tb)
    Bb, Cb = Ti @ B, C @ Tb
    Q = _reachable_basis(Ab, Bb, tol)
    A1, B1, C1 = Q.T @ Ab @ Q, Q.T @ Bb, Cb @ Q
    O = _reachable_basis(A1.T, C1.T, tol)
    return O.T @ A1 @ O, O.T @ B1, C1 @ O, np.asarray(D, dtype=float)


def ss_zpk(A, B, C, D):
    """Zeros, poles, gain of a SISO state space, after a minimal realisation."""
    from scipy.linalg import eigvals

    A, B, C, D = minreal_ss(A, B, C, D)
    n = A.shape[0]
    if n == 0:
        return np.array([]), np.array([]), float(np.asarray(D).item())
    p = np.linalg.eigvals(A)
    # invariant zeros: finite generalised eigenvalues of the Rosenbrock pencil
    M = np.block([[A, B], [C, np.atleast_2d(D)]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        zz = eigvals(M, N)
    scale = max(1.0, float(np.max(np.abs(p))))
    z = np.array([v for v in zz if np.isfinite(v) and abs(v) < 100.0 * scale])  # the rest: numerical infinity
    # the gain from the response at a point away from poles and zeros
    s0 = 1j * 0.37 * scale + 0.1 * scale
    g = (C @ np.linalg.solve(s0 * np.eye(n) - A, B) + D).item()
    k = g * np.prod(s0 - p) / (np.prod(s0 - z) if len(z) else 1.0)
    return minreal_zpk(z, p, float(np.real(k)))


def minreal_zpk(z, p, k, tol: float = 1e-5):
    """Cancel zero/pole pairs closer than tol (relative to their size) - the modes an input or output
    of one axis does not touch (the other axes, the other rotors)."""
    z, p = list(np.atleast_1d(z)), list(np.atleast_1d(p))
    z = [v for v in z if np.isfinite(v)]
    out_z = []
    for zi in z:
        best = None
        for j, pj in enumerate(p):
            if abs(zi - pj) <= tol * max(1.0, abs(pj)):
                if best is None or abs(zi - pj) < abs(zi - p[best]):
                    best = j
        if best is None:
            out_z.append(zi)
        else:
            p.pop(best)
    return np.array(out_z), np.array(p), float(np.real(k))


def margins(w: np.ndarray, L: np.ndarray) -> dict:
    """Gain / phase margins of a loop gain sampled on an increasing frequency grid.

    pm_deg: the smallest phase margin over the gain crossovers (|L| = 1), at w_gc;
    gm_db: the smallest gain (increase) margin over the phase crossovers (phase = -180 deg mod 360) with |L| < 1;
    gm_low_db: the gain reduction margin at crossovers with |L| > 1 (conditionally stable loops, negative dB).
    """
    mag = np.abs(L)
    ph = np.degrees(np.unwrap(np.angle(L)))
    out = {"pm_deg": math.inf, "w_gc_rad_s": math.nan, "gm_db": math.inf, "w_pc_rad_s": math.nan,
           "gm_low_db": -math.inf, "w_pc_low_rad_s": math.nan}
    lm = np.log(mag)
    for k in np.nonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))[0]:
        f = lm[k] / (lm[k] - lm[k + 1])
        wc = math.exp(math.log(w[k]) + f * (math.log(w[k + 1]) - math.log(w[k])))
        phc = ph[k] + f * (ph[k + 1] - ph[k])
        pm = (phc + 180.0 + 180.0) % 360.0 - 180.0
        if pm < out["pm_deg"]:
            out["pm_deg"], out["w_gc_rad_s"] = float(pm), wc
    # phase crossings of -180 + 360 n
    shifted = (ph + 180.0) / 360.0
    cell = np.floor(shifted)
    for k in np.nonzero(cell[:-1] != cell[1:])[0]:
        level = max(cell[k], cell[k + 1])
        f = (level - shifted[k]) / (shifted[k + 1] - shifted[k])
        wc = math.exp(math.log(w[k]) + f * (math.log(w[k + 1]) - math.log(w[k])))
        mc = math.exp(lm[k] + f * (lm[k + 1] - lm[k]))
        g = -20.0 * math.log10(mc)
        if mc < 1.0 and g < out["gm_db"]:
            out["gm_db"], out["w_pc_rad_s"] = g, wc
        elif mc >= 1.0 and g > out["gm_low_db"]:
            out["gm_low_db"], out["w_pc_low_rad_s"] = g, wc
    return out


def bandwidth(w: np.ndarray, T: np.ndarray) -> float:
    """First frequency where |T| falls 3 dB below |T| at the lowest grid frequency (rad/s); NaN if never."""
    mag = np.abs(T)
    lim = mag[0] / math.sqrt(2.0)
    idx = np.nonzero(mag < lim)[0]
    if not len(idx):
        return math.nan
    k = int(idx[0])
    if k == 0:
        return float(w[0])
    f = (mag[k - 1] - lim) / (mag[k - 1] - mag[k])
    return float(math.exp(math.log(w[k - 1]) + f * (math.log(w[k]) - math.log(w[k - 1]))))


def frequency_grid(dt: float, n: int = 1500, w_min: float = 0.01) -> np.ndarray:
    return np.logspace(math.log10(w_min), math.log10(0.999 * math.pi / dt), n)
