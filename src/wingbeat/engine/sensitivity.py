"""Derivatives of a forced periodic orbit with respect to its parameters, on CVODES.

For the flow map ``Φ(y₀; θ, T)`` over one period (:meth:`OdeEquations.flow`, normalised
time, the period ``T`` an input beside the parameters ``θ``) and its steady orbit
``Φ(y*) = y*``, along each of k parameter directions ``d = (dθ, dT)``:

- the orbit's start, by the implicit function theorem: ``dy* = −(M − I)⁻¹ ∂Φ/∂(θ, T) d``,
  with ``M = ∂Φ/∂y₀`` the monodromy matrix;
- the monodromy's derivative along the orbit, ``dM = ∂M/∂y₀ dy* + ∂M/∂(θ, T) d`` — what
  the Floquet multipliers' derivatives are made of (first-order eigenvalue perturbation).

Both come from one CasADi function: the variational flow ``(y, M)`` and its forward
derivative along ``(dy₀, d)``, which CVODES integrates with the orbit under one step
control (``fsens_err_con``: the tangents' error is controlled like the orbit's, which
matters where the tangent equations are less smooth than the orbit: the quasi-steady
drag's ``|w| w`` has a second derivative that jumps at stroke reversals).
The function is called twice: once with ``dy₀ = 0`` for ``∂Φ/∂(θ, T) d`` (then ``dy*``),
once with ``dy₀ = dy*`` for ``dM``; the second call's state part, ``M dy* + ∂Φ/∂(θ,T) d``,
equals ``dy*`` again, which the result reports as a consistency residual.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from wingbeat.engine.ode import IntegratorSettings, OdeEquations, failure_reason
from wingbeat.engine.solve import CONVERGED, _Status

__all__ = ["OrbitDerivatives", "orbit_derivatives"]


@dataclass(frozen=True)
class OrbitDerivatives(_Status):
    """Derivatives of a forced periodic orbit along k parameter directions.

    Attributes
    ----------
    state : (m,) the orbit's start y* [SI]
    monodromy : (m, m) M = ∂Φ/∂y₀ at y* [-]
    d_state : (m, k) dy* along each direction [SI per direction unit]
    d_monodromy : (k, m, m) dM along each direction
    closure : max |(M dy* + ∂Φ/∂(θ,T) d) − dy*| / max |dy*|, the implicit function rule's
        own residual on the second pass [-] (the tangents' integration error)
    samples : (n, m) the orbit at τ = 0, 1/(n − 1), …, 1 (t = τT) [SI], n = 0 unless asked
    d_samples : (n, m, k) their derivatives along each direction, at fixed τ (a sample's
        time moves with the period: t = τT)
    directions : (n_p + 1, k) the directions (θ then T rows), as given
    parameters : (n_p,) θ [SI]; period : T [s]; settings : the integrator's tolerances
    success, message
    """

    state: np.ndarray
    monodromy: np.ndarray
    d_state: np.ndarray
    d_monodromy: np.ndarray
    closure: float
    samples: np.ndarray
    d_samples: np.ndarray
    directions: np.ndarray
    parameters: np.ndarray
    period: float
    settings: IntegratorSettings
    success: bool
    message: str

    def to_xarray(self):
        """``d_state`` (state × direction) and ``d_monodromy`` as an ``xarray.Dataset``."""
        import xarray as xr

        return xr.Dataset(
            {"state": (("state_index",), self.state),
             "monodromy": (("row", "column"), self.monodromy),
             "d_state": (("state_index", "direction"), self.d_state),
             "d_monodromy": (("direction", "row", "column"), self.d_monodromy)},
            attrs={"status": self.status, "message": self.message, "period": self.period,
                   "closure": self.closure, "rtol": self.settings.rtol,
                   "atol": self.settings.atol},
        )  # fmt: skip


def _directional(eq: OdeEquations, settings: IntegratorSettings, k: int) -> ca.Function:
    """``(y₀, θT, dy₀, dθT) -> (flow end (m + m²), its derivative (m + m², k))``."""

    def build():
        m, n = eq.n_states, eq.n_parameters + 1
        F = eq.flow((1.0,), True, settings)
        y0, pT = ca.MX.sym("y0", m), ca.MX.sym("pT", n)
        dy0, dpT = ca.MX.sym("dy0", m, k), ca.MX.sym("dpT", n, k)
        x0 = ca.vertcat(y0, ca.DM(np.eye(m).ravel(order="F")))
        xf = F(x0=x0, p=pT)["xf"]
        dxf = ca.jtimes(xf, ca.vertcat(y0, pT), ca.vertcat(dy0, dpT))
        return ca.Function("orbit_directional", [y0, pT, dy0, dpT], [xf, dxf])

    return eq.memo(("directional", settings, k), build)


def _sampled(eq: OdeEquations, settings: IntegratorSettings, k: int, n: int) -> ca.Function:
    """``(y₀, θT, dy₀, dθT) -> (samples (m, n − 1), their derivative (m (n − 1), k))`` at
    τ = 1/(n − 1), …, 1."""

    def build():
        m, n_p = eq.n_states, eq.n_parameters + 1
        F = eq.flow(tuple(np.linspace(0.0, 1.0, n)[1:]), False, settings)
        y0, pT = ca.MX.sym("y0", m), ca.MX.sym("pT", n_p)
        dy0, dpT = ca.MX.sym("dy0", m, k), ca.MX.sym("dpT", n_p, k)
        xf = F(x0=y0, p=pT)["xf"]
        dxf = ca.jtimes(ca.vec(xf), ca.vertcat(y0, pT), ca.vertcat(dy0, dpT))
        return ca.Function("orbit_sampled", [y0, pT, dy0, dpT], [xf, dxf])

    return eq.memo(("sampled", settings, k, n), build)


def orbit_derivatives(
    eq: OdeEquations,
    y_star,
    period: float,
    p,
    directions,
    settings: IntegratorSettings | None = None,
    singular_tolerance: float = 1e-6,
    n_samples: int = 0,
) -> OrbitDerivatives:
    """Derivatives of the steady orbit through ``y_star`` along ``directions``.

    Parameters
    ----------
    eq : the structure's equations
    y_star : (m,) a point of the periodic orbit at t = 0 [SI] (e.g.
        :func:`~wingbeat.engine.solve.periodic_steady_state`'s ``state[0]``)
    period : forcing period T [s]
    p : (n_p,) parameters θ [SI]
    directions : (n_p + 1, k) directions in (θ, T); scale them to the parameters'
        magnitudes (``|θ_j| e_j``: per log-parameter) so the tangents are in state units
        and the integrator's absolute tolerance means the same for them as for the state
    settings : CVODES tolerances (the tangents are under the same step control)
    singular_tolerance : refused when a Floquet multiplier is this close to 1 [-]
    n_samples : also the orbit at this many equally spaced times over the period (both
        ends) and their derivatives (0: none; else ≥ 2)

    Returns
    -------
    OrbitDerivatives
        ``success`` False (NaN arrays, the reason in ``message``) if an integration
        fails or M − I is singular (a multiplier at 1: no isolated orbit).
    """
    settings = settings or IntegratorSettings()
    m, n = eq.n_states, eq.n_parameters + 1
    y = np.asarray(y_star, dtype=float).reshape(-1)
    p = np.asarray(p, dtype=float).reshape(-1)
    d = np.asarray(directions, dtype=float)
    if d.ndim == 1:
        d = d[:, None]
    if y.size != m or p.size != n - 1 or d.shape[0] != n:
        raise ValueError(f"y_star has {y.size} entries for {m} states, p {p.size} for "
                         f"{n - 1} parameters, directions {d.shape[0]} rows for {n} "
                         "(parameters then period)")  # fmt: skip
    k = d.shape[1]
    n_s = int(n_samples)
    if n_s == 1 or n_s < 0:
        raise ValueError(f"n_samples must be 0 (none) or at least 2, got {n_samples}")
    pT = np.concatenate([p, [float(period)]])
    G = _directional(eq, settings, k)

    def failed(msg):
        def nan(*shape):
            return np.full(shape, np.nan)

        return OrbitDerivatives(y, nan(m, m), nan(m, k), nan(k, m, m), float("nan"),
                                nan(n_s, m), nan(n_s, m, k), d, p, float(period), settings,
                                False, msg)  # fmt: skip

    def call(dy0):
        try:
            xf, dxf = G(y, pT, dy0, d)
        except RuntimeError as exc:
            return None, None, failure_reason(exc)
        xf, dxf = np.asarray(xf).reshape(-1), np.asarray(dxf).reshape(m + m * m, k)
        if not (np.all(np.isfinite(xf)) and np.all(np.isfinite(dxf))):
            return None, None, "integration failed (non-finite tangents)"
        return xf, dxf, ""

    xf, dxf, why = call(np.zeros((m, k)))
    if xf is None:
        return failed(why)
    mono = xf[m:].reshape((m, m), order="F")
    A = mono - np.eye(m)
    nearest = float(np.min(np.abs(np.linalg.eigvals(mono) - 1.0)))
    if nearest <= singular_tolerance:
        return failed(f"M − I is singular (a Floquet multiplier within {nearest:.1e} of 1: "
                      "no isolated orbit)")  # fmt: skip
    dy = -np.linalg.solve(A, dxf[:m])
    xf2, dxf2, why = call(dy)
    if xf2 is None:
        return failed(why)
    closure = float(np.max(np.abs(dxf2[:m] - dy)) / max(np.max(np.abs(dy)), 1e-300))
    dmono = np.stack([dxf2[m:, j].reshape((m, m), order="F") for j in range(k)])
    samples, d_samples = np.zeros((0, m)), np.zeros((0, m, k))
    if n_s:
        try:
            xs, dxs = _sampled(eq, settings, k, n_s)(y, pT, dy, d)
        except RuntimeError as exc:
            return failed(f"sampling: {failure_reason(exc)}")
        xs = np.asarray(xs).reshape((m, n_s - 1), order="F").T
        dxs = np.asarray(dxs).reshape((m, n_s - 1, k), order="F").transpose(1, 0, 2)
        samples = np.vstack([y, xs])
        d_samples = np.concatenate([dy[None], dxs], axis=0)
        if not (np.all(np.isfinite(samples)) and np.all(np.isfinite(d_samples))):
            return failed("sampling failed (non-finite tangents)")
    return OrbitDerivatives(y, mono, dy, dmono, closure, samples, d_samples, d, p,
                            float(period), settings, True, CONVERGED)  # fmt: skip
