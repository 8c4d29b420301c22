"""An independent reference for what the dashboard should draw.

The dashboard computes through vis_core's top-down continued fraction; here the equations of
motion (Eqs. 4-6 of Oliva et al. 1992) are solved directly as the dense complex linear system
A(ω)·X = b for every frequency (numpy.linalg.solve, LAPACK LU), a different algorithm:

    A[i,i]   = −ω²M_i + z_i + z_{i+1}       (z_{n+1} = 0: the top mass is free)
    A[i,i−1] = −z_i,  A[i,i+1] = −z_{i+1},  b[0] = z_1·Y0,  z_i = K_i(1 + jη_i) + jωC_i

LU with partial pivoting is normwise backward stable, so a stage whose |X_i| is many orders below
the largest component loses relative accuracy: we compare only where the reference is above
``DEEPEST_RELIABLE_DB`` (checked against the closed forms for n = 1 in test_reference_model).
"""

from __future__ import annotations

import numpy as np

#: Below this the dense solve is not trusted to 0.01 dB (its error is ~eps·max|X_i|/|X_n|).
DEEPEST_RELIABLE_DB = -250.0


def stage_responses(masses, stiffnesses, dampings, loss_factors, freq_hz) -> np.ndarray:
    """Complex X_i/Y0 of every stage i (rows, base first) at every frequency (columns)."""
    m = np.asarray(masses, float)
    n = m.size
    k = np.broadcast_to(np.asarray(stiffnesses, float), (n,))
    c = np.broadcast_to(np.asarray(dampings, float), (n,))
    eta = np.broadcast_to(np.asarray(loss_factors, float), (n,))
    w = 2 * np.pi * np.asarray(freq_hz, float)
    z = k[None, :] * (1 + 1j * eta[None, :]) + 1j * w[:, None] * c[None, :]  # (F, n)
    z_next = np.concatenate([z[:, 1:], np.zeros((w.size, 1))], axis=1)
    a = np.zeros((w.size, n, n), complex)
    idx = np.arange(n)
    a[:, idx, idx] = -(w[:, None] ** 2) * m[None, :] + z + z_next
    a[:, idx[1:], idx[:-1]] = -z[:, 1:]
    a[:, idx[:-1], idx[1:]] = -z[:, 1:]
    b = np.zeros((w.size, n, 1), complex)
    b[:, 0, 0] = z[:, 0]
    x = np.linalg.solve(a, b)[:, :, 0]  # (F, n)
    return x.T


def stage_db(design: dict, freq_hz, stage: int = -1) -> np.ndarray:
    """20·log10|X_stage/Y0| for ``design`` = dict(masses, stiffnesses, dampings, loss_factors)."""
    x = stage_responses(design["masses"], design["stiffnesses"], design["dampings"], design["loss_factors"], freq_hz)
    return 20 * np.log10(np.abs(x[stage]))


def uniform(n: int, mass: float, stiffness: float, damping: float, loss_factor: float = 0.0) -> dict:
    return {"masses": [mass] * n, "stiffnesses": [stiffness] * n, "dampings": [damping] * n,
            "loss_factors": [loss_factor] * n}


def assert_curve_matches(freq_hz, db_shown, db_expected, *, atol_db: float = 0.02, what: str = "curve") -> None:
    """The drawn curve equals the reference to ``atol_db`` wherever the reference is reliable.

    0.02 dB: both are double-precision solutions of the same equations (agreement ~1e-9 dB);
    the slack only covers float64 → JSON/binary transfer, which is exact, and the reference's
    loss of relative accuracy approaching DEEPEST_RELIABLE_DB.
    """
    f = np.asarray(freq_hz, float)
    shown = np.asarray(db_shown, float)
    expected = np.asarray(db_expected, float)
    assert shown.shape == expected.shape == f.shape, (shown.shape, expected.shape, f.shape)
    ok = expected > DEEPEST_RELIABLE_DB
    assert ok.sum() > 0.5 * f.size, f"{what}: too few reliable reference points to compare"
    err = np.abs(shown[ok] - expected[ok])
    worst = int(np.argmax(err))
    assert err[worst] <= atol_db, (
        f"{what}: differs from the independent solve by {err[worst]:.4g} dB at "
        f"{f[ok][worst]:.5g} Hz (shown {shown[ok][worst]:.6g} dB, expected {expected[ok][worst]:.6g} dB)"
    )


def isolation_frequency(freq_hz, db, target_db: float) -> float:
    """Lowest grid frequency above which the curve stays below ``target_db`` (nan if never)."""
    f = np.asarray(freq_hz, float)
    above = np.nonzero(np.asarray(db) >= target_db)[0]
    if above.size == 0:
        return float(f[0])
    if above[-1] == f.size - 1:
        return float("nan")
    return float(f[above[-1] + 1])
