"""wingbeat's numerical engine on CasADi and SUNDIALS (layer 0: numpy, scipy, casadi only).

- :mod:`wingbeat.engine.tree` — a model's numbers as one parameter vector, and the model
  with symbols in their place (equations built once per structure);
- :mod:`wingbeat.engine.linalg` — symbolic Cholesky solves for mass matrices;
- :mod:`wingbeat.engine.ode` — :class:`OdeEquations`, a structure's right-hand side and
  its CVODES integrators (with the variational equations);
- :mod:`wingbeat.engine.solve` — :func:`simulate` and :func:`periodic_steady_state`;
- :mod:`wingbeat.engine.orbit` — autonomous periodic orbits;
- :mod:`wingbeat.engine.sensitivity` — a forced orbit's and its monodromy's derivatives
  along parameter directions (CVODES forward sensitivities, the implicit function rule).
"""

from wingbeat.engine.ode import IntegratorSettings, OdeEquations
from wingbeat.engine.sensitivity import OrbitDerivatives, orbit_derivatives
from wingbeat.engine.solve import Orbit, Trajectory, periodic_steady_state, simulate

__all__ = [
    "IntegratorSettings",
    "OdeEquations",
    "Orbit",
    "OrbitDerivatives",
    "Trajectory",
    "orbit_derivatives",
    "periodic_steady_state",
    "simulate",
]
