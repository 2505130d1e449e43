"""Kalman rank certificates (docs/formats.md, "Kalman certificate"): obligations, then claims.

The kernel recomputes A and B itself (forward-mode Jacobian at the point) and builds the controllability
matrix C = [B AB … A^{n−1}B] from them; the certificate's A, B are only compared, its hints only checked.
An ``observability`` certificate is the same checks on the dual pair (Aᵀ, Cᵀ), C = ∂h/∂x of its outputs:
[Cᵀ AᵀCᵀ …] is the observability matrix O transposed, and its left null vectors span O's null space.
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
from certify.kernel.expr import Expr, degree
from certify.kernel.linalg import Matrix, charge_product, controllability, matrices, minor, rank
from certify.kernel.numbers import Value, is_zero, show
from certify.kernel.obligations import reject, undecided
from certify.kernel.roots import algebraic_names, written
from certify.kernel.schema import Number, System, array, fields, integer, join, rational
from certify.kernel.statements import DISCRETE_TIME, THEOREMS, equilibrium, fill, modes


@dataclass(frozen=True)
class _Pair:
    """What differs between controllability of (A, B) and observability of (A, C), checked as (Aᵀ, Cᵀ)."""

    kind: str
    matrix: str  # B or C
    word: str  # controllable or observable
    a: str  # the pair (a, b) whose controllability is checked: (A, B) or (Aᵀ, Cᵀ)
    b: str
    symbol: str  # [b ab … a^(n−1)b], named: C or Oᵀ
    name: str

    @property
    def modes(self) -> str:
        return f"un{self.word}_modes"

    def theorems(self, discrete: bool) -> tuple[str, str]:
        """The theorem with ``equilibrium: null`` (the system itself), then at a named equilibrium, of the
        time domain (continuous or ``discrete``)."""
        linear, linearized = (t for t in THEOREMS[self.kind] if (t in DISCRETE_TIME) == discrete)
        return linear, linearized

    @property
    def order(self) -> tuple[str, ...]:
        return ("equilibrium", "linearization", "rank_lower_bound", "rank_upper_bound", self.modes)

    @property
    def claims(self) -> tuple[str, ...]:
        return ("n", "rank", self.word, self.modes, "modes_complete")


CONTROL = _Pair("kalman", "B", "controllable", "A", "B", "C", "controllability matrix")
OBSERVE = _Pair("observability", "C", "observable", "Aᵀ", "Cᵀ", "Oᵀ", "observability matrix O, transposed,")


@dataclass
class _State:
    """What the obligations establish, in order, for the ones after them."""

    system: System
    pair: _Pair
    equilibrium: str | None
    a_cert: list[list[Number]]
    b_cert: list[list[Number]]  # B, or the observability pair's C
    outputs: list[Expr]  # h, for the observability pair; its text for the statement
    outputs_text: list[str]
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

    @property
    def m(self) -> int:
        """The columns of B (inputs), or of Cᵀ (outputs)."""
        return len(self.outputs) if self.pair is OBSERVE else len(self.system.inputs)


def _equilibrium(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    s = st.system
    st.env = point(s, st.equilibrium)
    affine = s.states + s.inputs if st.equilibrium is None else ()
    method, words = at_rest(s, st.equilibrium, s.dynamics, affine=affine)
    for i, h in enumerate(st.outputs if affine else ()):
        if degree(h, frozenset(affine)) > 1:
            raise reject(f"output {i} is not (syntactically) affine in {', '.join(affine)}, as a claim about "
                         "the system itself needs: name the equilibrium for its linearization")
    if st.equilibrium is None:
        return method, (f"the dynamics{' and outputs' if st.outputs else ''} are affine in the states and "
                        f"inputs and f(0, 0) = 0 exactly, so (A, {st.pair.matrix}) is the system itself")
    return method, f"{words}; the theorem concerns the linearization there"


def _linearization(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    s, n = st.system, st.n
    if st.env is None:
        raise undecided("not checked: the point of the equilibrium obligation is undefined", "exact")
    jac = jacobian_at(s.dynamics, st.env, s.states + s.inputs)
    a, b = [row[:n] for row in jac], [row[n:] for row in jac]
    if st.pair is OBSERVE:  # the dual pair (Aᵀ, Cᵀ)
        b = jacobian_at(st.outputs, st.env, s.states)
        st.a, st.b = (m.transpose() for m in matrices(a, b))
    else:
        st.a, st.b = matrices(a, b)
    ob.compare("A", a, st.a_cert)
    ob.compare(st.pair.matrix, b, st.b_cert)
    method = "exact" if isinstance(st.a, fmpq_mat) else "rigorous"
    what = "∂f/∂x and ∂h/∂x" if st.pair is OBSERVE else "∂f/∂x and ∂f/∂u"
    return method, (f"{what} at the point, recomputed by forward-mode differentiation, match A and "
                    f"{st.pair.matrix} (exact entries equal; interval entries contain the kernel's "
                    "enclosure)")



def _indices(x: object, path: str, bound: int) -> list[int]:
    values = [integer(v, join(path, i), 0, bound - 1) for i, v in enumerate(array(x, path, bound))]
    if len(set(values)) < len(values):
        raise reject(f"{path}: repeated index in {values}")
    return values


def _rank_lower_bound(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    m = st.m
    rows = _indices(hint["rows"], join(path, "rows"), st.n)
    cols = _indices(hint["cols"], join(path, "cols"), st.n * m)
    if len(rows) != len(cols):
        raise reject(f"rows {rows} and cols {cols} have different lengths")
    a, b = _ab(st)
    method = "exact" if isinstance(a, fmpq_mat) else "rigorous"
    det = minor(controllability(a, b, max(cols) // m + 1 if cols else 0), rows, cols)
    z = is_zero(det)
    pr = st.pair
    what = f"minor rows {rows} cols {cols} of the {pr.name}"
    if z:
        raise reject(f"{what} is 0", method)
    if z is None:
        raise undecided(f"the enclosure {show(det)} of the {what} contains 0", method)
    st.r_lo = len(rows)
    return method, (f"{what} {pr.symbol} = [{pr.b} {pr.a}{pr.b} … {pr.a}^(n−1){pr.b}] is {show(det)} ≠ 0, so "
                    f"rank {pr.symbol} ≥ {len(rows)}")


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
    block, k, pr = ws, ws.nrows(), st.pair
    for power in range(n):  # wᵀ a^power b = 0 for every power < n
        charge_product(block, a)
        product = block * b
        for i in range(k):
            if any(product[i, j] != 0 for j in range(b.ncols())):
                raise reject(f"left null vector {i}: wᵀ{pr.a}^{power}{pr.b} ≠ 0, so wᵀ{pr.symbol} ≠ 0")
        block = block * a
    if rank(ws) < k:
        raise reject("the left null vectors are linearly dependent")
    st.r_hi, st.left_null = n - k, ws
    return "exact", (f"{k} independent rational vectors w with wᵀ{pr.symbol} = 0 exactly, so "
                     f"rank {pr.symbol} ≤ {n} − {k}")


def _modes(st: _State, hint: dict[str, object], path: str) -> tuple[str, str]:
    pr, mode = st.pair, f"un{st.pair.word} mode"
    if st.left_null is None:
        raise undecided("not checked: needs the left null vectors W of rank_upper_bound", "exact")
    w, k = st.left_null, st.left_null.nrows()
    quotient = sc.rationals(hint["quotient"], join(path, "quotient"), k, k)
    a, _ = _exact_ab(st)
    charge_product(w, a)
    if w * a != quotient * w:
        raise reject(f"W{pr.a} ≠ ĀW: Ā is not the map {pr.a} induces on the span of the left null vectors W")
    chi = quotient.charpoly()
    st.modes = algebraic_names(chi)
    detail = (f"W{pr.a} = ĀW exactly for the {k} left null vectors W of {pr.symbol}: each eigenvalue of Ā (a "
              f"left eigenvector z gives (zᵀW){pr.a} = λzᵀW, zᵀW ≠ 0, zᵀW{pr.b} = 0) is an {mode} (PBH); "
              f"χ_Ā(s) = {written(chi)}, roots {st.modes}")
    if st.r_lo is not None and k == st.n - st.r_lo:
        return "exact", detail + (f"; W has n − rank = {k} rows, so it spans the left null space of "
                                  f"{pr.symbol} and these are all the {mode}s, with multiplicity")
    return "exact", detail + "; W has fewer than n − rank rows, so the list may be incomplete"


_CHECKS: dict[str, Callable[[_State, dict[str, object], str], tuple[str, str]]] = {  # by obligation name
    "equilibrium": _equilibrium, "linearization": _linearization, "rank_lower_bound": _rank_lower_bound,
    "rank_upper_bound": _rank_upper_bound, CONTROL.modes: _modes, OBSERVE.modes: _modes}


def _listed(st: _State) -> list[str]:
    c, p = st.claims, join(st.path, st.pair.modes)
    return [sc.string(x, join(p, i)) for i, x in enumerate(array(c[st.pair.modes], p, st.n))]


def _claims(st: _State, c: dict[str, object], path: str) -> tuple[str, str]:
    n, claimed_n = st.n, integer(c["n"], join(path, "n"), 0, sc.MAX_STATES)
    r = integer(c["rank"], join(path, "rank"), 0, sc.MAX_STATES)
    pr, key = st.pair, st.pair.modes
    holds = sc.boolean(c[pr.word], join(path, pr.word))
    complete = sc.boolean(c["modes_complete"], join(path, "modes_complete"))
    modes = _listed(st)
    if claimed_n != n:
        raise reject(f"claims.n: claimed {claimed_n}, but the system has {n} states")
    r_hi = st.r_hi if "rank_upper_bound" in st.present else n
    if st.r_lo is None or r_hi is None:
        raise undecided("claims.rank: not established (a rank obligation is not verified)", "exact")
    if not st.r_lo == r == r_hi:
        raise reject(f"claims.rank: claimed {r}, but the obligations prove {st.r_lo} ≤ rank ≤ {r_hi}")
    if holds != (r == n):
        raise reject(f"claims.{pr.word}: claimed {str(holds).lower()}, but rank {r} "
                      f"{'=' if r == n else '<'} n = {n}")
    if r == n and modes:
        raise reject(f"claims.{key}: claimed {modes}, but (A, {pr.matrix}) is {pr.word}")
    if r < n and key not in st.present:
        raise reject(f"claims.{key}: rank < n needs the {key} obligation")
    if r < n and st.modes is None:
        raise undecided(f"claims.{key}: not established (its obligation is not verified)", "exact")
    if r < n and sorted(modes) != sorted(st.modes or []):
        raise reject(f"claims.{key}: claimed {modes}, but the obligation shows {st.modes}")
    if complete != (r == n or len(st.modes or []) == n - r):  # W spans the left null space: all modes
        raise reject(f"claims.modes_complete: claimed {str(complete).lower()}, but the obligations name "
                      f"{len(st.modes or [])} modes for n − rank = {n - r}")
    return "exact", (f"n = {n}, rank = {r}, {pr.word} = {str(holds).lower()}, {key} = {modes} and "
                     f"modes_complete = {str(complete).lower()} follow from the obligations")


def _statement(st: _State) -> tuple[str, str]:
    """What the certificate says, from its claims (checked by ``_claims``) and its equilibrium."""
    pr, theorem, discrete = st.pair, st.theorem, st.system.discrete
    n, r = st.n, integer(st.claims["rank"], join(st.path, "rank"), 0, sc.MAX_STATES)
    linearized = theorem == pr.theorems(discrete)[1]
    word = "reachable" if discrete and pr is CONTROL else pr.word  # discrete time: the test is reachability
    steps = {CONTROL: ": every state is reached from every state within n steps, so it is controllable",
             OBSERVE: ": x_0 is determined by y_0, …, y_(n−1)"}[pr] if discrete else ""
    if r == n:
        prop = f"is {word} (rank {r} of {n}{steps})" + (f", so the plant is locally {pr.word} there"
                                                        if linearized and pr is CONTROL else "")
        short = f"locally {pr.word}" if linearized and pr is CONTROL else word
    else:
        listed = _listed(st)
        prop = f"is not {word} (rank {r} of {n}); " + modes(listed, f"un{word}")
        if discrete and pr is CONTROL and listed and set(listed) == {"0"} and len(listed) == n - r:
            prop += "; every unreachable mode is λ = 0, so it is still controllable to the origin in n steps"
        prop += f": this says nothing about the plant's {pr.kind if pr is OBSERVE else 'controllability'}" \
            if linearized else ""
        short = f"linearization not {word}" if linearized else f"not {word}"
    outputs = ", ".join(st.outputs_text)
    return fill(pr.kind, theorem, {**equilibrium(st.system, st.equilibrium), "property": prop,
                                   "short": short, "outputs": outputs})


Reader = Callable[[Mapping[str, object], System, str, str, dict[str, object]], _State]


def _instantiate(pair: _Pair) -> Reader:
    """The reader of a ``pair.kind`` certificate: its instantiation, and the theorem its equilibrium needs."""
    def read(cert: Mapping[str, object], system: System, path: str, theorem: str,
             claims: dict[str, object]) -> _State:
        require_ordinary(system, pair.kind)
        ip = join(path, "instantiation")
        inst = fields(cert["instantiation"], ip, _keys(pair))
        eq = None if inst["equilibrium"] is None else sc.string(inst["equilibrium"], join(ip, "equilibrium"))
        expected = pair.theorems(system.discrete)[eq is not None]
        if theorem != expected:
            where = "null" if eq is None else repr(eq)
            raise FormatError(f"{join(path, 'theorem.name')}: with equilibrium {where} the theorem is "
                              f"'{expected}'")
        texts: list[str] = []
        if pair is OBSERVE:
            op = join(ip, "outputs")
            texts = [sc.string(e, join(op, i))
                     for i, e in enumerate(array(inst["outputs"], op, sc.MAX_ITEMS))]
            if not texts:
                raise FormatError(f"{op}: observability needs at least one output")
        n = len(system.states)
        m = len(texts) if pair is OBSERVE else len(system.inputs)
        a = sc.matrix(inst["A"], join(ip, "A"), n, n)
        b = sc.matrix(inst[pair.matrix], join(ip, pair.matrix), m if pair is OBSERVE else n,
                      n if pair is OBSERVE else m)
        outputs = [sc.expression(t, join(join(ip, "outputs"), i), [*(p for p, _ in system.parameters),
                                                                    *system.states, *system.inputs])
                   for i, t in enumerate(texts)]
        return _State(system, pair, eq, a, b, outputs, texts, theorem, claims, join(path, "claims"))
    return read


def _keys(pair: _Pair) -> tuple[str, ...]:
    return ("equilibrium", "outputs", "A", "C") if pair is OBSERVE else ("equilibrium", "A", "B")


HINTS = {"equilibrium": (), "linearization": (), "rank_lower_bound": ("rows", "cols"),
         "rank_upper_bound": ("left_null_vectors",), CONTROL.modes: ("quotient",),
         OBSERVE.modes: ("quotient",)}
KIND, OBSERVABILITY = (
    ob.Kind((_keys(pair), pair.claims, pair.order), _instantiate(pair), _CHECKS, _claims, _statement, HINTS,
            3, present=True, theorem=True, discrete=(pair.kind,)) for pair in (CONTROL, OBSERVE))
