"""Dryden turbulence (MIL-F-8785C), generated exactly at the decision rate.

Spectra (frozen turbulence flown through at airspeed V, tau = L / V):

    u (longitudinal):       H_u(s) ~ 1 / (1 + tau_u s)
    v, w (lateral, vertical): H(s) ~ (1 + sqrt(3) tau s) / (1 + tau s)^2

Intensities and scale lengths follow MIL-F-8785C:

* low altitude (h <= 1000 ft): sigma_w = 0.1 W20 with W20 = 15 / 30 / 45 kt for light /
  moderate / severe; sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4;
  L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft);
* medium/high altitude (h >= 2000 ft): sigma_u = sigma_v = sigma_w from the standard's
  probability-of-exceedance curves (light = 1e-2, moderate = 1e-3, severe = 1e-5), tabulated
  below against altitude; L_u = L_v = L_w = 1750 ft;
* in between: linear interpolation in altitude between the two at 1000 and 2000 ft.

Each component is a linear filter driven by white noise. Rather than discretising the filter
approximately, we discretise it exactly (matrix exponential and the Van Loan integral for the
noise covariance), start every filter in its stationary distribution, and scale the output to
unit variance analytically, so the samples at the decision times *are* samples of the
continuous Dryden process with exactly the specified sigma.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

FT = 0.3048
KT = 0.514444

#: Probability-of-exceedance table of MIL-F-8785C (Fig. 7 there): sigma (ft/s) vs altitude (ft).
_TABLE_ALT_FT = np.array([500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000,
                          75000, 80000], dtype=float)
_TABLE_SIGMA_FTPS = {
    "light": np.array([6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0, 0, 0, 0, 0], dtype=float),
    "moderate": np.array([8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0, 0, 0], dtype=float),
    "severe": np.array([15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1],
                       dtype=float),
}
_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
SEVERITIES = ("light", "moderate", "severe")


@dataclass(frozen=True)
class DrydenParameters:
    """Intensities (m/s) and scale lengths (m) of the three components (u, v, w)."""

    sigma_mps: tuple[float, float, float]
    scale_m: tuple[float, float, float]


def _low_altitude(h_ft: float, severity: str) -> tuple[np.ndarray, np.ndarray]:
    h = max(h_ft, 10.0)  # the formulas are singular at the ground; 10 ft is the spec's floor
    sigma_w = 0.1 * _W20_KT[severity] * KT
    ratio = 1.0 / (0.177 + 0.000823 * h) ** 0.4
    scale_uv = h / (0.177 + 0.000823 * h) ** 1.2
    return (np.array([sigma_w * ratio, sigma_w * ratio, sigma_w]),
            np.array([scale_uv, scale_uv, h]) * FT)


def _high_altitude(h_ft: float, severity: str) -> tuple[np.ndarray, np.ndarray]:
    sigma = np.interp(h_ft, _TABLE_ALT_FT, _TABLE_SIGMA_FTPS[severity]) * FT
    return np.full(3, sigma), np.full(3, 1750.0 * FT)


def dryden_parameters(altitude_m: float, severity: str) -> DrydenParameters:
    """MIL-F-8785C intensities and scale lengths at ``altitude_m`` for ``severity``."""
    if severity not in SEVERITIES:
        raise ValueError(f"severity must be one of {SEVERITIES}; got {severity!r}")
    if not 0 <= altitude_m <= 24000:
        raise ValueError(f"altitude_m must be in [0, 24000] m; got {altitude_m}")
    h_ft = altitude_m / FT
    if h_ft <= 1000:
        sigma, scale = _low_altitude(h_ft, severity)
    elif h_ft >= 2000:
        sigma, scale = _high_altitude(h_ft, severity)
    else:
        w = (h_ft - 1000.0) / 1000.0
        s_lo, l_lo = _low_altitude(1000.0, severity)
        s_hi, l_hi = _high_altitude(2000.0, severity)
        sigma, scale = (1 - w) * s_lo + w * s_hi, (1 - w) * l_lo + w * l_hi
    su, sv, sw = (float(v) for v in sigma)
    lu, lv, lw = (float(v) for v in scale)
    return DrydenParameters((su, sv, sw), (lu, lv, lw))


def _shaping_filter(tau: float, lateral: bool):
    """Continuous (A, B, C) of the u filter (first order) or the v/w filter (second order)."""
    if not lateral:
        return np.array([[-1.0 / tau]]), np.array([[1.0]]), np.array([[1.0]])
    a = np.array([[0.0, 1.0], [-1.0 / tau ** 2, -2.0 / tau]])
    b = np.array([[0.0], [1.0]])
    c = np.array([[1.0 / tau ** 2, np.sqrt(3.0) / tau]])
    return a, b, c


@dataclass(frozen=True)
class DiscreteFilter:
    """x_{k+1} = ad x_k + chol_q e_k (e ~ N(0, I)); y_k = c x_k has unit stationary variance.

    Attributes:
        ad: ``(n, n)``. chol_q: ``(n, n)`` Cholesky factor of the step's noise covariance.
        c: ``(n,)`` output row, scaled to unit variance. chol_p: ``(n, n)`` Cholesky factor of
        the stationary state covariance (to start in steady state).
    """

    ad: NDArray[np.float64]
    chol_q: NDArray[np.float64]
    c: NDArray[np.float64]
    chol_p: NDArray[np.float64]


def discretise(tau: float, lateral: bool, dt: float) -> DiscreteFilter:
    """Exact zero-order discretisation of a Dryden shaping filter at step ``dt``."""
    a, b, c = _shaping_filter(tau, lateral)
    n = a.shape[0]
    # Van Loan: expm([[-A, B B^T], [0, A^T]] dt) = [[., F12], [0, F22]]; Ad = F22^T,
    # Qd = Ad F12 (covariance of the integrated white noise over one step).
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -a
    block[:n, n:] = b @ b.T
    block[n:, n:] = a.T
    f = expm(block * dt)  # scipy.linalg.expm (Pade with scaling and squaring)
    ad = f[n:, n:].T
    qd = ad @ f[:n, n:]
    qd = 0.5 * (qd + qd.T)
    # Stationary covariance: P = Ad P Ad^T + Qd, solved as a linear system.
    p = np.linalg.solve(np.eye(n * n) - np.kron(ad, ad), qd.ravel()).reshape(n, n)
    p = 0.5 * (p + p.T)
    scale = 1.0 / np.sqrt(float((c @ p @ c.T)[0, 0]))
    return DiscreteFilter(ad=ad, chol_q=np.linalg.cholesky(qd + 1e-300 * np.eye(n)),
                          c=(c * scale).ravel(),
                          chol_p=np.asarray(np.linalg.cholesky(p), dtype=np.float64))
