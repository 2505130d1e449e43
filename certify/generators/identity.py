"""Exact V̇ identities: ``lyapunov_identity`` (V̇ negative definite) and ``lasalle`` (V̇ ≤ 0 + invariance).

The user gives V (``with V = …``); for ``lasalle`` also L(x) and K (``with L = …, K = …``) such that,
on {V̇ = 0}, L(x)·ẇ = −K·z. The generator finds the rest with sympy, treating every sin(a) and cos(a) as
an indeterminate: S(x) with V = (x − x*)ᵀS(x)(x − x*), the states w and the matrix D with
V̇ = −wᵀDw, and a bisection cover of the atoms' box [−1, 1]^k on which S stays positive definite.
The kernel re-derives V̇ itself and checks every identity in its own exact algebra.
"""

from __future__ import annotations

from typing import Any

import sympy
from flint import arb

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System, to_kernel
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    balls_positive_definite,
    closed_loop,
    equilibrium_state,
    request_error,
)
from certify.generators.exact import rational_string

THEOREMS = {
    "lyapunov_identity": {
        "name": "Lyapunov direct method (exact identity)",
        "citation": "m‖x − x*‖² ≤ V ≤ M‖x − x*‖² and V̇ = −wᵀDw with D ≻ 0 over all states: global "
        "exponential stability (H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 4.10)",
    },
    "lasalle": {
        "name": "LaSalle invariance principle",
        "citation": "V radially unbounded, V̇ = −wᵀDw ≤ 0, and no trajectory other than x* stays in "
        "{V̇ = 0}: global asymptotic stability (Barbashin–Krasovskii–LaSalle; H. K. Khalil, Nonlinear "
        "Systems, 3rd ed., Corollary 4.2; seed 000, Theorem 3.13)",
    },
}

#: Deepest bisection of the atoms' box when covering S ≻ 0.
MAX_DEPTH = 16


def _atoms(exprs: list[sympy.Expr]) -> dict[sympy.Expr, sympy.Symbol]:
    """One indeterminate per distinct sin(a) / cos(a), ordered by printed form (the kernel's order)."""
    found: set[sympy.Expr] = set()
    for e in exprs:
        found |= e.atoms(sympy.sin, sympy.cos)
    return {a: sympy.Dummy(f"t{i}") for i, a in enumerate(sorted(found, key=to_kernel))}


def _matrix_option(request: CertificateRequest, name: str, values: dict) -> sympy.Matrix:
    value = request.options.get(name)
    if not isinstance(value, sympy.MatrixBase):
        raise request_error(request, f"'{request.kind}' needs option {name} = MATRIX")
    return sympy.Matrix(value).xreplace(values)


def _quadratic_form(expr: sympy.Expr, variables: list[sympy.Symbol]) -> sympy.Matrix | None:
    """The symmetric S with expr ≡ vᵀSv (v the variables), or None if expr is no such form."""
    s = sympy.hessian(expr, variables) / 2
    v = sympy.Matrix(variables)
    return s if sympy.expand(expr - (v.T * s * v)[0, 0]) == 0 else None


def _arb(expr: sympy.Expr, env: dict[sympy.Symbol, arb]) -> arb:
    """Interval evaluation of a polynomial expression in the atom indeterminates."""
    if expr in env:
        return env[expr]
    if expr.is_Rational:
        return arb(int(expr.p)) / int(expr.q)
    if expr.is_Add:
        return sum((_arb(a, env) for a in expr.args), arb(0))
    if expr.is_Mul:
        out = arb(1)
        for a in expr.args:
            out *= _arb(a, env)
        return out
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        return _arb(expr.base, env) ** int(expr.exp)
    raise GenerationFailed(f"cannot bound {expr} on a box")


def _positive_on(s: sympy.Matrix, atoms: list[sympy.Symbol], box: list[tuple[arb, arb]]) -> bool:
    """Whether an arb LDLᵀ proves S ≻ 0 for every atom value in the box."""
    env = {a: arb((lo + hi) / 2, (hi - lo) / 2) for a, (lo, hi) in zip(atoms, box, strict=True)}
    return balls_positive_definite([[_arb(s[i, j], env) for j in range(s.cols)] for i in range(s.rows)])


def _cover(s: sympy.Matrix, atoms: list[sympy.Symbol], box: list[tuple[arb, arb]], depth: int = 0) -> Any:
    """A bisection tree over the atoms' box whose every leaf proves S ≻ 0 ("positive")."""
    if _positive_on(s, atoms, box):
        return "positive"
    if depth >= MAX_DEPTH:
        raise GenerationFailed("S(x) could not be proved positive definite on the atoms' box")
    d = depth % len(atoms)
    lo, hi = box[d]
    mid = (lo + hi) / 2
    left = [*box[:d], (lo, mid), *box[d + 1:]]
    right = [*box[:d], (mid, hi), *box[d + 1:]]
    return [d, _cover(s, atoms, left, depth + 1), _cover(s, atoms, right, depth + 1)]


def generate(system: System, request: CertificateRequest) -> Generated:
    """A ``lyapunov_identity`` or ``lasalle`` certificate for the closed loop at the equilibrium."""
    values = system.parameter_values()
    given = request.options.get("V")
    if not isinstance(given, sympy.Expr):
        raise request_error(request, f"'{request.kind}' needs option V = EXPRESSION")
    states = list(system.states)
    f = closed_loop(system, request)
    x_star = equilibrium_state(system, request)
    v = given.xreplace(values)
    vdot = sum((sympy.diff(v, x) * fx for x, fx in zip(states, f, strict=True)), sympy.Integer(0))
    atom_map = _atoms([v, vdot])
    shift = {x: x + x_star[x] for x in states}  # the polynomial part in y = x − x*
    v_form = _quadratic_form(sympy.expand(v.xreplace(atom_map).xreplace(shift)), states)
    if v_form is None:
        raise request_error(request, "V is not a quadratic form (x − x*)ᵀS(x)(x − x*) with S depending on "
                                     "sin/cos terms only")
    vdot_y = sympy.cancel(sympy.together(vdot.xreplace(atom_map).xreplace(shift)))
    used = [x for x in states if x in vdot_y.free_symbols]
    d = _quadratic_form(sympy.expand(-vdot_y), used) if used else sympy.zeros(0, 0)
    if d is None or any(not e.is_Rational for e in d):
        raise GenerationFailed("V̇ is not −wᵀDw for a constant matrix D in the exact algebra")
    inverse = {t: a for a, t in atom_map.items()}
    s_atoms = sorted(v_form.free_symbols & set(inverse), key=lambda t: to_kernel(inverse[t]))
    if request.kind == "lyapunov_identity" and (len(used) != len(states) or not d.is_positive_definite):
        raise GenerationFailed("V̇ is not negative definite in all states: ask for 'lasalle' instead")
    cover = _cover(v_form, s_atoms, [(arb(-1), arb(1))] * len(s_atoms)) if s_atoms else "positive"

    s_strings = [[to_kernel(v_form[i, j].xreplace(inverse)) for j in range(v_form.cols)]
                 for i in range(v_form.rows)]
    d_strings = [[rational_string(d[i, j]) for j in range(d.cols)] for i in range(d.rows)]
    instantiation: dict[str, Any] = {
        "equilibrium": request.at, "V": to_kernel(v), "V_form": s_strings,
        "S_atoms": [to_kernel(inverse[t]) for t in s_atoms], "S_cover": cover,
        "decrease": {"states": [x.name for x in used], "D": d_strings},
    }
    obligations = ["equilibrium", "V_form", "S_positive_definite", "derivative_identity", "D_definite"]
    if request.kind == "lasalle":
        l_matrix, k_matrix = _matrix_option(request, "L", values), _matrix_option(request, "K", values)
        instantiation["invariance"] = {"L": [[to_kernel(e) for e in row] for row in l_matrix.tolist()],
                                       "K": [[rational_string(e) for e in row] for row in k_matrix.tolist()]}
        obligations.append("invariance")
    vdot_claim = to_kernel(-(sympy.Matrix([x - x_star[x] for x in used]).T * d
                             * sympy.Matrix([x - x_star[x] for x in used]))[0, 0]) if used else "0"
    certificate = {
        "id": certificate_id(request),
        "kind": request.kind,
        "theorem": THEOREMS[request.kind],
        "instantiation": instantiation,
        "claims": {"V": to_kernel(v), "Vdot": vdot_claim,
                   "method": "exact identity" if request.kind == "lyapunov_identity" else "LaSalle"},
        "obligations": [{"name": name, "method": "rigorous" if name == "S_positive_definite" and s_atoms
                         else "exact", "hint": {}} for name in obligations],
    }
    box = {x: (float(x_star[x]) - 1.0, float(x_star[x]) + 1.0) for x in states}
    evidence = {"atoms": [to_kernel(inverse[t]) for t in s_atoms], "trig_atoms_in_Vdot": len(atom_map)}
    return Generated(certificate, evidence,
                     CertifiedSet(V=v, equilibrium=x_star, box=box,
                                  claim="global" if request.kind == "lyapunov_identity" else "lasalle"))
