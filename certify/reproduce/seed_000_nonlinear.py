"""Seed 000 §3–§6 on its nonlinear examples, recomputed from kernel-verified certificates and exact sympy.

- Theorems 3.11 and 3.12 (with (68)'s constants) on Example 5.8's tracking error: the verified
  ``lyapunov_identity`` of ``proofs/single_link.cert.json``; a step of Theorem 3.10's proof and §6.1's
  "V̇ ≤ −αV" row, each on an exact counterexample.
- Theorem 4.5 and Remark 4.6 on the two-link arm: the verified ``lasalle`` certificate of
  ``proofs/arm_pd_gravity.cert.json`` ((94), the invariant set (95)–(97), the conclusion), and each hypothesis
  tested for whether the conclusion needs it, in exact sympy on the arm's model with its parameters and gains
  symbolic (a non-diagonal gain pair is also verified by the kernel, :data:`FULL_GAINS`).
- Example 5.8 (relative degree, linearizing law, error dynamics) from ``proofs/single_link.cert.json``;
  Theorem 5.7 as printed on a system the ``feedback_linearizable`` kind decides (:data:`SYSTEMS`); Remark
  5.9's computed torque from ``proofs/arm_computed_torque.cert.json``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import sympy
from flint import fmpq, fmpq_poly

from certify.dsl import from_kernel, load, parse
from certify.kernel.roots import hurwitz_failure
from certify.pipeline import check
from certify.reproduce.claim import SEED_000, SYSTEMS_DIR, Claim, Outcome, computed, from_proof, row
from certify.reproduce.seed_000 import exact_matrix, show
from certify.results import VERIFIED, CertificateResult

#: Theorem 5.7 as printed, on a system whose fields g, ad_f g, ad_f² g are independent everywhere.
SYSTEMS = {
    "Thm 5.7, as printed": """
system seed000_theorem_5_7
source "seed 000, Theorem 5.7: rank [g, ad_f g, ad_f^2 g] = 3 everywhere, span{g, ad_f g} not involutive"
state x1, x2, x3
input u
der x1 = x2 + x3^2
der x2 = x3
der x3 = u
certificate feedback_linearizable
""",
}

#: Theorem 4.5 on the arm with symmetric gains that are not diagonal (seed 000 Proposition 4.4 asks for
#: diagonal ones), for the kernel to verify; read with the path of a file in systems/ for its ``use``.
FULL_GAINS = """
system seed000_arm_pd_gravity_full_gains
source "seed 000, Theorem 4.5 with Kp = [[10, 3], [3, 10]], Kd = [[4, 1], [1, 4]]"
use "plants/two_link_arm.plant"
parameter r1 = 1/2
parameter r3 = pi/2
feedback u1 = -10*(theta1 - r1) - 3*(theta3 - r3) - 4*theta2 - theta4 + G1
feedback u2 = -3*(theta1 - r1) - 10*(theta3 - r3) - theta2 - 4*theta4 + G3
equilibrium target: theta1 = r1, theta2 = 0, theta3 = r3, theta4 = 0,
                    u1 = m1*lc1*g*cos(r1) + m2*g*(lc2*cos(r1 + r3) + l1*cos(r1)), u2 = m2*lc2*g*cos(r1 + r3)
let M = [[H11, H13], [H13, H33]]
let rates = [theta2, theta4]
let e = [theta1 - r1, theta3 - r3]
let energy = 1/2*transpose(rates)*M*rates + 1/2*transpose(e)*[[10, 3], [3, 10]]*e
certificate lasalle at target with V = energy, L = M, K = [[10, 3], [3, 10]]
"""


# --- §3: Lyapunov's theorems on Example 5.8's tracking error -----------------------------------------------

@from_proof("single_link", "lyapunov_identity")
def asymptotic_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Theorem 3.11: V ≻ 0 and V̇ ≺ 0 give asymptotic stability."""
    inst, claims = cert["instantiation"], cert["claims"]
    every = len(inst["decrease"]["states"]) == len(inst["V_form"])
    shown = f"V = eᵀPe, P = {show(inst['V_form'])}, V̇ = {claims['Vdot']}"
    note = (f"{origin}: V̇ = −wᵀDw with D ≻ 0 over every state, so V̇ ≺ 0 away from the reference; the "
            f"kernel's theorem: {cert['theorem']['citation']}")
    return shown, "reproduced" if every else "differs", note


@from_proof("single_link", "lyapunov_identity")
def exponential_constants_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Theorem 3.12, (68): rate λ = c3/2 and constant √(c2/c1) from c1|e|² ≤ V ≤ c2|e|², V̇ ≤ −c3·V."""
    inst = cert["instantiation"]
    p, d = exact_matrix(inst["V_form"]), exact_matrix(inst["decrease"]["D"])
    t = sympy.Symbol("t", positive=True)
    eig = sorted(p.eigenvals(), key=float)
    c1, c2 = eig[0], eig[-1]
    c3 = min((p.inv() * d).eigenvals(), key=float)  # the largest c3 with eᵀDe ≥ c3·eᵀPe
    rate, constant = sympy.simplify(c3 / 2), sympy.sqrtdenest(sympy.sqrt(sympy.simplify(c2 / c1)))
    squared = sympy.simplify((constant * sympy.exp(-rate * t)) ** 2 - c2 / c1 * sympy.exp(-c3 * t))
    shown = (f"c1 = {c1}, c2 = {c2}, c3 = {sympy.radsimp(c3)}: λ = {rate} ≈ {float(rate):.4f}, "
             f"c = {constant} ≈ {float(constant):.4f}")
    note = (f"{origin}: c1, c2 the extreme eigenvalues of P and c3 the least of P⁻¹D (V̇ = −eᵀDe ≤ −c3·V), "
            "exact (sympy); (68) is (67) divided by c1, square-rooted: (c·e^(−λt))² = (c2/c1)·e^(−c3·t)")
    return shown, "reproduced" if squared == 0 else "differs", note


def stability_proof_row() -> Outcome:
    """Theorem 3.10's proof, (56): x ∈ Ω_c = {V ≤ c} ⟹ V(x) < α ⟹ ‖x − xe‖ < ε, α = min V on ‖x − xe‖ = ε."""
    x = sympy.Symbol("x", real=True)
    v, eps = x**2 / (1 + x**4), sympy.Integer(1)
    alpha = min(v.subs(x, p) for p in (-eps, eps))
    c, far = alpha / 2, 2 * eps
    inside = v.subs(x, far) <= c < alpha
    shown = (f"V = x²/(1 + x⁴) ≻ 0, ε = {eps}: α = {alpha}; c = {c} < α, yet x = {far} ∈ Ω_c "
             f"(V = {v.subs(x, far)}) with |x| = {far} > ε")
    if not inside:
        return shown, "reproduced", ""
    return shown, "differs", (
        "exact: for a V that is not radially unbounded, {V ≤ c} has points far from xe (here with ẋ = 0, "
        "so V̇ ≡ 0 ≤ 0 on ℝ), so V(x) < α does not give ‖x − xe‖ < ε. The conclusion holds, but the step "
        "needs Ω_c inside the ball (Khalil's Ω_β = {x ∈ B_r : V(x) ≤ β}, Theorem 4.1), which a solution from "
        "the δ-ball cannot leave by continuity")


def exponential_rate_row() -> Outcome:
    """§6.1, Table 1: "V̇ ≤ −αV ⟹ exponential convergence", without Theorem 3.12's bounds (61)."""
    x, x0, t, lam = sympy.symbols("x x0 t lambda", positive=True)
    v, f = sympy.exp(-1 / x**2), -x**3
    decay = sympy.simplify(sympy.diff(v, x) * f + 2 * v)
    solution = x0 / sympy.sqrt(1 + 2 * x0**2 * t)
    solves = sympy.simplify(sympy.diff(solution, t) - f.subs(x, solution))
    grows = sympy.limit(solution * sympy.exp(lam * t), t, sympy.oo)
    shown = (f"ẋ = −x³, V = e^(−1/x²) ≻ 0: V̇ + 2V = {decay}, yet x(t) = x0/√(1 + 2x0²t) and "
             f"x(t)·e^(λt) → {grows} for every λ > 0")
    if decay == 0 and solves == 0 and grows == sympy.oo:
        return shown, "differs", (
            "exact (sympy): V̇ = −2V with V positive definite, so V(x(t)) decays exponentially, but x(t) "
            "like t^(−1/2): the equilibrium is asymptotically, not exponentially, stable; exponential "
            "stability needs Theorem 3.12's quadratic bounds c1|x|² ≤ V ≤ c2|x|² (61), which the table's row "
            "drops")
    return shown, "reproduced", ""


# --- §4: Theorem 4.5 on the two-link arm -------------------------------------------------------------------

@dataclass(frozen=True)
class Arm:
    """The two-link arm of ``systems/arm_pd_gravity.sys`` in sympy, its parameters symbolic."""

    states: list[sympy.Symbol]
    inputs: list[sympy.Symbol]
    parameters: dict[str, sympy.Symbol]
    values: dict[sympy.Symbol, sympy.Expr]
    f: sympy.Matrix
    mass: sympy.Matrix
    gravity: sympy.Matrix
    feedback: dict[sympy.Symbol, sympy.Expr]
    target: dict[sympy.Symbol, sympy.Expr]

    @property
    def rates(self) -> sympy.Matrix:
        return sympy.Matrix([self.states[1], self.states[3]])

    @property
    def error(self) -> sympy.Matrix:
        angles = (self.states[0], self.states[2])
        return sympy.Matrix([q - self.target[q] for q in angles])

    def closed(self, law: sympy.Matrix) -> sympy.Matrix:
        """f with the inputs replaced by ``law``."""
        return self.f.subs(dict(zip(self.inputs, law, strict=True)))

    def lie(self, v: sympy.Expr, f: sympy.Matrix) -> sympy.Expr:
        """∇v·f, cancelled (cos and sin as generators)."""
        rate = sum(sympy.diff(v, x) * fx for x, fx in zip(self.states, f, strict=True))
        return sympy.cancel(sympy.together(rate))


@functools.cache
def arm() -> Arm:
    """The arm of ``systems/arm_pd_gravity.sys`` (plants/two_link_arm.plant), read once."""
    system = load(SYSTEMS_DIR / "arm_pd_gravity.sys")
    lets, names = system.lets, {p.name: p.symbol for p in system.parameters}
    target, _ = system.equilibrium_point("target")
    return Arm(system.states, system.inputs, names, system.parameter_values(), system.f(),
               sympy.Matrix(lets["M"]), sympy.Matrix([lets["G1"], lets["G3"]]),
               {u: system.feedback[u.name] for u in system.inputs}, target)


def _values() -> dict[str, sympy.Expr]:
    """The values of arm_pd_gravity.sys's parameters, by name."""
    return {k.name: v for k, v in arm().values.items()}


def _gains() -> tuple[sympy.Matrix, sympy.Matrix]:
    """Symmetric Kp, Kd with symbolic entries."""
    a, b, c, d, e, f = sympy.symbols("kp11 kp12 kp22 kd11 kd12 kd22")
    return sympy.Matrix([[a, b], [b, c]]), sympy.Matrix([[d, e], [e, f]])


def _pd_law(a: Arm, kp: sympy.Matrix, kd: sympy.Matrix) -> sympy.Matrix:
    """(75): τ = −Kp e − Kd ė + G(q)."""
    return -kp * a.error - kd * a.rates + a.gravity


def _energy(a: Arm, kp: sympy.Matrix) -> sympy.Expr:
    """(88): V = ½ėᵀM(q)ė + ½eᵀKp e."""
    return ((a.rates.T * a.mass * a.rates + a.error.T * kp * a.error) / 2)[0]


@functools.cache
def _pd_vdot() -> sympy.Expr:
    """V̇ of V (88) along the closed loop of (75), for symbolic symmetric Kp, Kd (:func:`_gains`)."""
    a = arm()
    kp, kd = _gains()
    return a.lie(_energy(a, kp), a.closed(_pd_law(a, kp, kd)))


@functools.cache
def _potential() -> sympy.Expr:
    """U with ∇U = G, by integrating G1 in θ1 and the rest of G3 in θ3."""
    a = arm()
    q1, q3 = a.states[0], a.states[2]
    u = sympy.integrate(a.gravity[0], q1)
    return sympy.simplify(u + sympy.integrate(sympy.simplify(a.gravity[1] - sympy.diff(u, q3)), q3))


@from_proof("arm_pd_gravity", "lasalle")
def vdot_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(94): V̇ = −ėᵀKd ė, with the certificate's D against the file's Kd."""
    decrease, values = cert["instantiation"]["decrease"], _values()
    kd = sympy.diag(values["kd1"], values["kd2"])
    ok = exact_matrix(decrease["D"]) == kd and decrease["states"] == ["theta2", "theta4"]
    return (f"V̇ = {cert['claims']['Vdot']} = −ėᵀKd ė, Kd = {kd.tolist()}", "reproduced" if ok else "differs",
            f"{origin}: V̇ = −wᵀDw exactly, w = ({', '.join(decrease['states'])}) = ė, "
            f"D = {show(decrease['D'])}")


@from_proof("arm_pd_gravity", "lasalle")
def semidefinite_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Remark 3.14, Remark 4.6(2): V̇ is only negative semi-definite, so LaSalle is needed."""
    inst = cert["instantiation"]
    free = len(inst["V_form"]) - len(inst["decrease"]["states"])
    n = len(inst["V_form"])
    return (f"V̇ = {cert['claims']['Vdot']} = 0 on {{ė = 0}} ({free} of {n} coordinates free)",
            "reproduced" if free > 0 else "differs",
            f"{origin}: V̇ vanishes at every rest state, e.g. e ≠ 0, ė = 0: not negative definite, so Theorem "
            "3.11 does not apply and LaSalle's principle (Theorem 3.13) is what concludes")


@from_proof("arm_pd_gravity", "lasalle")
def invariance_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(95)–(97): on E = {ė = 0}, M ë = −Kp e, so the largest invariant set in E is the origin."""
    invariance, values = cert["instantiation"]["invariance"], _values()
    k = exact_matrix(invariance["K"])
    definite = all(m > 0 for m in (k[:i, :i].det() for i in range(1, k.rows + 1)))
    ok = definite and k == sympy.diag(values["kp1"], values["kp2"])
    return (f"on {{ė = 0}}: M(q)·ë = −Kp·e with Kp = {show(invariance['K'])} ≻ 0: only e = 0 stays",
            "reproduced" if ok else "differs",
            f"{origin}: the invariance identity L·ë = −K·e on {{V̇ = 0}} is exact, with L = M(q) and K the "
            "file's Kp, ≻ 0 by its leading minors")


@from_proof("arm_pd_gravity", "lasalle")
def conclusion_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Theorem 4.5's conclusion, and the strongest statement the certificate gives."""
    return ("globally asymptotically stable", "reproduced",
            f"{origin}; it proves more than 'locally': {cert['theorem']['citation']}")


@from_proof("arm_pd_gravity", "lasalle")
def inertia_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Assumption 4.2(1): M(q) = M(q)ᵀ ≻ 0, with det M's least value over cos θ3 ∈ [−1, 1]."""
    a = arm()
    m = a.mass.xreplace(a.values)
    c = sympy.Symbol("c")
    det = sympy.expand(m.det().subs(sympy.cos(a.states[2]), c))
    critical = [r for r in sympy.solve(sympy.diff(det, c), c) if r.is_real and abs(r) <= 1]
    points = [sympy.Integer(-1), sympy.Integer(1), *critical]
    least = min(det.subs(c, p) for p in points)
    ok = m == m.T and least > 0 and m[1, 1] > 0
    return (f"det M = {det.subs(c, sympy.cos(a.states[2]))} ≥ {least}, M33 = {m[1, 1]}",
            "reproduced" if ok else "differs",
            f"{origin} (S(q) ≻ 0 on a cover of cos θ3); exact (sympy): det M is a polynomial in cos θ3, "
            "least at an end of [−1, 1] or a critical point")


def skew_row() -> Outcome:
    """Assumption 4.2(2): Ṁ − 2C skew-symmetric, C the Christoffel matrix of M, whose C(q, q̇)q̇ is the
    plant's Coriolis vector M·q̈ + G − τ."""
    a = arm()
    q, qdot = [a.states[0], a.states[2]], list(a.rates)
    m = a.mass
    mdot = m.applyfunc(lambda e: sum(sympy.diff(e, qi) * vi for qi, vi in zip(q, qdot, strict=True)))
    c = sympy.Matrix(2, 2, lambda k, j: sum(
        (sympy.diff(m[k, j], q[i]) + sympy.diff(m[k, i], q[j]) - sympy.diff(m[i, j], q[k])) * qdot[i] / 2
        for i in range(2)))
    accel = a.f.subs(dict.fromkeys(a.inputs, 0))
    coriolis = -(m * sympy.Matrix([accel[1], accel[3]]) + a.gravity)  # M q̈ + C q̇ + G = 0 at τ = 0
    same = (c * a.rates - coriolis).applyfunc(lambda e: sympy.cancel(sympy.together(e))).is_zero_matrix
    n = (mdot - 2 * c).applyfunc(sympy.factor)
    skew = (n + n.T).applyfunc(sympy.simplify).is_zero_matrix
    return (f"Ṁ − 2C = {n.tolist()}", "reproduced" if same and skew else "differs",
            "exact (sympy, every parameter of the arm symbolic): C is the Christoffel matrix of M, "
            "C(q, q̇)q̇ equals the plant's Coriolis vector, and Ṁ − 2C + (Ṁ − 2C)ᵀ ≡ 0. What (92) uses is "
            "only q̇ᵀ(Ṁ − 2C)q̇ = 0, which holds for every C with that C(q, q̇)q̇ (Remark 4.6(1))")


def potential_row() -> Outcome:
    """Assumption 4.2(3): G = ∂U/∂q, by the symmetry of ∂G/∂q and U by integration."""
    a = arm()
    q1, q3 = a.states[0], a.states[2]
    g1, g3 = a.gravity
    closed = sympy.simplify(sympy.diff(g1, q3) - sympy.diff(g3, q1))
    u = _potential()
    ok = closed == 0 and all(sympy.simplify(sympy.diff(u, x) - gx) == 0 for x, gx in ((q1, g1), (q3, g3)))
    return (f"U = {u}", "reproduced" if ok else "differs",
            "exact (sympy): ∂G1/∂θ3 ≡ ∂G3/∂θ1, and ∇U = G; the proof with V of (88) does not use it (G "
            "cancels in (77), the row on qd's minimality)")


@from_proof("arm_pd_gravity", "lasalle")
def minimum_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Theorem 4.5's 'if qd is an isolated minimum of U' and Remark 4.6(3): is it needed?"""
    a = arm()
    law = sympy.Matrix([a.feedback[u] for u in a.inputs])
    gravity = a.parameters["g"]
    free = all(sympy.cancel(sympy.together(sympy.diff(e, gravity))) == 0 for e in a.closed(law))
    at = a.gravity.xreplace(a.target).xreplace(a.values)
    shown = (f"not needed: ∂f_cl/∂g ≡ 0, and at the certified qd = ({a.target[a.states[0]]}, "
             f"{a.target[a.states[2]]}), ∇U(qd) = G(qd) ≈ ({float(at[0]):.4f}, {float(at[1]):.4f}) ≠ 0")
    if not free or at.is_zero_matrix:
        return shown.removeprefix("not needed: "), "not_reproduced", (
            "undecided by this test: the closed loop depends on gravity, or the certified qd is a critical "
            "point of U")
    return shown, "differs", (
        f"{origin} at qd, which is not a minimum, nor even a critical point, of U; exact (sympy, parameters "
        "symbolic): under (75) the closed loop (77) does not depend on gravity at all, so U plays no part. "
        "Remark 4.6(3)'s 'we still need U to be locally minimized at qd' is not so: the compensation G(q) "
        "removes gravity exactly, and V of (88), without U, proves the conclusion for every qd")


def gains_row() -> Outcome:
    """Proposition 4.4's diagonal Kp, Kd: V̇ = −ėᵀKd ė for every symmetric Kp, Kd, and a kernel check."""
    a = arm()
    _, kd = _gains()
    residual = _pd_vdot() + (a.rates.T * kd * a.rates)[0]
    cert = check(parse(FULL_GAINS, str(SYSTEMS_DIR / "seed000_arm_pd_gravity_full_gains.sys")),
                 samples=0).certificates[0]
    ok = sympy.cancel(residual) == 0 and cert.verdict == VERIFIED
    return ("asymptotically stable for every symmetric Kp, Kd ≻ 0: diagonal not needed",
            "reproduced" if ok else "not_reproduced",
            "exact (sympy, every arm parameter and the gains symbolic): V of (88) has V̇ = −ėᵀKd ė for all "
            "symmetric Kp, Kd; the kernel's verdict on LaSalle with Kp = [[10, 3], [3, 10]], "
            f"Kd = [[4, 1], [1, 4]]: {cert.verdict}")


def damping_row() -> Outcome:
    """Kd ≻ 0: with Kd = 0, V̇ ≡ 0, so V is conserved and no solution from x0 ≠ x* converges."""
    _, kd = _gains()
    vdot = sympy.cancel(_pd_vdot().subs(dict.fromkeys(kd, 0)))
    return (f"Kd = 0: V̇ = {vdot}", "reproduced" if vdot == 0 else "differs",
            "exact (sympy): with Kd = 0, V(x(t)) = V(x0) > 0 for every t, so no solution from x0 ≠ x* "
            "tends to x*: Kd ≻ 0 is needed, as (94) uses")


def stiffness_row() -> Outcome:
    """Kp ≻ 0: with Kp = 0 every rest state is an equilibrium, so x* is not asymptotically stable."""
    a = arm()
    _, kd = _gains()
    rest = {a.states[1]: 0, a.states[3]: 0}
    f = a.closed(_pd_law(a, sympy.zeros(2), kd)).subs(rest).applyfunc(sympy.simplify)
    return (f"Kp = 0: f_cl(θ1, 0, θ3, 0) = {list(f)}", "reproduced" if f.is_zero_matrix else "differs",
            "exact (sympy): with Kp = 0 every (θ1, 0, θ3, 0) is an equilibrium, arbitrarily near x*, so x* "
            "is not asymptotically stable: Kp ≻ 0 is needed, as (97) uses")


def gravity_potential_row() -> Outcome:
    """(78) and (85): V with U(q) − U(qd) has V̇ = −ėᵀKd ė + G(q)ᵀė, positive arbitrarily near x*."""
    a = arm()
    _, kd = _gains()
    vdot = sympy.cancel(_pd_vdot() + a.lie(_potential(), a.f))  # U(q) depends on no input
    printed = -(a.rates.T * kd * a.rates)[0] + (a.gravity.T * a.rates)[0]
    same = sympy.cancel(vdot - printed) == 0
    # the minimum of U, where the arm hangs at rest (two_link_arm.sys), nudged by 1/10 in θ1
    rest, _ = load(SYSTEMS_DIR / "two_link_arm.sys").equilibrium_point("rest")
    at_rest = a.gravity.xreplace({a.states[0]: rest[a.states[0]], a.states[2]: rest[a.states[2]]})
    near = {a.states[0]: rest[a.states[0]] + sympy.Rational(1, 10), a.states[2]: rest[a.states[2]]}
    g_near = a.gravity.xreplace(near).xreplace(a.values)
    rates = g_near / 100
    values = _values()
    kd_file = sympy.diag(values["kd1"], values["kd2"])
    rise = sympy.simplify((g_near.T * rates)[0] - (rates.T * kd_file * rates)[0])
    ok = same and at_rest.xreplace(a.values).is_zero_matrix and rise > 0
    return (f"V̇ = −ėᵀKd ė + G(q)ᵀė; at q = ({near[a.states[0]]}, {near[a.states[2]]}), ė = G(q)/100: "
            f"V̇ ≈ {float(rise):.4f} > 0", "reproduced" if ok else "differs",
            "exact (sympy, gains symbolic, U of the row on Assumption 4.2(3)), as the seed's (85); with "
            "ė = s·G(q), V̇ = s|G|² − s²GᵀKd G > 0 for small s wherever G(q) ≠ 0, so also near the minimum "
            "of U (the arm hanging at rest, G = 0): (78) is not a Lyapunov function, as the seed concludes "
            "when it restarts with (88)")


# --- §5: Example 5.8, Theorem 5.7, Remark 5.9 ---------------------------------------------------------------

@from_proof("single_link", "relative_degree")
def link_relative_degree_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(120)–(124): r = 2 with L_g L_f h = 1."""
    r, det = cert["claims"]["relative_degree"], cert["instantiation"]["determinant"]
    return f"r = {r[0]}, L_g L_f h = {det}", "reproduced" if r == [2] and det == "1" else "differs", origin


def link_law_row() -> Outcome:
    """(120)–(128): the Lie derivatives of y = q and u = (v − L_f²h)/(L_g L_f h) giving q̈ = v."""
    system = load(SYSTEMS_DIR / "single_link.sys")
    q, w = system.states
    (u,), names = system.inputs, {p.name: p.symbol for p in system.parameters}
    f = system.f()
    drift, g = f.subs(u, 0), f.diff(u)
    v = sympy.Symbol("v")

    def lie(h: sympy.Expr, field: sympy.Matrix) -> sympy.Expr:
        return sympy.simplify(sum(sympy.diff(h, x) * fx for x, fx in zip(system.states, field, strict=True)))
    lf, lg = lie(q, drift), lie(q, g)
    lf2, lglf = lie(lf, drift), lie(lf, g)
    law = sympy.simplify((v - lf2) / lglf)
    accel = sympy.simplify(f.subs(u, law)[1])
    printed = v + names["g"] / names["l"] * sympy.sin(q)  # (125) as printed
    ok = lg == 0 and lglf != 0 and sympy.simplify(law - printed) == 0 and accel == v
    return (f"L_f h = {lf}, L_g h = {lg}, L_f²h = {lf2}, L_g L_f h = {lglf}; u = {law}, q̈ = {accel}",
            "reproduced" if ok else "differs", "exact (sympy) on single_link.sys's plant, g and l symbolic")


def tracking_law_row() -> Outcome:
    """(129)–(131) for a reference qd(t) that moves: the error obeys ë + k2ė + k1e = 0 exactly."""
    system = load(SYSTEMS_DIR / "single_link.sys")
    q, w = system.states
    (u,), names = system.inputs, {p.name: p.symbol for p in system.parameters}
    t = sympy.Symbol("t", real=True)
    qt, qd = sympy.Function("q")(t), sympy.Function("qd")(t)
    k1, k2 = names["k1"], names["k2"]
    printed = (qd.diff(t, 2) - k1 * (qt - qd) - k2 * (qt.diff(t) - qd.diff(t))
               + names["g"] / names["l"] * sympy.sin(qt))  # (131) as printed
    accel = system.f()[1].subs(u, printed).subs({q: qt, w: qt.diff(t)})
    e = qt - qd
    residual = sympy.simplify(accel - qd.diff(t, 2) + k2 * e.diff(t) + k1 * e)
    return (f"ë + k2·ė + k1·e = {residual} for a symbolic qd(t)",
            "reproduced" if residual == 0 else "differs",
            "exact (sympy) on single_link.sys's plant, g, l, k1, k2 symbolic; the certificates take qd "
            "constant")


def _gain(cert: dict[str, Any]) -> sympy.Matrix:
    """The gain K of a linearizing_law certificate's first design (v = −K(ξ − ξ*))."""
    return exact_matrix(cert["instantiation"]["designs"][0]["gain"])


def _error_polynomial(cert: dict[str, Any]) -> sympy.Poly:
    """det(sI − (A − BK)) of the chains of integrators y_i^(r_i) = v_i under the certificate's v = −Kξ."""
    r, gain = cert["instantiation"]["relative_degree"], _gain(cert)
    n, s = sum(r), sympy.Symbol("s")
    a, b = sympy.zeros(n), sympy.zeros(n, len(r))
    start = 0
    for i, ri in enumerate(r):
        for k in range(ri - 1):
            a[start + k, start + k + 1] = 1
        b[start + ri - 1, i] = 1
        start += ri
    return sympy.Poly((s * sympy.eye(n) - (a - b * gain)).det(), s)


def _hurwitz(p: sympy.Poly) -> bool:
    """Every root in Re s < 0, by the kernel's exact Hurwitz determinants."""
    return hurwitz_failure(fmpq_poly([fmpq(int(c.p), int(c.q)) for c in reversed(p.all_coeffs())])) is None


@from_proof("single_link", "linearizing_law")
def link_error_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(130): under (131) the error obeys ë + k2ė + k1e = 0, k1, k2 of single_link.sys."""
    values = {p.name: p.value for p in load(SYSTEMS_DIR / "single_link.sys").parameters}
    gain = _gain(cert)
    k1, k2 = values["k1"], values["k2"]
    ok = gain == sympy.Matrix([[k1, k2]])
    return (f"ë + {k2}·ė + {k1}·e = 0 (K = {gain.tolist()[0]})", "reproduced" if ok else "differs",
            f"{origin}: under the file's law (131) the kernel checks y'' ≡ −K(ξ − ξ*) exactly, K = [k1, k2]")


def _tracking(cert: dict[str, Any], origin: str) -> Outcome:
    p = _error_polynomial(cert)
    roots = sympy.roots(p)
    rate = cert["claims"]["decay_rates"]["feedback"]
    shown = (f"det(sI − A + BK) = {sympy.factor(p.as_expr())}: roots "
             f"{', '.join(f'{r} (×{k})' for r, k in roots.items())}; certified decay rate {rate}")
    return shown, "reproduced" if _hurwitz(p) else "differs", (
        f"{origin}: the chains under the certificate's gain; Hurwitz by the kernel's exact Hurwitz "
        "determinants (for s² + k2·s + k1 they are k2 and k1·k2, so every k1, k2 > 0 gives exponential "
        "tracking)")


link_tracking_row = from_proof("single_link", "linearizing_law")(_tracking)
torque_tracking_row = from_proof("arm_computed_torque", "linearizing_law")(_tracking)


@from_proof("single_link", "feedback_linearizable")
def link_linearizable_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Theorem 5.7 and §6.1 on Example 5.8 (n = 2): linearizable, y = q of relative degree n."""
    inst = cert["instantiation"]
    return (f"linearizable: {inst['linearizable']}, output {inst['output']}, det G ≡ {inst['determinant']}",
            "reproduced" if inst["linearizable"] == "yes" else "differs", origin)


def printed_theorem(cert: CertificateResult) -> Outcome:
    """Theorem 5.7 as printed: conditions 1 and 2 on all n fields g, …, ad_f^(n−1) g."""
    inst = cert.instantiation
    witness = inst.get("witness") or {}
    shown = (f"det G ≡ {inst['determinant']} (condition 1 holds everywhere); the kernel: linearizable "
             f"{inst['linearizable']}")
    if witness:
        shown += (f", [ad^{witness['i']} g, ad^{witness['j']} g] = ({', '.join(witness['bracket'])}) ∉ "
                  "span{g, ad_f g}")
    if inst["linearizable"] == "yes":
        return shown, "reproduced", ""
    return shown, "differs", (
        "n fields that are independent at every point span ℝⁿ, so every bracket of them lies in their span: "
        "condition 2 as printed (on all n fields) holds whenever condition 1 does, and the printed theorem "
        "calls this system linearizable. It is not (Khalil Thm 13.2, Isidori Thm 4.2.3): the involutive set "
        "must be span{g, …, ad_f^(n−2) g}, without ad_f^(n−1) g, and here [g, ad_f g] leaves span{g, ad_f g}")


@from_proof("arm_computed_torque", "relative_degree")
def torque_relative_degree_row(cert: dict[str, Any], origin: str) -> Outcome:
    """Remark 5.9: y = q has relative degree (2, 2) with decoupling matrix M(q)⁻¹."""
    a = arm()
    det = cert["instantiation"]["determinant"]
    names = {x.name: x for x in a.states} | a.parameters
    inverse = 1 / a.mass.xreplace(a.values).det()
    same = sympy.cancel(sympy.together(from_kernel(det, names).xreplace(a.values) - inverse)) == 0
    r = cert["claims"]["relative_degree"]
    return (f"r = {tuple(r)}, det(L_g L_f h) = {sympy.simplify(inverse)} = 1/det M(q)",
            "reproduced" if same and r == [2, 2] else "differs",
            f"{origin}: q̈ = M(q)⁻¹(τ − C(q, q̇)q̇ − G(q)), so L_g L_f h = M(q)⁻¹; the certified determinant "
            "equals 1/det M exactly (sympy)")


@from_proof("arm_computed_torque", "linearizing_law")
def torque_decoupled_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(133): τ = M(q)v + C(q, q̇)q̇ + G(q) gives q̈ = v, decoupled double integrators."""
    inst = cert["instantiation"]
    gain = _gain(cert)
    decoupled = all(gain[i, j] == 0 for i in range(gain.rows) for j in range(gain.cols) if j // 2 != i)
    return (f"y = q, r = {tuple(inst['relative_degree'])}: y'' ≡ −K(ξ − ξ*), K = {gain.tolist()}",
            "reproduced" if decoupled and inst["relative_degree"] == [2, 2] else "differs",
            f"{origin}: under the file's law (133) with v = −Kp(q − qR) − Kd q̇, each joint's y'' depends on "
            "its own error only (K is block diagonal): two decoupled double integrators")


CLAIMS = [
    Claim(SEED_000, "Thm 3.11, Ex. 5.8", "V ≻ 0, V̇ ≺ 0 ⟹ asymptotically stable, on the tracking error",
          "asymptotically stable", row(asymptotic_row)),
    Claim(SEED_000, "Thm 3.12, Ex. 5.8", "(68): rate λ = c3/2 and constant c = √(c2/c1), V = eᵀPe",
          "λ = c3/2, c = √(c2/c1)", row(exponential_constants_row)),
    Claim(SEED_000, "Thm 3.10, proof", "(56): x ∈ Ω_c ⟹ V(x) < α ⟹ ‖x − xe‖ < ε", "‖x − xe‖ < ε",
          row(stability_proof_row)),
    Claim(SEED_000, "§6.1 Table 1, §6.2(2)", "V̇ ≤ −αV ⟹ exponential convergence (without (61))",
          "exponential stability", row(exponential_rate_row)),
    Claim(SEED_000, "Thm 4.5, arm_pd_gravity.sys", "(94): V̇ of V (88) under (75)", "−ėᵀKd ė",
          row(vdot_row)),
    Claim(SEED_000, "Remark 4.6(2), arm_pd_gravity.sys", "V̇ only negative semi-definite: LaSalle needed",
          "semi-definite", row(semidefinite_row)),
    Claim(SEED_000, "Thm 4.5, arm_pd_gravity.sys", "(95)–(97): largest invariant set in {V̇ = 0}",
          "{(e, ė) = (0, 0)}", row(invariance_row)),
    Claim(SEED_000, "Thm 4.5, arm_pd_gravity.sys", "conclusion at qd", "locally asymptotically stable",
          row(conclusion_row)),
    Claim(SEED_000, "Assumption 4.2(1), arm_pd_gravity.sys", "M(q) = M(q)ᵀ ≻ 0", "M ≻ 0", row(inertia_row)),
    Claim(SEED_000, "Assumption 4.2(2), arm_pd_gravity.sys", "Ṁ − 2C skew-symmetric", "skew-symmetric",
          row(skew_row)),
    Claim(SEED_000, "Assumption 4.2(3), arm_pd_gravity.sys", "G(q) = ∂U/∂q for a potential U", "G = ∂U/∂q",
          row(potential_row)),
    Claim(SEED_000, "Thm 4.5, Remark 4.6(3), arm_pd_gravity.sys", "hypothesis 'qd an isolated minimum of U'",
          "needed", row(minimum_row)),
    Claim(SEED_000, "Prop. 4.4, Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kp, Kd diagonal'",
          "asymptotically stable", row(gains_row)),
    Claim(SEED_000, "Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kd ≻ 0'", "V̇ ≤ 0 since Kd > 0",
          row(damping_row)),
    Claim(SEED_000, "Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kp ≻ 0'", "e = 0 since Kp > 0 (97)",
          row(stiffness_row)),
    Claim(SEED_000, "(78)–(85), arm_pd_gravity.sys", "V̇ of V with U(q) − U(qd), under (75)",
          "−ėᵀKd ė + G(q)ᵀė (abandoned)", row(gravity_potential_row)),
    Claim(SEED_000, "Ex. 5.8, single_link.sys", "(120)–(124): relative degree of y = q",
          "r = 2, L_g L_f h = 1", row(link_relative_degree_row)),
    Claim(SEED_000, "Ex. 5.8, single_link.sys", "(120)–(128): Lie derivatives and the linearizing feedback",
          "u = v + (g/l) sin(x1), q̈ = v", row(link_law_row)),
    Claim(SEED_000, "Ex. 5.8, single_link.sys", "(130): error dynamics under (131)", "ë + k2ė + k1e = 0",
          row(link_error_row)),
    Claim(SEED_000, "Ex. 5.8, single_link.sys", "(129)–(131) for a moving reference qd(t)",
          "ë + k2ė + k1e = 0", row(tracking_law_row)),
    Claim(SEED_000, "Ex. 5.8, single_link.sys", "(130) with k1, k2 > 0: the tracking error's roots",
          "exponentially stable", row(link_tracking_row)),
    Claim(SEED_000, "Thm 5.7, Ex. 5.8, single_link.sys", "full-state linearizable (n = 2, relative degree n)",
          "linearizable", row(link_linearizable_row)),
    Claim(SEED_000, "Thm 5.7, as printed", "conditions 1–2 on all n fields ⟹ linearizable, on ẋ1 = x2 + x3², "
          "ẋ2 = x3, ẋ3 = u", "linearizable", computed(printed_theorem)),
    Claim(SEED_000, "Remark 5.9, arm_computed_torque.sys", "relative degree of y = q, decoupling matrix",
          "M(q)⁻¹ (q̈ = v)", row(torque_relative_degree_row)),
    Claim(SEED_000, "Remark 5.9, arm_computed_torque.sys", "(133): q̈ = v, decoupled double integrators",
          "decoupled", row(torque_decoupled_row)),
    Claim(SEED_000, "Remark 5.9, arm_computed_torque.sys",
          "e'' + 2e' + e = 0 per joint: characteristic roots", "exponentially stable",
          row(torque_tracking_row)),
]
