"""A structure's equations as CasADi functions: ``ẏ = f(t, y, p)`` and what solvers need of it.

:class:`OdeEquations` holds the symbolic right-hand side of one model structure — the
time ``t``, state ``y`` (m,) and parameters ``p`` (n_p,) as CasADi SX symbols and
``ẏ`` as an SX expression in them — and makes from it, once and on demand:

- :attr:`rhs`: ``f(t, y, p) -> ẏ`` (a CasADi ``Function``, evaluated on CasADi's
  virtual machine, or compiled to C with ``jit=True``);
- :meth:`flow`: CVODES integrators of ``dy/dτ = T f(τ T, y, p)`` on the normalised
  time ``τ ∈ [0, n]`` (the period ``T`` is an input, so one integrator serves every
  drive frequency), with or without the variational equations
  ``dΦ/dτ = T (∂f/∂y) Φ`` that give the flow map's Jacobian (the monodromy matrix).

Nothing here knows about wings: a system builds its expressions and hands them over.
Integrators are cached on the object, keyed by what defines them, so a sweep over
parameter values builds each one once.
"""

from __future__ import annotations

import logging
import shutil
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["IntegratorSettings", "OdeEquations", "failure_reason", "run_integrator"]

log = logging.getLogger(__name__)


_CVODES_CODES = ("CV_TOO_MUCH_WORK", "CV_CONV_FAILURE", "CV_ERR_FAILURE",
                 "CV_FIRST_RHSFUNC_ERR", "CV_RHSFUNC_FAIL", "CV_REPTD_RHSFUNC_ERR")  # fmt: skip


def failure_reason(exc: RuntimeError) -> str:
    """``"integration failed (…)"`` for a CasADi call that CVODES stopped: its return code
    (e.g. ``CV_TOO_MUCH_WORK``) if the error names one, else the error's last line."""
    text = str(exc)
    reason = next((c for c in _CVODES_CODES if c in text),
                  text.splitlines()[-1] if text else "CVODES failed")  # fmt: skip
    return f"integration failed ({reason})"


def run_integrator(F: ca.Function, x0, p):
    """``(xf, "")`` of one integrator call, or ``(None, reason)`` when CVODES stops
    (:func:`failure_reason`) or the state is not finite."""
    try:
        out = np.asarray(F(x0=x0, p=p)["xf"])
    except RuntimeError as exc:
        return None, failure_reason(exc)
    if not np.all(np.isfinite(out)):
        return None, "integration failed (non-finite state)"
    return out, ""


@dataclass(frozen=True)
class IntegratorSettings:
    """CVODES settings.

    Attributes
    ----------
    rtol, atol : relative and absolute local error tolerances [-, SI of the state]
    max_steps : internal steps allowed between two output times
    stiff : False (default): Adams–Moulton with functional iteration, no Jacobian — the
        fastest on the bundled flapping structures (drag-parity: 11 ms a period against
        43 ms with BDF and Newton, same tolerances); True: BDF with Newton iterations
        on CasADi's exact Jacobian, for stiff structures (very stiff springs or servos)
    """

    rtol: float = 1e-9
    atol: float = 1e-12
    max_steps: int = 200_000
    stiff: bool = False

    def options(self) -> dict:
        """The CasADi integrator options."""
        method = {} if self.stiff else {
            "linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"
        }  # fmt: skip
        return {
            **method,
            "reltol": float(self.rtol),
            "abstol": float(self.atol),
            "max_num_steps": int(self.max_steps),
            "error_on_fail": True,
            "show_eval_warnings": False,
            # the integrator's own Jacobians: CasADi's AD, not the C compiler
            "der_options": {"jit": False},
            # forward derivatives (sensitivities) under the same error control as the state
            "fsens_err_con": True,
        }


@dataclass
class OdeEquations:
    """The right-hand side of one model structure in CasADi SX (see the module docstring).

    Parameters
    ----------
    t : SX (1,) time [s]; y : SX (m,) state [SI]; p : SX (n_p,) parameters [SI]
    ydot : SX (m,) the state's rate, an expression in ``t``, ``y``, ``p``
    state_names : names of the m state components
    parameter_names : names of the n_p parameters
    outputs : dict of name -> SX expression in ``t``, ``y``, ``p`` (what studies report)
    build_seconds : how long building the expressions took [s] (for benchmarks)
    jit : bool
        Compile the functions to C (needs a C compiler; without one, the virtual machine
        with one log line). Compilation takes seconds per structure; it pays in sweeps.
    """

    t: ca.SX
    y: ca.SX
    p: ca.SX
    ydot: ca.SX
    state_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    outputs: dict = field(default_factory=dict)
    jit: bool = False
    build_seconds: float = 0.0
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def n_states(self) -> int:
        """m, the number of state components."""
        return int(self.y.numel())

    @property
    def n_parameters(self) -> int:
        """n_p, the number of parameters."""
        return int(self.p.numel())

    def memo(self, key, build):
        """``build()`` once per ``key``, kept with the equations (integrators and functions
        that solvers derive from them)."""
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    # -- functions ------------------------------------------------------------------------
    def _function_options(self) -> dict:
        if not self.jit:
            return {}
        if shutil.which("gcc") is None and shutil.which("cc") is None:
            if not self._cache.get("warned"):
                log.info("no C compiler found: the equations run on CasADi's virtual machine")
                self._cache["warned"] = True
            return {}
        return {
            "jit": True,
            "compiler": "shell",
            "jit_options": {"flags": ["-O2"], "verbose": False},
        }

    @property
    def rhs(self) -> ca.Function:
        """``f(t, y, p) -> ẏ``."""
        if "rhs" not in self._cache:
            self._cache["rhs"] = ca.Function(
                "rhs", [self.t, self.y, self.p], [self.ydot], ["t", "y", "p"], ["ydot"],
                self._function_options(),
            )  # fmt: skip
        return self._cache["rhs"]

    @property
    def jacobian(self) -> ca.Function:
        """``∂f/∂y (t, y, p)``, (m, m)."""
        if "jac" not in self._cache:
            J = ca.jacobian(self.ydot, self.y)
            self._cache["jac"] = ca.Function(
                "rhs_jacobian", [self.t, self.y, self.p], [J], ["t", "y", "p"], ["dydot_dy"],
                self._function_options(),
            )  # fmt: skip
        return self._cache["jac"]

    def output_function(self, names: tuple[str, ...]) -> ca.Function:
        """``(t, y, p) -> outputs`` for the named outputs, each flattened to a column."""
        key = ("out", names)
        if key not in self._cache:
            exprs = [ca.vec(self.outputs[n]) for n in names]
            self._cache[key] = ca.Function(
                "outputs", [self.t, self.y, self.p], exprs, ["t", "y", "p"], list(names),
                self._function_options(),
            )  # fmt: skip
        return self._cache[key]

    # -- integrators on the normalised time ---------------------------------------------
    def _scaled_dae(self, variational: bool):
        key = ("scaled", variational)
        if key not in self._cache:
            self._cache[key] = self._build_scaled_dae(variational)
        return self._cache[key]

    def _build_scaled_dae(self, variational: bool):
        tau = ca.SX.sym("tau")
        T = ca.SX.sym("T")
        f = ca.substitute(self.ydot, self.t, tau * T) * T
        x, ode = self.y, f
        if variational:
            m = self.n_states
            Phi = ca.SX.sym("Phi", m, m)
            J = ca.jacobian(f, self.y)
            x = ca.vertcat(self.y, ca.vec(Phi))
            ode = ca.vertcat(f, ca.vec(J @ Phi))
        return {"x": x, "p": ca.vertcat(self.p, T), "t": tau, "ode": ode}

    def _dae(self, variational: bool):
        """The scaled DAE for CVODES: SX expressions, or with ``jit`` one compiled C
        function (only the right-hand side is compiled; CVODES's Adams method needs no
        Jacobian, and BDF's comes from CasADi's AD of it on the virtual machine)."""
        dae = self._scaled_dae(variational)
        fopts = self._function_options()
        if not fopts:
            return dae
        key = ("dae", variational)
        if key not in self._cache:
            t0 = time.perf_counter()
            empty = ca.SX(0, 1)
            self._cache[key] = ca.Function(
                "dae_variational" if variational else "dae",
                [dae["t"], dae["x"], empty, dae["p"], empty],
                [dae["ode"], empty, empty, empty], ca.dyn_in(), ca.dyn_out(), fopts,
            )  # fmt: skip
            log.info("compiled the %s equations to C in %.1f s",
                     "variational" if variational else "state", time.perf_counter() - t0)  # fmt: skip
        return self._cache[key]

    def flow(self, grid: tuple[float, ...], variational: bool = False,
             settings: IntegratorSettings | None = None) -> ca.Function:  # fmt: skip
        """A CVODES integrator from ``τ = 0`` to the output times ``grid`` (in periods).

        Called as ``F(x0=..., p=vertcat(p, T))``; ``xf`` is (m, len(grid)) — or with
        ``variational``, (m + m², len(grid)), the flow map's Jacobian stacked column-major
        under the state.
        """
        settings = settings or IntegratorSettings()
        key = ("flow", tuple(float(g) for g in grid), variational, settings)
        if key not in self._cache:
            t0 = time.perf_counter()
            self._cache[key] = ca.integrator(
                "flow", "cvodes", self._dae(variational), 0.0, list(key[1]), settings.options()
            )
            log.debug("built a CVODES integrator in %.3f s", time.perf_counter() - t0)
        return self._cache[key]
