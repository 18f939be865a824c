"""Rigid wings on the balance-bar differential: mass matrix, energy, EOM, constraints, loads.

Model: the Drag PARITy-like representative system (SI): two wings with a non-zero
product of inertia, passive hinges, a ``BalanceBarDifferential`` and one linear piezo
actuator driven at 110 Hz. Three coordinate sets:

- ``parity``: q = (x, q2, ψ_L, ψ_R), the bar free;
- ``reduced``: q = (x, ψ_L, ψ_R), the bar frozen at q2 = 0;
- ``baseline``: the four parity coordinates plus a multiplier enforcing φ_L = φ_R.

Independent references:

- the equations of motion are re-derived from scratch with sympy (test-only
  dependency): linkage closed form in the real transmission plane, flexure angles
  from the link directions, ω_W = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ), T = Σ ½ωᵀIω,
  V = ½Σκθ² + ½Σκ_h ψ² + ½k_a x², and M = ∂²T/∂q̇², bias = (∂²T/∂q̇∂q) q̇ − ∂T/∂q + ∂V/∂q
  by symbolic differentiation;
- conservation of T + V without aero and drive, and the pointwise power balance
  dE/dt = F ẋ + Σ M_aero·ω with them;
- the body loads against central differences of an angular momentum and a
  centre-of-mass velocity built here in numpy along a simulated trajectory.

Compile time: ``eqx.filter_jit`` treats Python floats as static, so every parameter
change would recompile. All systems are converted to 0-d array leaves (``_arrays``);
aero is switched off by ρ = 0 and the drive by a zero amplitude (both leaves), so each
coordinate set compiles one evaluation function and one integrator, shared by all tests.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX)
from wingbeat.actuators.piezo import LinearPiezoActuator
from wingbeat.aero.added_mass import AddedMass
from wingbeat.aero.passive import LumpedPassiveAero, PassiveAeroIntegrals
from wingbeat.aero.quasi_steady import RHO_AIR
from wingbeat.dynamics.flapping import (
    DragParityKinematics,
    FlappingSystem,
    SinusoidalVoltage,
    StrokeLock,
    Wing,
)
from wingbeat.errors import DesignError
from wingbeat.geometry.planform import Rectangular
from wingbeat.mechanisms.differential import BalanceBarDifferential

# ---- constants of the test model (SI) --------------------------------------------------
MGMM2 = 1e-12  # mg mm² in kg m²
I_WING = np.array([[4.2, 1.56, 0.0], [1.56, 46.3, 0.0], [0.0, 0.0, 50.5]]) * MGMM2
# a second, different wing (all six inertia entries non-zero) for asymmetric cases
I_WING_2 = np.array([[5.0, -2.0, 0.3], [-2.0, 40.3, 0.1], [0.3, 0.1, 45.5]]) * MGMM2
WING_MASS, CENTER = 6e-7, np.array([8e-3, 2.2e-3, 0.0])
K_HINGE, K_HINGE_2 = 5e-6, 6.5e-6
ELL, D, B = 0.3e-3, 2e-3, 0.5e-3
K_FLEX = 8e-6
# distinct flexure stiffnesses (FLEXURE_NAMES order) for the symbolic comparison
K_FLEX_ASYM = np.array([6.0, 7.0, 9.0, 8.0, 5.0, 10.0, 4.0]) * 1e-6  # catches index mix-ups
K_ACT, F_PER_V = 467.0, 1.2e-3
V_AMP, FREQ = 100.0, 110.0
PERIOD = 1.0 / FREQ


def _arrays(tree):
    """Same module with 0-d float arrays as leaves (shared jit compilation, see above)."""
    return jax.tree_util.tree_map(lambda v: jnp.asarray(v, dtype=float), tree)


def make_wing(inertia=I_WING, hinge=K_HINGE, chord=4.5e-3, rho=RHO_AIR):
    aero = LumpedPassiveAero(
        PassiveAeroIntegrals.from_planform(Rectangular(span=16e-3, chord=chord)), rho=rho
    )
    return Wing(
        inertia_W=jnp.asarray(inertia),
        mass=WING_MASS,
        center_W=jnp.asarray(CENTER),
        hinge_stiffness=hinge,
        aero=aero,
    )


def make_system(kind, wings=None, kappa=None, amplitude=V_AMP, rho=RHO_AIR):
    """``kind`` in {"parity", "reduced", "baseline"}; array leaves throughout."""
    tr = BalanceBarDifferential(crank_length=ELL, coupler_length=D, bar_half_length=B)
    kin = DragParityKinematics(tr, reduced=(kind == "reduced"))
    if wings is None:
        wings = (make_wing(rho=rho), make_wing(rho=rho))
    kappa = np.full(7, K_FLEX) if kappa is None else kappa
    sys = FlappingSystem(
        kin,
        tuple(wings),
        jnp.asarray(kappa),
        (LinearPiezoActuator(K_ACT, F_PER_V),),
        (SinusoidalVoltage(amplitude, FREQ),),
        constraint=StrokeLock(kin) if kind == "baseline" else None,
    )
    return _arrays(sys)


def asymmetric_wings(rho=RHO_AIR):
    return (make_wing(rho=rho), make_wing(I_WING_2, K_HINGE_2, chord=5.5e-3, rho=rho))


# ---- compiled evaluations (one compilation per coordinate set) --------------------------
@eqx.filter_jit
def _evaluate(sys, t, q, qd, with_body_loads=False):
    """Everything the tests need at one state (not vmapped: vmap doubles compile time)."""
    y = jnp.concatenate([q, qd])
    qdd, lam = sys.solve_accelerations(t, q, qd)
    _, m_W = sys.aero_loads(q, qd)
    out = dict(
        M=sys.mass_matrix(q),
        qdd=qdd,
        lam=lam,
        Q=sys.generalized_forces(t, q, qd),
        F=sys.actuator_forces(t, q, qd),
        m_W=m_W,
        omega=sys.angular_velocities(q, qd),
        # ω_i for q̇ = e_j, shape (n, wings, 3)
        unit_omega=jax.vmap(lambda e: sys.angular_velocities(q, e))(jnp.eye(q.shape[0])),
        # dE/dt along the motion, ẏ = (q̇, q̈)
        dEdt=jax.grad(sys.energy)(y) @ jnp.concatenate([qd, qdd]),
    )
    if with_body_loads:
        out.update({k: v for k, v in sys.body_loads(t, y).items() if k != "multiplier"})
    return out


def ev(sys, t, q, qd):
    """Evaluate at a batch of states, stacked; body loads for the parity set only."""
    t, q, qd = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (t, q, qd))
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    body = sys.constraint is None and not sys.kinematics.reduced
    rows = [
        _evaluate(sys, jnp.asarray(t[k]), jnp.asarray(q[k]), jnp.asarray(qd[k]), body)
        for k in range(len(t))
    ]
    return {key: np.stack([np.asarray(r[key]) for r in rows]) for key in rows[0]}


N_BATCH = 8  # states per batch


@eqx.filter_jit
def _integrate(sys, y0, ts, rtol, atol):
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(sys.vector_field),
        diffrax.Dopri8(),
        ts[0],
        ts[-1],
        1e-6,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=200_000,
    )
    return sol.ys, sol.result == diffrax.RESULTS.successful


def integrate(sys, y0, ts, rtol=1e-11, atol=1e-15):
    ys, ok = _integrate(sys, jnp.asarray(y0), jnp.asarray(ts), jnp.asarray(rtol), jnp.asarray(atol))
    assert bool(ok)
    return np.asarray(ys)


def random_states(n_coords, n=6, seed=0, t_max=PERIOD):
    """States inside the linkage's assembly range: |x| ≤ 0.1 mm, |q2| ≤ 0.1 rad, |ψ| ≤ 1."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, t_max, n)
    x, xd = rng.uniform(-1e-4, 1e-4, n), rng.uniform(-0.1, 0.1, n)
    q2, q2d = rng.uniform(-0.1, 0.1, n), rng.uniform(-60.0, 60.0, n)
    psi, psid = rng.uniform(-1.0, 1.0, (n, 2)), rng.uniform(-600.0, 600.0, (n, 2))
    if n_coords == 3:
        return t, np.column_stack([x, psi]), np.column_stack([xd, psid])
    return t, np.column_stack([x, q2, psi]), np.column_stack([xd, q2d, psid])


# ---- module fixtures -------------------------------------------------------------------
@pytest.fixture(scope="module")
def systems():
    return {kind: make_system(kind) for kind in ("parity", "reduced", "baseline")}


# ---- a. mass matrix --------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["parity", "reduced", "baseline"])
def test_mass_matrix_symmetric_positive_definite(systems, kind):
    sys = systems[kind]
    n = 3 if kind == "reduced" else 4
    t, q, qd = random_states(n, n=N_BATCH, seed=1)
    out = ev(sys, t, q, qd)
    for M in out["M"]:
        scale = np.sqrt(np.outer(np.diag(M), np.diag(M)))  # entries span 1e-12 … 1e-3
        assert np.all(np.abs(M - M.T) <= 1e-14 * scale)  # Hessian symmetry up to rounding
        assert np.all(np.diag(M) > 0.0)
        # positive definite: the scaled matrix (unit diagonal) has all eigenvalues > 0
        eig = np.linalg.eigvalsh(M / scale)
        assert eig.min() > 1e-3, eig


def test_baseline_mass_matrix_is_the_parity_one(systems):
    t, q, qd = random_states(4, n=N_BATCH, seed=2)
    a, b = ev(systems["parity"], t, q, qd), ev(systems["baseline"], t, q, qd)
    np.testing.assert_array_equal(a["M"], b["M"])


def _direct_terms(kinetic, q, qd):
    """The textbook Euler–Lagrange terms of T(q, q̇): Hessian M and (∂²T/∂q̇∂q) q̇ − ∂T/∂q
    with the mixed derivative as a full Jacobian (independent of lagrange.py's JVP form)."""
    M = jax.hessian(kinetic, argnums=1)(q, qd)
    mixed = jax.jacfwd(jax.grad(kinetic, argnums=1), argnums=0)(q, qd)
    return M, mixed @ qd - jax.grad(kinetic, argnums=0)(q, qd)


def test_lagrange_terms_through_a_map_equal_the_direct_ones():
    """lagrange.mapped_terms (chain rule through a = h(q)) and velocity_terms (one JVP)
    against the Hessians of T(q, q̇) = T̃(h(q), ∂h/∂q q̇), for a generic nonlinear map."""
    from wingbeat.dynamics import lagrange

    def h(q):
        return jnp.stack([jnp.sin(q[0]) + q[1] ** 2, q[1] * q[2], jnp.cos(q[2]) + q[0],
                          q[0] * q[1] * q[2]])  # fmt: skip

    def K(a):  # configuration-dependent, positive definite
        B = jnp.array([[1.0, a[0], 0.0, a[3]], [0.0, 1.0, a[1], 0.0],
                       [a[2], 0.0, 1.0, a[0] * a[1]], [0.0, 0.0, 0.0, 1.0]])  # fmt: skip
        return B.T @ B + jnp.eye(4)

    def T_a(a, ad):
        return 0.5 * ad @ K(a) @ ad

    def T_q(q, qd):
        return T_a(h(q), jax.jvp(h, (q,), (qd,))[1])

    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd = jnp.asarray(rng.normal(size=3)), jnp.asarray(rng.normal(size=3))
        M0, b0 = _direct_terms(T_q, q, qd)
        for mass in (None, lambda a, ad: K(a)):
            M, b = lagrange.mapped_terms(h, T_a, q, qd, mass=mass)
            np.testing.assert_allclose(M, M0, rtol=1e-12, atol=1e-12 * np.abs(M0).max())
            np.testing.assert_allclose(b, b0, rtol=1e-12, atol=1e-12 * np.abs(b0).max())
        np.testing.assert_allclose(
            lagrange.velocity_terms(T_q, None, q, qd), b0, rtol=1e-12, atol=1e-14
        )


@pytest.mark.parametrize("kind", ["parity", "baseline"])
def test_flapping_equations_equal_the_direct_hessians(systems, kind):
    """FlappingSystem's fast path (through the wing angles) equals the direct Hessians of
    its kinetic energy T(q, q̇) at random states."""
    sys = systems[kind]
    _, q, qd = random_states(4, n=4, seed=5)
    for qi, qdi in zip(q, qd, strict=True):
        qi, qdi = jnp.asarray(qi), jnp.asarray(qdi)
        M0, b0 = _direct_terms(sys.kinetic_energy, qi, qdi)
        b0 = b0 + jax.grad(sys.potential_energy)(qi)
        M, b = sys._mass_and_bias(qi, qdi)
        np.testing.assert_allclose(M, M0, rtol=1e-10, atol=1e-12 * np.abs(M0).max())
        np.testing.assert_allclose(b, b0, rtol=1e-10, atol=1e-12 * np.abs(b0).max())


# ---- c. independent symbolic derivation -------------------------------------------------
class SympyModel:
    """Euler–Lagrange equations of the parity system, derived with sympy from scratch.

    Linkage in the real transmission plane (X along the actuator, Y lateral, right +):
    bar ends ``E_R = (x + b sin q2, b cos q2)``, ``E_L = (x − b sin q2, −b cos q2)``,
    crank pivots ``G_R = (d, b − ℓ)``, ``G_L = (d, −(b − ℓ))``, crank tips
    ``C_R = G_R + ℓ(sin φ_R, cos φ_R)``, ``C_L = G_L + ℓ(sin φ_L, −cos φ_L)``. Loop
    closure |C − E| = d with P = G − E reads ``P_x sin φ ± P_y cos φ = K``,
    ``K = (d² − ℓ² − |P|²)/(2ℓ)`` (+ right, − left), solved on the branch through the
    rest pose: ``φ = atan2(P_x, ±P_y) − acos(K/|P|)``.

    Flexure angles (relative link directions minus rest values, see test_differential):
    with coupler directions Γ = atan2(C − E), bar directions ±π/2 − q2 and crank
    directions π/2 − φ_R, φ_L − π/2:
    ``θ = (−q2, Γ_R + q2, −φ_R − Γ_R, −φ_R, Γ_L + q2, φ_L − Γ_L, φ_L)``.

    To keep expressions small, φ_L, φ_R, Γ_L, Γ_R enter T and V as undefined functions of
    (x, q2); their values and first and second partial derivatives are evaluated from
    the closed forms (mpmath, 40 digits) and substituted numerically.
    """

    def __init__(self):
        sp = pytest.importorskip("sympy")
        self._mpmath = pytest.importorskip("mpmath")  # a sympy dependency
        b, d, ell, ka = sp.symbols("b d ell k_a")
        kap = sp.symbols("kappa0:7")
        kh = sp.symbols("kh_L kh_R")
        inertia = [sp.symbols(f"I{s}_xx I{s}_xy I{s}_xz I{s}_yy I{s}_yz I{s}_zz") for s in "LR"]
        qs, vs = sp.symbols("x q2 psiL psiR"), sp.symbols("xd q2d psiLd psiRd")
        x, q2, psl, psr = qs

        # closed forms of the linkage
        erx, ery = x + b * sp.sin(q2), b * sp.cos(q2)
        prx, pry = d - erx, (b - ell) - ery
        phi_r = sp.atan2(prx, pry) - sp.acos(
            (d**2 - ell**2 - prx**2 - pry**2) / (2 * ell) / sp.sqrt(prx**2 + pry**2)
        )
        gam_r = sp.atan2((b - ell) + ell * sp.cos(phi_r) - ery, d + ell * sp.sin(phi_r) - erx)
        elx, ely = x - b * sp.sin(q2), -b * sp.cos(q2)
        plx, ply = d - elx, -(b - ell) - ely
        phi_l = sp.atan2(plx, -ply) - sp.acos(
            (d**2 - ell**2 - plx**2 - ply**2) / (2 * ell) / sp.sqrt(plx**2 + ply**2)
        )
        gam_l = sp.atan2(-(b - ell) - ell * sp.cos(phi_l) - ely, d + ell * sp.sin(phi_l) - elx)
        closed = {"phiL": phi_l, "phiR": phi_r, "gamL": gam_l, "gamR": gam_r}
        f = {k: sp.Function(k)(x, q2) for k in closed}

        def rate(expr):
            return sum(sp.diff(expr, qi) * vi for qi, vi in zip(qs, vs, strict=True))

        def omega(phi, psi, psi_dot):
            phi_dot = rate(phi)
            return sp.Matrix([psi_dot, -phi_dot * sp.cos(psi), phi_dot * sp.sin(psi)])

        def tensor(p):
            xx, xy, xz, yy, yz, zz = p
            return sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])

        w_l, w_r = omega(f["phiL"], psl, vs[2]), omega(f["phiR"], psr, vs[3])
        T = (w_l.T * tensor(inertia[0]) * w_l)[0] / 2 + (w_r.T * tensor(inertia[1]) * w_r)[0] / 2
        theta = [
            -q2,
            f["gamR"] + q2,
            -f["phiR"] - f["gamR"],
            -f["phiR"],
            f["gamL"] + q2,
            f["phiL"] - f["gamL"],
            f["phiL"],
        ]
        V = sum(k * th**2 for k, th in zip(kap, theta, strict=True)) / 2
        V += kh[0] * psl**2 / 2 + kh[1] * psr**2 / 2 + ka * x**2 / 2
        n = 4
        M = sp.Matrix(n, n, lambda i, j: sp.diff(T, vs[i], vs[j]))
        bias = sp.Matrix(
            [
                sum(sp.diff(T, vs[i], qs[j]) * vs[j] for j in range(n))
                - sp.diff(T, qs[i])
                + sp.diff(V, qs[i])
                for i in range(n)
            ]
        )
        # jets: value and partial derivatives up to second order of each linkage function,
        # evaluated from the closed forms by mpmath at 40 digits (numerical differentiation
        # at that precision is exact to double rounding and much faster than sympy's
        # symbolic second derivatives of the nested atan2/acos expressions)
        self._orders = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
        var = {(0, 0): (), (1, 0): (x,), (0, 1): (q2,), (2, 0): (x, x), (1, 1): (x, q2)}
        var[(0, 2)] = (q2, q2)
        pos = {x: 0, q2: 1}
        jets = {}
        for name in closed:
            for o in self._orders:
                jets[(name, var[o])] = sp.Symbol(name + "_" + "".join(map(str, var[o])))
        repl = {f[name]: jets[(name, ())] for name in closed}
        for a in M.atoms(sp.Derivative) | bias.atoms(sp.Derivative):
            o = tuple(sorted(a.variables, key=pos.get))
            repl[a] = jets[(a.expr.func.__name__, o)]
        M, bias = M.xreplace(repl), bias.xreplace(repl)
        jet_syms = list(jets.values())
        params = [b, d, ell, ka, *kap, *kh, *inertia[0], *inertia[1]]
        self._M = sp.lambdify([qs, vs, jet_syms, params], M, "numpy", cse=True)
        self._bias = sp.lambdify([qs, vs, jet_syms, params], bias, "numpy", cse=True)
        self._closed = [sp.lambdify([x, q2, b, d, ell], e, "mpmath") for e in closed.values()]
        self._names = list(closed)

    def jets(self, x, q2):
        """Values and partials (order: names × orders) of φ_L, φ_R, Γ_L, Γ_R at (x, q2)."""
        mpmath = self._mpmath
        out = []
        with mpmath.workdps(40):
            geo = [mpmath.mpf(v) for v in (B, D, ELL)]
            at = (mpmath.mpf(float(x)), mpmath.mpf(float(q2)))
            for fn in self._closed:
                for o in self._orders:
                    out.append(float(mpmath.diff(lambda u, v, fn=fn: fn(u, v, *geo), at, o)))
        return dict(zip(((n, o) for n in self._names for o in self._orders), out, strict=True))

    @staticmethod
    def params(kappa, hinges, inertias):
        def six(i):
            return [i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]]

        return [B, D, ELL, K_ACT, *kappa, *hinges, *six(inertias[0]), *six(inertias[1])]

    def terms(self, q, qd, params):
        """``(M, bias, G)`` at a 4-coordinate state; G = ∂(φ_L − φ_R)/∂(x, q2, ψ_L, ψ_R)."""
        jets = self.jets(q[0], q[1])
        values = list(jets.values())
        M = np.array(self._M(q, qd, values, params), dtype=float)
        bias = np.array(self._bias(q, qd, values, params), dtype=float).ravel()
        G = np.array(
            [
                jets[("phiL", (1, 0))] - jets[("phiR", (1, 0))],
                jets[("phiL", (0, 1))] - jets[("phiR", (0, 1))],
                0.0,
                0.0,
            ]
        )
        return M, bias, G


def drive_force(t, amplitude=V_AMP):
    return F_PER_V * amplitude * np.sin(2 * np.pi * FREQ * t)


SYM_WINGS = (I_WING, I_WING_2)
SYM_HINGES = (K_HINGE, K_HINGE_2)


@pytest.fixture(scope="module")
def sym():
    return SympyModel()


@pytest.fixture(scope="module")
def sym_systems():
    """Aero off (ρ = 0), drive on, different wings, distinct flexure stiffnesses."""
    wings = (make_wing(I_WING, K_HINGE, rho=0.0), make_wing(I_WING_2, K_HINGE_2, rho=0.0))
    return {
        kind: make_system(kind, wings=wings, kappa=K_FLEX_ASYM)
        for kind in ("parity", "reduced", "baseline")
    }


def sym_params():
    return SympyModel.params(K_FLEX_ASYM, SYM_HINGES, SYM_WINGS)


def test_zero_density_switches_aero_off(sym_systems):
    t, q, qd = random_states(4, n=N_BATCH, seed=3)
    out = ev(sym_systems["parity"], t, q, qd)
    assert np.all(out["m_W"] == 0.0) and np.any(out["omega"] != 0.0)


def test_parity_equations_match_sympy(sym, sym_systems):
    t, q, qd = random_states(4, n=5, seed=4)
    out = ev(sym_systems["parity"], t, q, qd)
    for k in range(5):
        M, bias, _ = sym.terms(q[k], qd[k], sym_params())
        scale = np.sqrt(np.outer(np.diag(M), np.diag(M)))
        assert np.all(np.abs(out["M"][k] - M) <= 1e-9 * scale)
        Q = np.array([drive_force(t[k]), 0.0, 0.0, 0.0])
        qdd = np.linalg.solve(M, Q - bias)
        np.testing.assert_allclose(out["qdd"][k], qdd, rtol=1e-9)


def test_reduced_equations_match_sympy(sym, sym_systems):
    # q2 ≡ 0: the reduced Lagrangian is the parity one on q2 = q̇2 = 0, so its equations
    # are the x, ψ_L, ψ_R rows and columns of the parity ones there.
    t, q3, qd3 = random_states(3, n=5, seed=5)
    out = ev(sym_systems["reduced"], t, q3, qd3)
    keep = [0, 2, 3]
    for k in range(5):
        q = np.insert(q3[k], 1, 0.0)
        qd = np.insert(qd3[k], 1, 0.0)
        M, bias, _ = sym.terms(q, qd, sym_params())
        Mr, br = M[np.ix_(keep, keep)], bias[keep]
        scale = np.sqrt(np.outer(np.diag(Mr), np.diag(Mr)))
        assert np.all(np.abs(out["M"][k] - Mr) <= 1e-9 * scale)
        qdd = np.linalg.solve(Mr, np.array([drive_force(t[k]), 0.0, 0.0]) - br)
        np.testing.assert_allclose(out["qdd"][k], qdd, rtol=1e-9)


def test_baseline_multiplier_matches_sympy(sym, sym_systems):
    """On q2 = q̇2 = 0 the lock holds (g = ġ = 0); the q2 row gives the multiplier.

    With L = T − V + λ g: M q̈ + bias = Q + Gᵀ λ. G = (0, ∂(φ_L − φ_R)/∂q2, 0, 0) there
    (φ_L = φ_R for all x at q2 = 0), so the x, ψ rows are the reduced equations and
    q̈2 = 0, and ``λ = (M[1]·q̈ + bias[1] − Q[1]) / G[1]``.
    """
    t, q3, qd3 = random_states(3, n=6, seed=6)
    q = np.insert(q3, 1, 0.0, axis=1)
    qd = np.insert(qd3, 1, 0.0, axis=1)
    out = ev(sym_systems["baseline"], t, q, qd)
    for k in range(6):
        M, bias, G = sym.terms(q[k], qd[k], sym_params())
        assert G[0] == pytest.approx(0.0, abs=1e-12 * abs(G[1]))
        keep = [0, 2, 3]
        Q = np.array([drive_force(t[k]), 0.0, 0.0, 0.0])
        qdd = np.zeros(4)
        qdd[keep] = np.linalg.solve(M[np.ix_(keep, keep)], Q[keep] - bias[keep])
        lam = (M[1] @ qdd + bias[1] - Q[1]) / G[1]
        np.testing.assert_allclose(out["qdd"][k], qdd, rtol=1e-9, atol=1e-9 * np.abs(qdd).max())
        assert abs(out["qdd"][k][1]) <= 1e-9 * np.abs(qdd).max()
        # the terms of the q2 row are of order |bias[1]|; λ is their balance
        row_scale = max(abs(M[1] @ qdd), abs(bias[1])) / abs(G[1])
        assert abs(lam) > 1e-3 * row_scale  # different wings: the lock carries load
        assert out["lam"][k][0] == pytest.approx(lam, rel=1e-8, abs=1e-10 * row_scale)


# ---- b. energy conservation --------------------------------------------------------------
N_PERIODS = 100
T_END = N_PERIODS * PERIOD
# body-load check (f): central differences at these times, half-step H_FD (see there)
T_FD = np.array([10.33, 37.71, 64.17, 91.93]) * PERIOD  # off the sample grid
H_FD = 2e-7
N_TS = 1013  # samples of every integration (one shape: one compilation per system)


@pytest.fixture(scope="module")
def free_parity():
    """Aero off, drive off, a generic (asymmetric, non-trivial) initial state."""
    sys = make_system("parity", amplitude=0.0, rho=0.0)
    y0 = np.array([1e-4, 0.02, 0.3, -0.2, 0.05, 2.0, 100.0, -50.0])
    grid = np.linspace(0.0, T_END, N_TS - 3 * len(T_FD))
    ts = np.unique(np.concatenate([grid, T_FD - H_FD, T_FD, T_FD + H_FD]))
    assert len(ts) == N_TS
    return sys, ts, integrate(sys, y0, ts)


@pytest.fixture(scope="module")
def free_baseline():
    sys = make_system("baseline", amplitude=0.0, rho=0.0)
    y0 = np.array([1e-4, 0.0, 0.3, -0.2, 0.05, 0.0, 100.0, -50.0])  # on the lock: q2 = q̇2 = 0
    ts = np.linspace(0.0, T_END, N_TS)
    return sys, ts, integrate(sys, y0, ts)


@eqx.filter_jit
def _energies(sys, ys):
    return jax.vmap(sys.energy)(ys)


def test_energy_conserved_parity(free_parity):
    sys, _, ys = free_parity
    E = np.asarray(_energies(sys, jnp.asarray(ys)))
    # no dissipation is left in the model: T + V is a first integral. The integrator's
    # local error (rtol 1e-11) accumulates to ~3e-10 over the 100 periods.
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-8
    # the motion is not trivial: the wings swing and rotate, energy is exchanged
    assert np.ptp(ys[:, 2]) > 0.3 and np.ptp(ys[:, 0]) > 1e-4 and np.ptp(ys[:, 1]) > 0.01


def test_energy_conserved_baseline(free_baseline):
    sys, _, ys = free_baseline
    E = np.asarray(_energies(sys, jnp.asarray(ys)))
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-8
    assert np.ptp(ys[:, 2]) > 0.3 and np.ptp(ys[:, 0]) > 1e-4
    g = np.asarray(jax.vmap(sys.constraint)(jnp.asarray(ys[:, :4])))
    assert np.max(np.abs(g)) < 1e-10


# ---- d. stroke lock by multiplier == reduced coordinates -----------------------------------
N_D = 5


@pytest.fixture(scope="module")
def locked_runs():
    """Different wings, aero and drive on, from rest; the three coordinate sets."""
    ts = np.linspace(0.0, N_D * PERIOD, N_TS)
    wings = asymmetric_wings()
    out = {}
    for kind in ("parity", "reduced", "baseline"):
        sys = make_system(kind, wings=wings)
        n = 3 if kind == "reduced" else 4
        out[kind] = (sys, integrate(sys, np.zeros(2 * n), ts))
    return ts, out


def test_baseline_follows_reduced_coordinates(locked_runs):
    ts, runs = locked_runs
    _, yb = runs["baseline"]
    _, yr = runs["reduced"]
    # baseline (x, ψ_L, ψ_R, ẋ, ψ̇_L, ψ̇_R) against the reduced state
    cols = [0, 2, 3, 4, 6, 7]
    for cb, cr in zip(cols, range(6), strict=True):
        amp = np.max(np.abs(yr[:, cr]))
        assert amp > 0.0
        assert np.max(np.abs(yb[:, cb] - yr[:, cr])) < 1e-8 * amp, cb
    # the stroke lock holds along the baseline trajectory
    sysb, _ = runs["baseline"]
    phi = np.asarray(jax.vmap(sysb.kinematics.wing_angles)(jnp.asarray(yb[:, :4])))[:, :, 0]
    assert np.max(np.abs(phi[:, 0] - phi[:, 1])) < 1e-10
    assert np.max(np.abs(phi)) > 0.05  # and the wings do flap
    # without the lock the different wings stroke differently: the lock is doing work
    _, yp = runs["parity"]
    sysp, _ = runs["parity"]
    phip = np.asarray(jax.vmap(sysp.kinematics.wing_angles)(jnp.asarray(yp[:, :4])))[:, :, 0]
    assert np.max(np.abs(phip[:, 0] - phip[:, 1])) > 1e-2 * np.max(np.abs(phip))


def test_multiplier_along_locked_trajectory(locked_runs, sym):
    """λ from the KKT solve against the q2 row of the sympy equations, aero on.

    The generalised aero + drive force of the four-coordinate system is taken from
    the parity model with the same wings (checked by itself in test e); inertia,
    springs and the constraint Jacobian come from the sympy derivation, and q̈ from the
    reduced-coordinate model.
    """
    ts, runs = locked_runs
    sysb, yb = runs["baseline"]
    sysr, yr = runs["reduced"]
    sysp, _ = runs["parity"]
    idx = np.linspace(N_TS // 5, N_TS - 1, N_BATCH).astype(int)
    t = ts[idx]
    q, qd = yb[idx, :4], yb[idx, 4:]
    ob, orr, op = ev(sysb, t, q, qd), ev(sysr, t, yr[idx, :3], yr[idx, 3:]), ev(sysp, t, q, qd)
    params = SympyModel.params(np.full(7, K_FLEX), (K_HINGE, K_HINGE_2), (I_WING, I_WING_2))
    for k in range(N_BATCH):
        M, bias, G = sym.terms(q[k], qd[k], params)
        qdd = np.insert(orr["qdd"][k], 1, 0.0)
        lam = (M[1] @ qdd + bias[1] - op["Q"][k][1]) / G[1]
        row_scale = max(abs(M[1] @ qdd), abs(bias[1]), abs(op["Q"][k][1])) / abs(G[1])
        assert np.isfinite(ob["lam"][k][0])
        assert abs(lam) > 1e-3 * row_scale
        # observed ≤ 2e-10: the two accelerations come from different solves
        assert ob["lam"][k][0] == pytest.approx(lam, rel=1e-8)


def test_no_lock_load_for_identical_wings_in_symmetric_motion(systems):
    """Identical wings: the Lagrangian is invariant under (q2, ψ_L, ψ_R) → (−q2, ψ_R, ψ_L).

    At a symmetric state (q2 = q̇2 = 0, ψ_L = ψ_R, ψ̇_L = ψ̇_R) the q2 component of
    every generalised force (∂L/∂q2, velocity terms, aero, drive) is odd under the swap
    and therefore zero: the free bar would not turn, and the lock carries no load.
    """
    t, q3, qd3 = random_states(3, n=N_BATCH, seed=9)
    q3[:, 2], qd3[:, 2] = q3[:, 1], qd3[:, 1]
    q, qd = np.insert(q3, 1, 0.0, axis=1), np.insert(qd3, 1, 0.0, axis=1)
    ob, op = ev(systems["baseline"], t, q, qd), ev(systems["parity"], t, q, qd)
    # a torque scale [N m]: the generalised drive + aero force on x times the crank ℓ
    scale = np.abs(op["Q"][:, 0]) * ELL
    assert np.all(np.abs(ob["lam"][:, 0]) <= 1e-9 * scale)
    assert np.all(np.abs(op["qdd"][:, 1]) <= 1e-9 * np.abs(op["qdd"][:, 2]))
    np.testing.assert_allclose(op["qdd"][:, 2], op["qdd"][:, 3], rtol=1e-10)


# ---- e. generalised aero force = virtual power ---------------------------------------------
@pytest.mark.parametrize("kind", ["parity", "reduced", "baseline"])
def test_generalized_aero_force_is_virtual_power(kind):
    sys = make_system(kind, wings=asymmetric_wings(), amplitude=0.0)
    n = 3 if kind == "reduced" else 4
    t, q, qd = random_states(n, n=N_BATCH, seed=10)
    out = ev(sys, t, q, qd)
    for k in range(N_BATCH):
        assert np.all(out["F"][k] == 0.0)
        power = np.sum(out["m_W"][k] * out["omega"][k])  # Σ_i M_i · ω_i
        assert out["Q"][k] @ qd[k] == pytest.approx(power, rel=1e-12)
        assert power < 0.0  # and the passive aero dissipates here
        # component-wise: Q_j = Σ_i M_i · ω_i(q̇ = e_j)  (ω is linear in q̇)
        Qj = np.einsum("wc,jwc->j", out["m_W"][k], out["unit_omega"][k])
        np.testing.assert_allclose(out["Q"][k], Qj, rtol=1e-12, atol=1e-15 * np.abs(Qj).max())


# ---- power balance with aero and drive (extra) -------------------------------------------
@pytest.mark.parametrize("kind", ["parity", "reduced", "baseline"])
def test_power_balance_pointwise(systems, kind):
    """dE/dt = F ẋ + Σ M_aero·ω; on the lock the multiplier does no work (λ ġ = 0)."""
    sys = systems[kind]
    n = 3 if kind == "reduced" else 4
    t, q, qd = random_states(n, n=N_BATCH, seed=12)
    if kind == "baseline":
        q[:, 1], qd[:, 1] = 0.0, 0.0
    assert_power_balance(ev(sys, t, q, qd), qd)


def assert_power_balance(out, qd):
    """``dE/dt = F ẋ + Σ M_aero·ω`` at each evaluated state, to rounding (observed ≤ 1e-15
    of the scale)."""
    p_drive = out["F"][:, 0] * qd[:, 0]
    p_aero = np.sum(out["m_W"] * out["omega"], axis=(1, 2))
    scale = np.abs(p_drive) + np.abs(p_aero)
    assert np.all(np.abs(out["dEdt"] - (p_drive + p_aero)) <= 1e-11 * scale)


# ---- f. loads on the airframe ----------------------------------------------------------------
def symmetric_states(seed):
    """Mirror-symmetric states of the parity system: q2 = q̇2 = 0, ψ_L = ψ_R, ψ̇_L = ψ̇_R."""
    t, q3, qd3 = random_states(3, n=N_BATCH, seed=seed)
    q3[:, 2], qd3[:, 2] = q3[:, 1], qd3[:, 1]
    return t, np.insert(q3, 1, 0.0, axis=1), np.insert(qd3, 1, 0.0, axis=1)


@pytest.mark.parametrize("loaded", [False, True], ids=["free", "aero+drive"])
def test_body_loads_of_symmetric_motion(systems, loaded):
    """Mirror-symmetric wing motion: body-axis (x fore, y left, z up) loads of the two wings.

    Forces are polar vectors: x and z add, y (lateral) cancels. Torques are
    pseudovectors: x (roll) and z (yaw) cancel, y (pitch) adds.
    """
    sys = systems["parity"] if loaded else make_system("parity", amplitude=0.0, rho=0.0)
    t, q, qd = symmetric_states(seed=14)
    out = ev(sys, t, q, qd)
    for key in ("force_B", "torque_B", "aero_force_B", "aero_torque_B"):
        left, right = out[key][:, 0], out[key][:, 1]
        scale = np.max(np.abs(out[key]), axis=(1, 2))[:, None]
        if loaded or not key.startswith("aero"):
            assert np.all(scale > 0.0), key
        else:
            assert np.all(scale == 0.0), key
            continue
        # right wing's mirror image: polar (x, −y, z), pseudo (−x, y, −z)
        mirror = np.array([-1.0, 1.0, -1.0]) if "torque" in key else np.array([1.0, -1.0, 1.0])
        assert np.all(np.abs(left - mirror * right) <= 1e-10 * scale), key
        total = left + right
        zero = [0, 2] if "torque" in key else [1]
        assert np.all(np.abs(total[:, zero]) <= 1e-10 * scale), key
        assert np.all(np.abs(total[:, 1 if "torque" in key else 0]) > 1e-6 * scale[:, 0]), key


def np_rotation(phi, psi):
    """R_SW = R_z(φ) R_x(ψ − π/2), numpy."""
    c, s = np.cos(phi), np.sin(phi)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    a = psi - np.pi / 2
    ca, sa = np.cos(a), np.sin(a)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    return Rz @ Rx


def momentum_and_com_velocity_B(sys, y):
    """Per wing: angular momentum about the shoulder and COM velocity, body axes (numpy).

    H_S = R_SW I ω_W with ω_W = (ψ̇, −φ̇ cos ψ, φ̇ sin ψ); v_S = R_SW (ω_W × c_W). φ and
    φ̇ from the transmission (checked in test_differential); to body axes by
    R_BS (x_S = −y_B, y_S = x_B, z_S = z_B), left wing mirrored.
    """
    tr = sys.kinematics.transmission
    x, q2, psi_l, psi_r, xd, q2d, psid_l, psid_r = y
    phi = np.asarray(tr.stroke_angles(x, q2))
    phid = np.asarray(tr.jacobian(x, q2)) @ np.array([xd, q2d])
    R_BS = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    H, V = [], []
    for i, (psi, psid) in enumerate(((psi_l, psid_l), (psi_r, psid_r))):
        w = np.array([psid, -phid[i] * np.cos(psi), phid[i] * np.sin(psi)])
        R = np.asarray(np_rotation(phi[i], psi))
        h, v = R_BS @ R @ (I_WING @ w), R_BS @ R @ np.cross(w, CENTER)
        if i == 0:  # left wing: mirror image through the x–z plane
            h, v = h * np.array([-1.0, 1.0, -1.0]), v * np.array([1.0, -1.0, 1.0])
        H.append(h)
        V.append(v)
    return np.array(H), np.array(V)


def test_body_loads_are_momentum_rates(free_parity):
    """Aero and drive off: torque_B = −dH/dt, force_B = −m dv_cm/dt, per wing.

    The rates are central differences (half-step h = 2e-7 s) of H and v_cm built in
    numpy from states of the simulated trajectory (Dopri8, rtol 1e-11). Error budget,
    relative to |dH/dt|: truncation h² ω²/6 with ω ≲ 1e3 rad/s (ψ̇ peaks ~800 rad/s)
    → ≲1e-8; the states carry ~1e-11 relative error, i.e. ~1e-11 |H|/h ≈ 5e-8 of a
    rate of order ω|H|. Observed: ≤ 1e-8 (torque), ≤ 2.5e-8 (force); tolerance 3e-7.
    """
    sys, ts, ys = free_parity
    rows = [np.flatnonzero(np.isclose(ts, t, rtol=0, atol=1e-12))[0] for t in T_FD]
    q, qd = ys[rows, :4], ys[rows, 4:]
    out = ev(sys, ts[rows], q, qd)
    for k, r in enumerate(rows):
        assert ts[r - 1] == pytest.approx(T_FD[k] - H_FD, abs=1e-15)
        assert ts[r + 1] == pytest.approx(T_FD[k] + H_FD, abs=1e-15)
        Hm, Vm = momentum_and_com_velocity_B(sys, ys[r - 1])
        Hp, Vp = momentum_and_com_velocity_B(sys, ys[r + 1])
        h_dot = (Hp - Hm) / (ts[r + 1] - ts[r - 1])
        a_cm = (Vp - Vm) / (ts[r + 1] - ts[r - 1])
        torque, force = out["torque_B"][k], out["force_B"][k]
        np.testing.assert_allclose(torque, -h_dot, rtol=0, atol=3e-7 * np.abs(h_dot).max())
        np.testing.assert_allclose(
            force, -WING_MASS * a_cm, rtol=0, atol=3e-7 * WING_MASS * np.abs(a_cm).max()
        )
        # the torque about the stroke axis (z_B) is the transmission's drive of the wing
        assert np.all(np.abs(torque[:, 2]) > 1e-3 * np.abs(torque).max())


# ---- g. added mass: the air's kinetic energy in T ------------------------------------------
AIR = AddedMass.from_planform(Rectangular(span=16e-3, chord=4.5e-3), RHO_AIR)


def with_air(sys):
    """``sys`` with each wing's aerodynamics carrying its plate's added mass (air density;
    the circulatory loads keep the system's own ρ, 0 when aero is off)."""
    wings = tuple(
        eqx.tree_at(lambda w: w.aero.added_mass, w, _arrays(AIR), is_leaf=lambda x: x is None)
        for w in sys.wings
    )
    return eqx.tree_at(lambda s: s.wings, sys, wings)


@pytest.fixture(scope="module")
def free_parity_air(free_parity):
    """As ``free_parity`` (aero and drive off, same start and times) with the air."""
    sys0, ts, _ = free_parity
    sys = with_air(sys0)
    y0 = np.array([1e-4, 0.02, 0.3, -0.2, 0.05, 2.0, 100.0, -50.0])
    return sys, ts, integrate(sys, y0, ts)


def test_energy_with_added_mass_conserved(free_parity, free_parity_air):
    """T (wings + air) + V is a first integral; the wings' own T + V is not (they trade
    energy with the air), so the air's energy is really in the equations."""
    sys, _, ys = free_parity_air
    assert sys.has_added_mass
    E = np.asarray(_energies(sys, jnp.asarray(ys)))
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-8
    E_wings = np.asarray(_energies(free_parity[0], jnp.asarray(ys)))
    assert np.ptp(E_wings) / E[0] > 1e-2
    # and the motion differs from the one without air
    assert np.max(np.abs(ys[:, 2] - free_parity[2][:, 2])) > 0.05


def test_power_balance_with_added_mass(systems):
    """dE/dt = F ẋ + Σ M_aero·ω with E including the air (aero and drive on)."""
    sys = with_air(systems["parity"])
    t, q, qd = random_states(4, n=N_BATCH, seed=12)
    assert_power_balance(ev(sys, t, q, qd), qd)


def test_body_loads_with_added_mass_are_momentum_rates(free_parity_air):
    """Aero and drive off, the air on: ``torque_B = −d/dt(H_wing + H_air)``,
    ``force_B = −d/dt(m v_cm + P_air)``, and the aerodynamic parts are the air's alone
    (``−dH_air/dt``, ``−dP_air/dt``). Central differences as in the test above, of
    impulses built here in numpy; same error budget and tolerance."""
    sys, ts, ys = free_parity_air
    rows = [np.flatnonzero(np.isclose(ts, t, rtol=0, atol=1e-12))[0] for t in T_FD]
    out = ev(sys, ts[rows], ys[rows, :4], ys[rows, 4:])
    I_air, L_air = np.asarray(AIR.inertia_W), np.asarray(AIR.impulse_W)

    def impulses_B(y):
        tr = sys.kinematics.transmission
        x, q2, psi_l, psi_r, xd, q2d, psid_l, psid_r = y
        phi = np.asarray(tr.stroke_angles(x, q2))
        phid = np.asarray(tr.jacobian(x, q2)) @ np.array([xd, q2d])
        R_BS = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        out = []
        for i, (psi, psid) in enumerate(((psi_l, psid_l), (psi_r, psid_r))):
            w = np.array([psid, -phid[i] * np.cos(psi), phid[i] * np.sin(psi)])
            R = R_BS @ np.asarray(np_rotation(phi[i], psi))
            v = [R @ (I_WING @ w), R @ (I_air @ w), WING_MASS * (R @ np.cross(w, CENTER)),
                 R @ (L_air @ w)]  # fmt: skip
            if i == 0:  # left wing mirrored: pseudo-vectors (H) and vectors (P) differ
                v = [v[0] * [-1, 1, -1], v[1] * [-1, 1, -1], v[2] * [1, -1, 1], v[3] * [1, -1, 1]]
            out.append(v)
        return np.array(out)  # (wing, [H_wing, H_air, p_wing, P_air], 3)

    for k, r in enumerate(rows):
        rate = (impulses_B(ys[r + 1]) - impulses_B(ys[r - 1])) / (ts[r + 1] - ts[r - 1])
        h_dot, p_dot = rate[:, 0] + rate[:, 1], rate[:, 2] + rate[:, 3]
        tol_h, tol_p = 3e-7 * np.abs(h_dot).max(), 3e-7 * np.abs(p_dot).max()
        np.testing.assert_allclose(out["torque_B"][k], -h_dot, rtol=0, atol=tol_h)
        np.testing.assert_allclose(out["force_B"][k], -p_dot, rtol=0, atol=tol_p)
        np.testing.assert_allclose(out["aero_torque_B"][k], -rate[:, 1], rtol=0, atol=tol_h)
        np.testing.assert_allclose(out["aero_force_B"][k], -rate[:, 3], rtol=0, atol=tol_p)
        assert np.abs(rate[:, 1]).max() > 0.1 * np.abs(rate[:, 0]).max()  # the air matters


# ---- wing validation -----------------------------------------------------------------------
def _wing_with_inertia(inertia):
    return Wing(
        inertia_W=jnp.asarray(inertia),
        mass=WING_MASS,
        center_W=jnp.asarray(CENTER),
        hinge_stiffness=K_HINGE,
    )


def test_wing_rejects_asymmetric_inertia_at_large_scale():
    bad = I_WING.copy()
    bad[1, 0] = -bad[0, 1]  # I_xy ≠ I_yx: not an inertia tensor
    with pytest.raises(DesignError):
        _wing_with_inertia(bad * 1e8)  # ~1e-4 kg m²: caught


def test_wing_rejects_asymmetric_inertia_at_wing_scale():
    bad = I_WING.copy()
    bad[1, 0] = -bad[0, 1]  # the representative wing, I_xy = +1.56, I_yx = −1.56 mg mm²
    with pytest.raises(DesignError):
        _wing_with_inertia(bad)
