"""The exact algebra of the Lyapunov kinds (docs/formats.md, "Closed loop, shared by the Lyapunov kinds").

An expression becomes a quotient (numerator, denominator) of ``fmpq_mpoly`` in the generators
cos₀, sin₀, cos₁, sin₁, …, the states, π: one pair per distinct argument of sin/cos (keyed by the
argument's reduced quotient, so ``sin(x*2)`` and ``sin(2*x)`` are one atom). In lex order with cosᵢ
before sinᵢ the leading terms cosᵢ² of cosᵢ² + sinᵢ² − 1 are pairwise coprime: a Gröbner basis, whose
successive remainders are the unique normal form, so an identity holds iff the residual's numerator
reduces to 0 (modulo atoms related in other ways, see :meth:`zero`). Every product is charged to the work
budget before it is computed, and refused when it could have more than ``MAX_TERMS`` terms (polynomial
arithmetic can grow exponentially in its input's size: ``(x1 + … + x9 + 1)^40``).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable, Mapping, Sequence

from flint import arb, fmpq, fmpq_mat, fmpq_mpoly, fmpq_mpoly_ctx

from certify.kernel import numbers as nb
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate
from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum, names, nodes
from certify.kernel.numbers import PiMultiple, Value

Quo = tuple[fmpq_mpoly, fmpq_mpoly]  # numerator, denominator (non-zero; 1 for a polynomial)
MAX_ATOMS, MAX_DEGREE, MAX_TERMS = 500, 1000, 10**6
WITNESSES = (fmpq(1, 3), fmpq(-7, 5), fmpq(5, 2))  # x_j = t + j/7: the points where residuals are probed


class Algebra:
    """Quotients over the atoms that ``exprs`` may need (``params`` maps parameters to their values)."""

    def __init__(self, states: Sequence[str], params: Mapping[str, Value], exprs: Iterable[Expr]) -> None:
        # one atom per distinct argument (sin a and cos a share it): at most one per distinct written one
        k = len({x.arg for e in exprs for x in nodes(e) if isinstance(x, Call) and x.func in ("sin", "cos")})
        if k > MAX_ATOMS:
            raise Undecidable(f"more than {MAX_ATOMS} distinct arguments of sin/cos")
        self.ctx = fmpq_mpoly_ctx.get(tuple(f"{t}{i}" for i in range(k) for t in "cs") +
                                      tuple(f"x{j}" for j in range(len(states))) + ("pi",), "lex")
        self.gens, self.k, self.states, self.params = self.ctx.gens(), k, tuple(states), params
        self.one, self.words = self.ctx.constant(1), 1 + len(self.gens) // 8  # machine words of a monomial
        self.args: list[Quo] = []  # the argument of atom i: cos = gens[2i], sin = gens[2i + 1]
        self.keys: dict[tuple[str, str], int] = {}
        self.dens: list[fmpq_mpoly] = []  # every non-constant denominator divided by, in order
        self._dargs: dict[tuple[int, int], Quo] = {}

    def x(self, j: int) -> fmpq_mpoly:
        return self.gens[2 * self.k + j]

    def const(self, v: Value) -> fmpq_mpoly:
        if isinstance(v, PiMultiple):
            return self.gens[-1] * v.coef
        if not isinstance(v, fmpq):
            raise Undecidable(f"the exact algebra needs rational parameters, not {nb.show(v)}")
        return self.ctx.constant(v)

    def q(self, n: fmpq_mpoly, d: fmpq_mpoly | None = None) -> Quo:
        """n/d reduced: common factors cancelled, the denominator monic (1 when constant)."""
        d = self.one if d is None else d
        if not d.is_constant():
            self.charge(n, d)
            g = n.gcd(d)
            n, d = (n, d) if g.is_one() else (n / g, d / g)
        c = d.leading_coefficient()
        return n * (1 / c), d * (1 / c)

    def num(self, v: Value) -> Quo:
        return self.q(self.const(v))

    def sum(self, terms: Iterable[Quo]) -> Quo:
        return functools.reduce(self.add, terms, self.num(fmpq(0)))

    def charge(self, p: fmpq_mpoly, q: fmpq_mpoly) -> None:
        """Charge the cost of p·q (len(p)·len(q) products); Undecidable when it may exceed MAX_TERMS terms."""
        if len(p) * len(q) > MAX_TERMS:
            raise Undecidable(f"a polynomial product that may have more than {MAX_TERMS} terms")
        nb.charge(len(p) * len(q) * (self.words + (self.bits(p) + self.bits(q)) // 64))

    @staticmethod
    def bits(p: fmpq_mpoly) -> int:
        """The largest height in bits of a coefficient of p."""
        return max((c.height_bits() for c in p.coeffs()), default=0)

    def times(self, p: fmpq_mpoly, q: fmpq_mpoly) -> fmpq_mpoly:
        """p·q, charged first."""
        self.charge(p, q)
        return p * q

    def add(self, a: Quo, b: Quo) -> Quo:
        if a[1] == b[1]:
            nb.charge((len(a[0]) + len(b[0])) * self.words)
            return self.q(a[0] + b[0], a[1])
        return self.q(self.times(a[0], b[1]) + self.times(b[0], a[1]), self.times(a[1], b[1]))

    def mul(self, a: Quo, b: Quo) -> Quo:
        return self.q(self.times(a[0], b[0]), self.times(a[1], b[1]))

    def neg(self, a: Quo) -> Quo:
        return -a[0], a[1]

    def div(self, a: Quo, b: Quo) -> Quo:
        if self.nf(b[0]).is_zero():
            raise DomainError("division by an expression that is identically 0")
        if not b[0].is_constant():
            self.dens.append(b[0])
        return self.q(self.times(a[0], b[1]), self.times(a[1], b[0]))

    def convert(self, node: Expr) -> Quo:
        """The quotient of an expression in states and parameters (Undecidable outside the algebra)."""
        if isinstance(node, Num):
            return self.num(fmpq(node.value))
        if isinstance(node, Name):
            if node.id in self.states:
                return self.q(self.x(self.states.index(node.id)))
            if node.id != "pi" and node.id not in self.params:
                raise FormatError(f"unknown name '{node.id}'")
            return self.num(self.params[node.id] if node.id != "pi" else PiMultiple(fmpq(1)))
        if isinstance(node, Neg):
            return self.neg(self.convert(node.operand))
        if isinstance(node, Sum):
            terms = [(op, self.convert(t)) for op, t in node.terms]
            return self.sum(t if op == "+" else self.neg(t) for op, t in terms)
        if isinstance(node, Prod):
            acc = self.convert(node.factors[0][1])
            for op, f in node.factors[1:]:
                acc = self.mul(acc, self.convert(f)) if op == "*" else self.div(acc, self.convert(f))
            return acc
        if isinstance(node, Pow):
            e = evaluate(node.exponent, self.params) if not names(node.exponent) & set(self.states) else None
            if not isinstance(e, fmpq) or e.q != 1 or abs(int(e.p)) > MAX_DEGREE:
                raise Undecidable("a power whose exponent is not a (small) integer constant")
            b, k = self.convert(node.base), abs(int(e.p))
            if max(b[0].total_degree(), b[1].total_degree()) * k > MAX_DEGREE:
                raise Undecidable(f"a power of degree above {MAX_DEGREE}")
            power = self.q(self.power(b[0], k), self.power(b[1], k))
            return power if e >= 0 else self.div(self.q(self.one), power)
        assert isinstance(node, Call)
        if not names(node.arg) & set(self.states):
            v = evaluate(node, self.params)
            if isinstance(v, fmpq | PiMultiple) or node.func not in ("sin", "cos"):
                return self.num(v)
        if node.func not in ("sin", "cos"):
            raise Undecidable(f"{node.func} of an expression in the states is outside the exact algebra")
        arg = self.convert(node.arg)
        if arg[0].is_constant() and arg[1].is_constant():  # sin(z − z) once a state is substituted
            c = fmpq(0) if arg[0].is_zero() else arg[0].leading_coefficient()  # the denominator is 1
            v = nb.apply(node.func, c)
            if isinstance(v, fmpq):
                return self.num(v)
        i = self.keys.setdefault((str(arg[0]), str(arg[1])), len(self.keys))
        if i >= self.k:
            raise Undecidable("an expression outside those the algebra was built for")
        if i == len(self.args):
            self.args.append(arg)
        return self.q(self.gens[2 * i + (node.func == "sin")])

    def power(self, p: fmpq_mpoly, k: int) -> fmpq_mpoly:
        """p^k by repeated squaring, every product charged."""
        out, square = self.one, p
        while True:
            if k & 1:
                out = self.times(out, square)
            k >>= 1
            if not k:
                return out
            square = self.times(square, square)

    def nf(self, p: fmpq_mpoly) -> fmpq_mpoly:
        """The normal form of ``p`` modulo cosᵢ² + sinᵢ² − 1 for every atom."""
        nb.charge(len(p) * self.words * (1 + len(self.args)))
        for i in range(len(self.args)):
            p = divmod(p, self.gens[2 * i] ** 2 + self.gens[2 * i + 1] ** 2 - 1)[1]
        return p

    def _dpoly(self, p: fmpq_mpoly, j: int) -> Quo:
        nb.charge(len(p) * self.words * (1 + 2 * len(self.args)))
        out = self.q(p.derivative(2 * self.k + j))
        for i in range(len(self.args)):  # d cos a = −sin a·a′, d sin a = cos a·a′
            inner = p.derivative(2 * i + 1) * self.gens[2 * i] - p.derivative(2 * i) * self.gens[2 * i + 1]
            if not inner.is_zero():
                if (i, j) not in self._dargs:
                    self._dargs[i, j] = self.derivative(self.args[i], j)
                out = self.add(out, self.mul(self.q(inner), self._dargs[i, j]))
        return out

    def derivative(self, a: Quo, j: int) -> Quo:
        """∂a/∂x_j by the chain rule."""
        dn, dd = self._dpoly(a[0], j), self._dpoly(a[1], j)
        num = self.add(self.mul(dn, self.q(a[1])), self.neg(self.mul(self.q(a[0]), dd)))
        return self.q(num[0], self.times(num[1], self.times(a[1], a[1])))

    def lie(self, v: Quo, f: Sequence[Quo]) -> Quo:
        """∇v·f."""
        return self.sum(self.mul(self.derivative(v, j), fj) for j, fj in enumerate(f))

    def gram(self, basis: Sequence[Sequence[int]], gram: fmpq_mat) -> fmpq_mpoly:
        """zᵀQz for the monomials z of ``basis`` (exponents over the states)."""
        nb.charge(nb.STEP * len(basis) ** 2)
        terms: dict[tuple[int, ...], fmpq] = {}
        pad = (0,) * (2 * self.k)
        for (i, a), (j, b) in itertools.product(enumerate(basis), repeat=2):
            m = pad + tuple(x + y for x, y in zip(a, b, strict=True)) + (0,)
            terms[m] = terms.get(m, fmpq(0)) + gram[i, j]
        return self.ctx.from_dict({m: c for m, c in terms.items() if c != 0})

    def value(self, p: fmpq_mpoly, point: Sequence[Value]) -> Value:
        """p at ``point`` (one value per generator) in the number domain."""
        used = [g for g, d in enumerate(p.degrees()) if d > 0]
        nb.charge(nb.STEP * len(p) * (1 + len(used)))
        acc: Value = fmpq(0)
        for exps, c in p.terms():
            t: Value = c
            for g in used:
                t = nb.mul(t, nb.power(point[g], fmpq(exps[g]))) if exps[g] else t
            acc = nb.add(acc, t)
        return acc

    def point(self, xs: Sequence[Value]) -> list[Value]:
        """Every generator's value at the state ``xs``: the atoms computed in order."""
        vals: list[Value] = [fmpq(0)] * (2 * self.k) + list(xs) + [PiMultiple(fmpq(1))]
        for i, (n, d) in enumerate(self.args):
            a = nb.div(self.value(n, vals), self.value(d, vals))
            vals[2 * i], vals[2 * i + 1] = nb.apply("cos", a), nb.apply("sin", a)
        return vals

    def uses(self, p: fmpq_mpoly, gens: slice) -> bool:
        """Whether ``p`` has a positive degree in one of the generators ``gens``."""
        return any(d > 0 for d in p.degrees()[gens])

    def zero(self, a: Quo) -> bool | None:
        """Whether a ≡ 0: True when its numerator's normal form is 0; False when that normal form has no
        atom (a non-zero polynomial in the states and π) or is provably non-zero at a witness point; else
        None (atoms may be related beyond sin² + cos² = 1, e.g. sin(2x) and sin(x))."""
        r = self.nf(a[0])
        if r.is_zero():
            return True
        if not self.uses(r, slice(0, 2 * self.k)):
            return False
        with nb.working_precision():
            for t in WITNESSES:
                try:
                    vals = self.point([t + fmpq(j, 7) for j in range(len(self.states))])
                    if all(nb.is_zero(self.value(p, vals)) is False for p in (r, a[1])):
                        return False
                except (DomainError, Undecidable):
                    continue
        return None

    def defined(self, dens: Iterable[fmpq_mpoly]) -> None:
        """Raise Undecidable unless each denominator depends on the states only through atoms and its
        enclosure with every atom in [−1, 1] excludes 0 (so it vanishes nowhere)."""
        box = [arb(0, 1)] * (2 * self.k) + [fmpq(0)] * len(self.states) + [PiMultiple(fmpq(1))]
        with nb.working_precision():
            for d in dens:
                if self.uses(d, slice(2 * self.k, -1)) or nb.is_zero(self.value(d, box)) is not False:
                    raise Undecidable(f"the denominator {self.show(d)} may vanish (only denominators in "
                                      "sin/cos atoms whose enclosure on [−1, 1] excludes 0 are accepted)")

    def show(self, p: fmpq_mpoly, limit: int = 6) -> str:
        """p in the state names (atoms shown as cos#i, sin#i), at most ``limit`` terms."""
        names = [f"{t}#{i}" for i in range(self.k) for t in ("cos", "sin")] + list(self.states) + ["pi"]
        terms = [str(c) + "".join(f"*{v}^{e}" if e > 1 else f"*{v}"
                                  for v, e in zip(names, m, strict=True) if e) for m, c in p.terms()]
        return " + ".join(terms[:limit]) + (" + …" if len(terms) > limit else "") if terms else "0"


def det(alg: Algebra, m: Sequence[Sequence[Quo]]) -> Quo:
    """The determinant of a square matrix of quotients, by cofactors (matrices up to 6×6)."""
    if len(m) == 1:
        return m[0][0]
    terms = []
    for c in range(len(m)):
        rest = [[*row[:c], *row[c + 1:]] for row in m[1:]]
        term = alg.mul(m[0][c], det(alg, rest))
        terms.append(term if c % 2 == 0 else alg.neg(term))
    return alg.sum(terms)


def minors(a: Sequence[Sequence[Quo]], size: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """The (rows, columns) of every ``size``×``size`` minor of ``a``."""
    return [(rows, cols) for rows in itertools.combinations(range(len(a)), size)
            for cols in itertools.combinations(range(len(a[0])), size)]


def submatrix(a: Sequence[Sequence[Quo]], rows: Sequence[int], cols: Sequence[int]) -> list[list[Quo]]:
    """``a`` restricted to ``rows`` × ``cols``."""
    return [[a[i][j] for j in cols] for i in rows]
