"""Seed 002 §3.3 (the crane's feedback linearization and dynamic extension) and its MATLAB script (3.2)–(3.5),
recomputed from systems/crane.sys.

The relative degrees, the decoupling matrix's rank and the extension's orders come from the crane's
certificates (proofs/crane.cert.json) once the kernel verifies them; the one-integrator extension the script
rejects and the rope direction (3.32) are recomputed here, the first with the kernel's exact Lie derivatives,
the second with sympy from the model's load position. `CLAIMS` lists the rows.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import sympy
from flint import fmpq

from certify.dsl import load, to_kernel
from certify.generators.relative_degree import orders, output_instance
from certify.kernel import algebra, linearization
from certify.kernel import schema as sc
from certify.kernel.controlaffine import Instance
from certify.reproduce.claim import SEED_002, SYSTEMS_DIR, Claim, Outcome, from_proof, row


@from_proof("crane", "relative_degree")
def relative_degree_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.2): the load position's vector relative degree."""
    r = cert["claims"]["relative_degree"]
    return f"[{', '.join(map(str, r))}]", "reproduced" if r == [2, 2, 2] else "differs", origin


@from_proof("crane", "relative_degree")
def singular_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.2): the decoupling matrix α(x) = L_g L_f h is singular at every x."""
    rank = cert["claims"]["rank"]
    note = (f"{origin}: every 2×2 minor of α(x) is identically 0 and one entry is not, so α(x) has rank 1 "
            "at every state: the trolley and rope accelerations move the load only along the rope at first")
    return f"rank {rank} at every x", "reproduced" if rank < 3 else "differs", note


@from_proof("crane", "linearizing_law")
def one_integrator_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.3), first step: u3 from ÿ3 = ν with ν̇ = w3 does not give full relative degree."""
    inst = json.loads(json.dumps(cert["instantiation"]))
    inst["extension"]["states"] = inst["extension"]["states"][:1]
    inst["point"].pop(cert["instantiation"]["extension"]["states"][1])
    inst["relative_degree"], inst["designs"] = [1, 1, 1], []
    inst["law"]["u"] = ["0"] * len(inst["law"]["u"])  # the law of the longer extension is not needed
    canonical = sc.read_system(load(SYSTEMS_DIR / "crane.sys").canonical())
    st = linearization.instantiate({"instantiation": inst}, canonical, "one integrator")
    r = orders(st)
    st.d["relative_degree"] = r
    alg, a = st.algebra(), st.decoupling()
    zero_columns = [st.system.inputs[j] for j in range(3) if all(alg.zero(row[j]) is True for row in a)]
    singular = alg.zero(algebra.det(alg, a)) is True
    shown = f"r = ({', '.join(map(str, r))}), Σ r_i = {sum(r)} < n = {st.n}" + (
        f"; the decoupling matrix has zero columns {', '.join(zero_columns)}" if zero_columns else "")
    note = ("with one integrator the inputs u1, u2 drop out of y''' (their columns of the decoupling matrix "
            "are identically 0), so it is singular: the script's second integrator ν̈ = w3 is needed; "
            f"recomputed with the kernel's exact Lie derivatives from {origin}'s ψ")
    return shown, "reproduced" if singular and sum(r) < st.n else "differs", note


@from_proof("crane", "linearizing_law")
def extended_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.3)–(3.4): after the second integrator the relative degree is (4, 4, 4)."""
    r = cert["claims"]["relative_degree"]
    det = cert["instantiation"]["determinant"]
    note = (f"{origin}: det of the decoupling matrix ≡ {det}, zero only where "
            "ν = −g (a slack rope: the load falls freely), and y_i'''' = v_i exactly under the generated law")
    return f"[{', '.join(map(str, r))}]", "reproduced" if r == [4, 4, 4] else "differs", note


@from_proof("crane", "linearizing_law")
def psi_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.37): u3 = ψ(x, ν)."""
    law = cert["instantiation"]["extension"]["law"]
    uses = [u for u in ("u1", "u2") if u in law]
    if not uses:
        return "ψ(x, ν)", "reproduced", origin
    return (f"ψ(x, ν, {', '.join(uses)})", "differs",
            f"{origin}: solving ÿ3 = ν for u3 leaves {' and '.join(uses)} in ψ (ÿ3 depends on every input "
            "through the rope direction), as the script's own ext_control takes u1, u2 as arguments; "
            "(3.37)'s ψ(x, ν) omits them")


def rope_direction_row() -> Outcome:
    """(3.32): Q = (r_t − r_l)/‖r_t − r_l‖ = [Sβ, CβSα, CβCα], and Qᵀ J_l = 0 (3.33)."""
    system = load(SYSTEMS_DIR / "crane.sys")
    x = {s.name: s for s in system.states}
    a, b, al, be = x["a"], x["b"], x["alpha"], x["beta"]
    load_position = sympy.Matrix([e for _, e in system.outputs])
    rope = sympy.Matrix([a, b, 0]) - load_position
    unit = (rope / x["l"]).applyfunc(sympy.simplify)
    printed = sympy.Matrix([sympy.sin(be), sympy.cos(be) * sympy.sin(al), sympy.cos(be) * sympy.cos(al)])
    jacobian = load_position.jacobian([al, be])
    residual = (printed.T * jacobian).applyfunc(sympy.simplify)
    at = {al: sympy.pi / 6, be: sympy.pi / 6, x["l"]: 1}
    shown = f"Q = {list(unit)}"
    if sympy.simplify(unit - printed) == sympy.zeros(3, 1):
        return shown, "reproduced", ""
    note = ("from the model's load position y = (a + l·Sβ, b + l·CβSα, −l·CβCα) (the MATLAB h), the unit "
            "vector from the load to the trolley is (−Sβ, −CβSα, CβCα): the printed Q has the first two "
            "components of the opposite vector and the third of this one, so it is not along the rope, and "
            f"(3.33)'s Qᵀ·J_l = 0 fails for it: Qᵀ·∂y/∂α = {sympy.simplify(residual[0])} = "
            f"{sympy.nsimplify(residual[0].subs(at))} at α = β = π/6, l = 1 (0 for the true Q)")
    return shown, "differs", note


@from_proof("crane", "linearizing_law")
def high_gain_row(cert: dict[str, Any], origin: str) -> Outcome:
    """§3.2.6 and the script's high gain: K̃ = K·D⁻¹ε⁻¹ moves the error dynamics' eigenvalues by 1/ε."""
    rates = {k: Fraction(v) for k, v in cert["claims"]["decay_rates"].items()}
    lqr, high = rates["lqr"], rates["high_gain"]
    ratio = high / lqr
    shown = (f"certified decay rates {float(lqr):.3g} (LQR) and {float(high):.3g} (ε = 2/5): ratio "
             f"{float(ratio):.4g}")
    note = (f"{origin}: per chain A − BK_ε = ε⁻¹·D(A − BK)D⁻¹ with D = diag(ε⁴, …, ε) (hand), so the "
            "eigenvalues scale by 1/ε = 5/2; both decay rates are 0.99 of the float ones, rounded down, and "
            "certified by exact LDLᵀ")
    return shown, "reproduced" if abs(ratio - Fraction(5, 2)) < Fraction(1, 100) else "differs", note


def _printed_scaling(eps: Fraction, n: int, k: list[Fraction]) -> list[list[Fraction]]:
    """ε·D⁻¹(A − BK̃)D − (A − BK) for one chain of n integrators with (3.14)'s D read as diag(ε^n, …, ε)
    (n entries: the printed diag(ε^n, …, 1) has n + 1) and K̃ = K·D⁻¹·ε⁻¹ (exact)."""
    d = [eps ** (n - i) for i in range(n)]
    a = [[Fraction(int(j == i + 1)) for j in range(n)] for i in range(n)]
    k_tilde = [k[j] / (d[j] * eps) for j in range(n)]
    closed = [[a[i][j] - (k_tilde[j] if i == n - 1 else 0) for j in range(n)] for i in range(n)]
    nominal = [[a[i][j] - (k[j] if i == n - 1 else 0) for j in range(n)] for i in range(n)]
    return [[eps * closed[i][j] * d[j] / d[i] - nominal[i][j] for j in range(n)] for i in range(n)]


@from_proof("crane", "model_following")
def scaling_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.14)–(3.15): D = diag(ε^n, ε^(n−1), …, 1) and K̃ = K·D⁻¹·ε⁻¹ as printed."""
    inst = cert["instantiation"]
    eps, n = Fraction(inst["epsilon"]), inst["relative_degree"][0]
    k = [Fraction(x) for x in inst["gain"][0][:n]]
    residual = _printed_scaling(eps, n, k)
    off = next((r[j] for r in residual for j in range(n) if r[j]), Fraction(0))
    note = (f"{origin}: as printed, D = diag(ε^{n}, …, 1) has {n + 1} entries for a chain of {n}; with "
            f"D = diag(ε^{n - 1}, …, ε, 1) the identity ε·D⁻¹(A − BK̃)D = A − BK holds exactly (the kernel's "
            f"scaling obligation), while D = diag(ε^{n}, …, ε) gives A − BK/ε instead (an entry of the "
            f"difference is {float(off):.6g} at ε = {eps})")
    return f"D = diag(ε^{n - 1}, …, ε, 1) ({n} entries)", "differs", note


@from_proof("crane", "model_following")
def time_scaled_row(cert: dict[str, Any], origin: str) -> Outcome:
    """(3.17): ε·ζ̇ = (A + BK)ζ + ε·B·Δ for ζ = D⁻¹ξ̃ (the seed's K is the negative of certify's)."""
    star = cert["claims"]["eps_star"]
    note = (f"{origin}: the kernel checks ε·D⁻¹(A − BK_ε)D = A − BK exactly and D⁻¹B = B holds for the "
            "chains' B, so ζ = D⁻¹ξ̃ obeys ε·ζ̇ = (A − BK)ζ + ε·BΔ (the seed's A + BK with K = −[α_0, …]); "
            + ("no bound on ε from the declared perturbation" if star is None else
               f"the certified ε* = q/(2Lβ) = {float(Fraction(star)):.6g} for the declared ‖Δ‖ ≤ δ + L‖ξ̃‖"))
    return "ε·ζ̇ = (A − BK)ζ + ε·BΔ", "reproduced", note


@from_proof("crane", "model_following")
def peaking_row(cert: dict[str, Any], origin: str) -> Outcome:
    """§3.2.7, Figures 3.9–3.10: the high-gain input peaks at t = 0, model following's does not."""
    claims = cert["claims"]
    high = max(Fraction(x) for x in claims["peak_high_gain_start"])
    mfc = max(Fraction(x) for x in claims["peak_model_following"])
    shown = f"high gain |v(0)| up to {float(high):.4g}; model following |v(t)| ≤ {float(mfc):.4g} for all t"
    note = (f"{origin}: from the declared box of initial errors, with the model started at the plant's "
            "state; a theorem of the kernel, not a plot (the figures show the same for particular runs)")
    return shown, "reproduced" if high > mfc else "differs", note


def _crane_instance(path: Path) -> tuple[Instance, list[Any]]:
    """The crane's kernel Lie-derivative instance (outputs y) and its full dynamics f(x, u) as quotients."""
    system = load(path)
    canonical = sc.read_system(system.canonical())
    st = output_instance(canonical, [to_kernel(e) for _, e in system.outputs], [2, 2, 2], {})
    alg = st.algebra()
    return st, [alg.convert(e) for e in canonical.dynamics]


def jacobian_row(path: Path = SYSTEMS_DIR / "crane.sys") -> Outcome:
    """(3.28): J_l = ∂y/∂θ, θ = (α, β)."""
    st, _ = _crane_instance(path)
    alg, states = st.algebra(), list(st.system.states)
    printed = [["0", "l*cos(beta)"], ["l*cos(beta)*cos(alpha)", "-l*sin(beta)*sin(alpha)"],
               ["l*cos(beta)*sin(alpha)", "l*sin(beta)*cos(alpha)"]]
    allowed = [*(p for p, _ in st.system.parameters), *states]
    for i, entries in enumerate(printed):
        for j, angle in enumerate(("alpha", "beta")):
            entry = alg.convert(sc.expression(entries[j], "J_l", allowed))
            diff = alg.add(alg.derivative(st.lie_f0(i, 0), states.index(angle)), alg.neg(entry))
            if alg.zero(diff) is not True:
                return (f"∂y_{i + 1}/∂{angle} ≠ {entries[j]}", "differs",
                        "recomputed from the model's load position (the MATLAB h) in the exact algebra")
    return "J_l as printed", "reproduced", "every entry equals ∂y/∂θ of the model's load position, exactly"


def newton_euler_row(path: Path = SYSTEMS_DIR / "crane.sys") -> Outcome:
    """(3.33)–(3.35): the model's accelerations obey J_lᵀ(ÿ − g) = 0 (the rope force along the rope only)."""
    st, f = _crane_instance(path)
    alg, states = st.algebra(), list(st.system.states)
    zero = alg.num(fmpq(0))
    gravity = [zero, zero, alg.neg(alg.convert(sc.expression("g0", "g", ["g0"])))]
    accel = [alg.lie(alg.lie(st.lie_f0(i, 0), f), f) for i in range(3)]
    for angle in ("alpha", "beta"):
        column = [alg.derivative(st.lie_f0(i, 0), states.index(angle)) for i in range(3)]
        residual = alg.sum(alg.mul(column[i], alg.add(accel[i], alg.neg(gravity[i]))) for i in range(3))
        if alg.zero(residual) is not True:
            return f"J_lᵀ(ÿ − g) ≠ 0 (∂/∂{angle})", "differs", "the model's ÿ, in the exact algebra"
    return ("J_lᵀ(ÿ − g) ≡ 0", "reproduced",
            "along the model's dynamics (3.35) with every input symbolic, both components of J_lᵀ(ÿ − g) "
            "are identically 0 in the exact algebra: the only force besides gravity is along the rope, i.e. "
            "along the true rope direction (−Sβ, −CβSα, CβCα) (the printed (3.32) is not orthogonal to J_l)")


#: Seed 002 §3.3 and its MATLAB script: the crane's relative degree, dynamic extension and linear designs.
CLAIMS = [
    Claim(SEED_002, "§3.3.2, script (3.2), crane.sys", "vector relative degree of the load position y",
          "[2, 2, 2]", row(relative_degree_row)),
    Claim(SEED_002, "script (3.2), crane.sys", "decoupling matrix α(x) = L_g L_f h", "singular ∀x",
          row(singular_row)),
    Claim(SEED_002, "(3.28), crane.sys", "Jacobian of the load position over θ = (α, β)",
          "J_l = [[0, lCβ], [lCβCα, −lSβSα], [lCβSα, lSβCα]]", row(jacobian_row)),
    Claim(SEED_002, "(3.33)–(3.35), crane.sys", "the model's accelerations against Newton–Euler with the "
          "rope force eliminated", "m·J_lᵀJ_l·θ̈ = −m·J_lᵀ·ÿ(t) + m·J_lᵀ·g",
          row(newton_euler_row)),
    Claim(SEED_002, "(3.32)–(3.33), crane.sys", "rope direction Q = (r_t − r_l)/‖r_t − r_l‖, QᵀJ_l = 0",
          "Q = [Sβ, CβSα, CβCα]", row(rope_direction_row)),
    Claim(SEED_002, "(3.36)–(3.37), crane.sys", "u3 solving ÿ3 − ν = 0", "u3 = ψ(x, ν)",
          row(psi_row)),
    Claim(SEED_002, "script (3.3), first step, crane.sys", "one integrator ν̇ = w3", "not enough",
          row(one_integrator_row)),
    Claim(SEED_002, "§3.3.2, script (3.3), crane.sys", "relative degree after ν̈ = w3", "[4, 4, 4]",
          row(extended_row)),
    Claim(SEED_002, "§3.2.6, script (HIGH GAIN), crane.sys", "error dynamics under K̃ = K·D⁻¹ε⁻¹, ε = 0.4",
          "eigenvalues × 1/ε", row(high_gain_row)),
    Claim(SEED_002, "(3.14)–(3.15), crane.sys", "the time-scaling matrix of K̃ = K·D⁻¹ε⁻¹",
          "D = diag(ε^n, ε^(n−1), …, 1)", row(scaling_row)),
    Claim(SEED_002, "(3.16)–(3.17), crane.sys", "the process loop in ζ = D⁻¹ξ̃", "ε·ζ̇ = (A + BK)ζ + ε·BΔ",
          row(time_scaled_row)),
    Claim(SEED_002, "§3.2.7, Figures 3.9–3.10, crane.sys", "peaking: high gain peaks at t = 0, model "
          "following (model started at the plant's state) does not", "peaks only under high gain",
          row(peaking_row)),
]
