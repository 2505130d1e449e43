"""Kalman rank certificates (docs/formats.md, "Kalman certificate"): obligations, then claims.

The kernel recomputes A and B itself (forward-mode Jacobian at the point) and builds the controllability
matrix C = [B AB … A^{n−1}B] from them; the certificate's A, B are only compared, its hints only checked.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from flint import fmpq, fmpq_mat

from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.closedloop import require_ordinary
from certify.kernel.equilibrium import at_rest, point
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import jacobian_at
from certify.kernel.linalg import Matrix, charge_product, controllability, matrices, minor, rank
from certify.kernel.numbers import Value, is_zero, show
from certify.kernel.obligations import reject, undecided
from certify.kernel.roots import algebraic_names, written
from certify.kernel.schema import Number, System, array, fields, integer, join, rational
from certify.kernel.statements import THEOREMS, equilibrium, fill, modes

LINEAR, LINEARIZED = THEOREMS["kalman"]  # equilibrium null: the system itself; named: its linearization
ORDER = ("equilibrium", "linearization", "rank_lower_bound", "rank_upper_bound", "uncontrollable_modes")
HINTS = {"equilibrium": (), "linearization": (), "rank_lower_bound": ("rows", "cols"),
         "rank_upper_bound": ("left_null_vectors",), "uncontrollable_modes": ("quotient",)}
KEYS = ("equilibrium", "A", "B")
CLAIMS = ("n", "rank", "controllable", "uncontrollable_modes", "modes_complete")


@dataclass
class _State:
    """What the obligations establish, in order, for the ones after them."""

    system: System
    equilibrium: str | None
    a_cert: list[list[Number]]
    b_cert: list[list[Number]]
    theorem: str = ""
    claims: dict[str, object] = field(default_factory=dict)  # as written, read at ``path``
    path: str = ""
    present: list[str] = field(default_factory=list)
    env: dict[str, Value] | None = None
    a: Matrix | None = None
    b: Matrix | None = None
    r_lo: int | None = None
    r_hi: int | None = None
    left_null: fmpq_mat | None = None
    modes: list[str] | None = None

    @property
    def n(self) -> int:
        return len(self.system.states)


def _equilibrium(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    s = st.system
    st.env = point(s, st.equilibrium)
    affine = s.states + s.inputs if st.equilibrium is None else ()
    method, words = at_rest(s, st.equilibrium, s.dynamics, affine=affine)
    if st.equilibrium is None:
        return method, ("the dynamics are affine in the states and inputs and f(0, 0) = 0 exactly, "
                        "so (A, B) is the system itself")
    return method, f"{words}; the theorem concerns the linearization there"


def _linearization(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    s, n = st.system, st.n
    if st.env is None:
        raise undecided("not checked: the point of the equilibrium obligation is undefined", "exact")
    jac = jacobian_at(s.dynamics, st.env, s.states + s.inputs)
    a, b = [row[:n] for row in jac], [row[n:] for row in jac]
    st.a, st.b = matrices(a, b)
    ob.compare("A", a, st.a_cert)
    ob.compare("B", b, st.b_cert)
    method = "exact" if isinstance(st.a, fmpq_mat) else "rigorous"
    return method, ("∂f/∂x and ∂f/∂u at the point, recomputed by forward-mode differentiation, match A and B "
                    "(exact entries equal; interval entries contain the kernel's enclosure)")


def _indices(x: object, path: str, bound: int) -> list[int]:
    values = [integer(v, join(path, i), 0, bound - 1) for i, v in enumerate(array(x, path, bound))]
    if len(set(values)) < len(values):
        raise reject(f"{path}: repeated index in {values}")
    return values


def _rank_lower_bound(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    m = len(st.system.inputs)
    rows = _indices(hint["rows"], join(path, "rows"), st.n)
    cols = _indices(hint["cols"], join(path, "cols"), st.n * m)
    if len(rows) != len(cols):
        raise reject(f"rows {rows} and cols {cols} have different lengths")
    a, b = _ab(st)
    method = "exact" if isinstance(a, fmpq_mat) else "rigorous"
    det = minor(controllability(a, b, max(cols) // m + 1 if cols else 0), rows, cols)
    z = is_zero(det)
    what = f"minor rows {rows} cols {cols} of the controllability matrix"
    if z:
        raise reject(f"{what} is 0", method)
    if z is None:
        raise undecided(f"the enclosure {show(det)} of the {what} contains 0", method)
    st.r_lo = len(rows)
    return method, f"{what} C = [B AB … A^(n−1)B] is {show(det)} ≠ 0, so rank C ≥ {len(rows)}"


def _ab(st: _State) -> tuple[Matrix, Matrix]:
    if st.a is None or st.b is None:
        raise undecided("not checked: the linearization could not be computed", "exact")
    return st.a, st.b


def _exact_ab(st: _State) -> tuple[fmpq_mat, fmpq_mat]:
    a, b = _ab(st)
    if not isinstance(a, fmpq_mat) or not isinstance(b, fmpq_mat):
        raise undecided("needs exact A and B, but the linearization has irrational entries")
    return a, b


def _vector(x: object, path: str, n: int) -> list[fmpq]:
    return [rational(v, join(path, j)) for j, v in enumerate(array(x, path, n, n))]


def _stack(rows: list[list[fmpq]], n: int) -> fmpq_mat:
    return fmpq_mat(len(rows), n, [v for row in rows for v in row])


def _rank_upper_bound(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    n, p = st.n, join(path, "left_null_vectors")
    ws = _stack([_vector(w, join(p, i), n) for i, w in enumerate(array(hint["left_null_vectors"], p, n))], n)
    a, b = _exact_ab(st)
    block, k = ws, ws.nrows()
    for power in range(n):  # wᵀ A^power B = 0 for every power < n
        charge_product(block, a)
        product = block * b
        for i in range(k):
            if any(product[i, j] != 0 for j in range(b.ncols())):
                raise reject(f"left null vector {i}: wᵀA^{power}B ≠ 0, so wᵀC ≠ 0")
        block = block * a
    if rank(ws) < k:
        raise reject("the left null vectors are linearly dependent")
    st.r_hi, st.left_null = n - k, ws
    return "exact", f"{k} independent rational vectors w with wᵀC = 0 exactly, so rank C ≤ {n} − {k}"


def _uncontrollable_modes(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    if st.left_null is None:
        raise undecided("not checked: needs the left null vectors W of rank_upper_bound", "exact")
    w, k = st.left_null, st.left_null.nrows()
    quotient = sc.rationals(hint["quotient"], join(path, "quotient"), k, k)
    a, _ = _exact_ab(st)
    charge_product(w, a)
    if w * a != quotient * w:
        raise reject("WA ≠ ĀW: Ā is not the map A induces on the span of the left null vectors W")
    chi = quotient.charpoly()
    st.modes = algebraic_names(chi)
    detail = (f"WA = ĀW exactly for the {k} left null vectors W of C: each eigenvalue of Ā (a left "
              "eigenvector z gives (zᵀW)A = λzᵀW, zᵀW ≠ 0, zᵀWB = 0) is an uncontrollable mode (PBH); "
              f"χ_Ā(s) = {written(chi)}, roots {st.modes}")
    if st.r_lo is not None and k == st.n - st.r_lo:
        return "exact", detail + (f"; W has n − rank = {k} rows, so it spans the left null space of C and "
                                  "these are all the uncontrollable modes, with multiplicity")
    return "exact", detail + "; W has fewer than n − rank rows, so the list may be incomplete"


_CHECKS: dict[str, Callable[[_State, dict[str, object], str], tuple[str, str]]] = {  # by obligation name
    "equilibrium": _equilibrium, "linearization": _linearization, "rank_lower_bound": _rank_lower_bound,
    "rank_upper_bound": _rank_upper_bound, "uncontrollable_modes": _uncontrollable_modes}


def _claims(st: _State, c: dict[str, object], path: str) -> tuple[str, str]:
    n, claimed_n = st.n, integer(c["n"], join(path, "n"), 0, sc.MAX_STATES)
    r = integer(c["rank"], join(path, "rank"), 0, sc.MAX_STATES)
    controllable = sc.boolean(c["controllable"], join(path, "controllable"))
    complete = sc.boolean(c["modes_complete"], join(path, "modes_complete"))
    p = join(path, "uncontrollable_modes")
    modes = [sc.string(x, join(p, i)) for i, x in enumerate(array(c["uncontrollable_modes"], p, n))]
    shown = modes
    if claimed_n != n:
        raise reject(f"claims.n: claimed {claimed_n}, but the system has {n} states")
    r_hi = st.r_hi if "rank_upper_bound" in st.present else n
    if st.r_lo is None or r_hi is None:
        raise undecided("claims.rank: not established (a rank obligation is not verified)", "exact")
    if not st.r_lo == r == r_hi:
        raise reject(f"claims.rank: claimed {r}, but the obligations prove {st.r_lo} ≤ rank ≤ {r_hi}")
    if controllable != (r == n):
        raise reject(f"claims.controllable: claimed {str(controllable).lower()}, but rank {r} "
                      f"{'=' if r == n else '<'} n = {n}")
    if r == n and modes:
        raise reject(f"claims.uncontrollable_modes: claimed {shown}, but (A, B) is controllable")
    if r < n and "uncontrollable_modes" not in st.present:
        raise reject("claims.uncontrollable_modes: rank < n needs the uncontrollable_modes obligation")
    if r < n and st.modes is None:
        raise undecided("claims.uncontrollable_modes: not established (its obligation is not verified)",
                         "exact")
    if r < n and sorted(modes) != sorted(st.modes or []):
        raise reject(f"claims.uncontrollable_modes: claimed {shown}, but the obligation shows {st.modes}")
    if complete != (r == n or len(st.modes or []) == n - r):  # W spans the left null space of C: all modes
        raise reject(f"claims.modes_complete: claimed {str(complete).lower()}, but the obligations name "
                      f"{len(st.modes or [])} modes for n − rank = {n - r}")
    return "exact", (f"n = {n}, rank = {r}, controllable = {str(controllable).lower()}, "
                     f"uncontrollable_modes = {shown} and modes_complete = {str(complete).lower()} follow "
                     "from the obligations")


def _statement(st: _State) -> tuple[str, str]:
    """What the certificate says, from its claims (checked by ``_claims``) and its equilibrium."""
    c, theorem, path = st.claims, st.theorem, st.path
    n, r = st.n, integer(c["rank"], join(path, "rank"), 0, sc.MAX_STATES)
    p = join(path, "uncontrollable_modes")
    listed = [sc.string(x, join(p, i)) for i, x in enumerate(array(c["uncontrollable_modes"], p, n))]
    linearized = theorem == LINEARIZED
    if r == n:
        prop = f"is controllable (rank {r} of {n})" + (", so the plant is locally controllable there"
                                                        if linearized else "")
        short = "locally controllable" if linearized else "controllable"
    else:
        prop = f"is not controllable (rank {r} of {n}); " + modes(listed)
        prop += ": this says nothing about the plant's controllability" if linearized else ""
        short = "linearization not controllable" if linearized else "not controllable"
    return fill("kalman", theorem, {**equilibrium(st.system, st.equilibrium), "property": prop,
                                    "short": short})


def instantiate(cert: Mapping[str, object], system: System, path: str, theorem: str,
                claims: dict[str, object]) -> _State:
    require_ordinary(system, "kalman")
    ip = join(path, "instantiation")
    inst = fields(cert["instantiation"], ip, KEYS)
    eq = None if inst["equilibrium"] is None else sc.string(inst["equilibrium"], join(ip, "equilibrium"))
    expected = LINEAR if eq is None else LINEARIZED
    if theorem != expected:
        where = "null" if eq is None else repr(eq)
        raise FormatError(f"{join(path, 'theorem.name')}: with equilibrium {where} the theorem is "
                          f"'{expected}'")
    n, m = len(system.states), len(system.inputs)
    a, b = sc.matrix(inst["A"], join(ip, "A"), n, n), sc.matrix(inst["B"], join(ip, "B"), n, m)
    return _State(system, eq, a, b, theorem, claims, join(path, "claims"))


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _claims, _statement, HINTS, 3, present=True,
               theorem=True)
