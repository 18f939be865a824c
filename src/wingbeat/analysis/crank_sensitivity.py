"""Sensitivities of a crank drive's autonomous steady orbit (the flapping period is set by
the motion itself), by the implicit function theorem on the crank-angle return map.

A crank drive (:class:`~wingbeat.dynamics.crank_drive.CrankDrive`, or a flapping system
with one advancing crank coordinate) is integrated in the crank angle θ: z = (t, θ̇),
dz/dθ = (1/θ̇, θ̈/θ̇). One crank turn maps the rate at θ₀ to the rate one turn later,
P(ω, p) = θ̇(θ₀ + 2π; ω, p), and the steady orbit is its fixed point ω* = P(ω*, p); the
period is the time that turn took, T = t(θ₀ + 2π). Because the crank angle is the
independent variable, the autonomous orbit is a fixed point over a fixed interval — the
period is an output of the turn, not an unknown of the root — and its derivative is the
forced case's (docs/models.md section 31) in one dimension:

    dω*/dp = (∂P/∂p) / (1 − ∂P/∂ω),

with ∂P/∂ω the orbit's non-trivial Floquet multiplier. Each metric M(ω, p) computed from
one sampled turn (the frequency 1/T, the motor torque and speed peaks, the wing's stroke peak to peak) then has the total
derivative dM/dp = ∂M/∂ω dω*/dp + ∂M/∂p. Both partials are forward-mode autodiff
through the turn's integration (diffrax ``DirectAdjoint``); ω* itself comes from the
Newton solve of the return map without a derivative through its iterations.

Peaks are the sampled maximum refined by the parabola through it and its neighbours
(:func:`wingbeat.analysis.sensitivity.refined_peak`): the bare sampled maximum has a
kink wherever two samples tie.
"""

from __future__ import annotations

import functools

import diffrax
import jax
import jax.numpy as jnp

from wingbeat.analysis.crank_orbit import DEFAULT_TOL, _angle_map_orbit, _return_map, _signals
from wingbeat.analysis.crank_orbit import _turn as _crank_turn
from wingbeat.analysis.sensitivity import refined_peak

__all__ = ["CRANK_METRICS", "crank_orbit_metrics", "crank_orbit_sensitivities"]

#: The metrics of a crank drive's steady orbit, name -> SI unit (the sweep's names).
CRANK_METRICS = {"frequency": "Hz", "max_motor_torque": "N m", "max_motor_speed": "rad/s",
                 "stroke_pp": "rad"}  # fmt: skip


def _metrics(model, omega, thetas, rtol, atol):
    zs = _crank_turn(model, omega, 0.0, rtol, atol, diffrax.SaveAt(ts=thetas)).ys
    sig = _signals(model, thetas, zs[:, 1])
    torque = jnp.abs(sig["motor_torque"][:-1])  # last sample = first (one full turn)
    speed = jnp.abs(sig["motor_speed"][:-1])
    phi = sig["phi"][:-1]
    value = jnp.stack([1.0 / zs[-1, 0], refined_peak(torque), refined_peak(speed),
                       refined_peak(phi) + refined_peak(-phi)])  # fmt: skip
    return value, jnp.all(jnp.isfinite(zs))


@functools.partial(jax.jit, static_argnames=("n_samples", "warm_turns", "max_newton"))
def crank_orbit_metrics(model, n_samples=361, rtol=DEFAULT_TOL, atol=DEFAULT_TOL, warm_turns=3,
                        max_newton=40):  # fmt: skip
    """The steady orbit's :data:`CRANK_METRICS` (peaks refined) without derivatives, its
    Floquet multiplier and success: ``(value (4,), multiplier, ok)``. The primal of
    :func:`crank_orbit_sensitivities`, for difference checks of it."""
    omega, _, _, _, mu, ok = _angle_map_orbit(model, 0.0, rtol, atol, warm_turns, max_newton)
    thetas = jnp.linspace(0.0, 2.0 * jnp.pi, int(n_samples))
    value, fin = _metrics(model, omega, thetas, rtol, atol)
    return value, mu, ok & fin & jnp.all(jnp.isfinite(value))


@functools.partial(
    jax.jit, static_argnames=("build", "n_samples", "warm_turns", "max_newton")
)  # fmt: skip
def crank_orbit_sensitivities(build, p, data, n_samples=361, rtol=DEFAULT_TOL, atol=DEFAULT_TOL,
                              warm_turns=3, max_newton=40):  # fmt: skip
    """Metrics of the steady orbit of ``build(p, data)`` and their exact Jacobian in p.

    Parameters
    ----------
    build : hashable callable ``(p, data) -> crank system`` (e.g. the design expansion of
        :mod:`wingbeat.studies.sensitivity`); static, so one compilation per structure
    p : (n_p,) parameters [SI]; data : arrays of the build (not differentiated)
    n_samples : crank-angle samples of one turn for the peaks
    rtol, atol : integration tolerances [-]

    Returns
    -------
    value : (4,) :data:`CRANK_METRICS` [Hz, N m, rad/s, rad]
    jacobian : (4, n_p) dM/dp [metric SI unit per parameter SI unit]
    multiplier : the non-trivial Floquet multiplier ∂P/∂ω [-]
    ok : bool (Newton, integrations and every number finite)
    """
    p = jnp.asarray(p, dtype=float)
    model = build(jax.lax.stop_gradient(p), data)
    omega, _, _, _, _, ok = _angle_map_orbit(model, 0.0, rtol, atol, warm_turns, max_newton)
    omega = jax.lax.stop_gradient(omega)

    def turn(w, q):
        return _return_map(build(q, data), w, 0.0, rtol, atol)[0]

    p_w, p_p = jax.jacfwd(turn, argnums=(0, 1))(omega, p)
    domega = p_p / (1.0 - p_w)
    thetas = jnp.linspace(0.0, 2.0 * jnp.pi, int(n_samples))

    def metrics(w, q):
        return _metrics(build(q, data), w, thetas, rtol, atol)[0]

    value, fin = _metrics(model, omega, thetas, rtol, atol)
    m_w, m_p = jax.jacfwd(metrics, argnums=(0, 1))(omega, p)
    jac = m_w[:, None] * domega[None, :] + m_p
    ok = ok & fin & jnp.all(jnp.isfinite(value)) & jnp.all(jnp.isfinite(jac))
    return value, jac, p_w, ok
