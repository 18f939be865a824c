"""The one interface every aerodynamic model implements: ``loads(motion) -> (force_W, moment_W)``.

A system hands each wing's aerodynamic model a :class:`WingMotion` — the wing's stroke
and rotation angles and rates, its angular velocity in wing axes and the rotation from
wing to stroke axes — and gets back the aerodynamic force and moment on the wing in
wing axes W, the moment about the W origin (on the hinge, nearest the stroke axis).
Each model reads what it needs: the passive-rotation models the angular velocity, the
stroke-plane models the stroke angle and rate (and an angle of attack of their own),
the closed-form stroke torque only φ̇. Frames: ``docs/conventions.md``.

A model with internal states (unsteady aerodynamics) also has ``n_states > 0``,
``loads(motion, z)`` and ``state_rate(motion, z) -> ż``; the system appends its states
to the system state, after ``(q, q̇)``, and the solvers see one ordinary state vector.
"""

from __future__ import annotations

from typing import NamedTuple

import jax


class WingMotion(NamedTuple):
    """Kinematic state of one wing (arrays, SI).

    Attributes
    ----------
    phi, psi : stroke and rotation angles [rad]
    phi_dot, psi_dot : their rates [rad/s]
    omega_W : (3,) angular velocity in wing axes [rad/s]
    R_SW : (3, 3) rotation from wing axes W to stroke axes S (``v_S = R_SW v_W``)
    """

    phi: jax.Array
    psi: jax.Array
    phi_dot: jax.Array
    psi_dot: jax.Array
    omega_W: jax.Array
    R_SW: jax.Array


def n_states(model) -> int:
    """Number of internal states of an aerodynamic model (0 if it has none, or is None)."""
    return int(getattr(model, "n_states", 0)) if model is not None else 0
