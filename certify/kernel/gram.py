"""Sums of squares: a polynomial equal to zᵀQz over a monomial basis z with an exact Gram matrix Q ⪰ 0,
shared by every kind whose obligations are such identities (the sum-of-squares Lyapunov kinds, ``sos``).

The identity is compared coefficient by coefficient in the exact algebra and Q ⪰ 0 is an exact LDLᵀ with
the zero-pivot rule; together they make the polynomial a sum of squares, hence ≥ 0 everywhere.
"""

from __future__ import annotations

from flint import fmpq_mat, fmpq_mpoly

from certify.kernel import covers
from certify.kernel import schema as sc
from certify.kernel.algebra import MAX_DEGREE, Algebra
from certify.kernel.obligations import reject
from certify.kernel.schema import join

Gram = tuple[list[tuple[int, ...]], fmpq_mat]  # the basis (exponents over the variables) and Q


def read(x: object, path: str, n: int) -> Gram:
    """``{"basis": [[exponents], …], "gram": Q}`` over ``n`` variables, Q symmetric of the basis' size."""
    g, bp = sc.fields(x, path, ("basis", "gram")), join(path, "basis")
    basis = [tuple(m) for m in sc.grid(g["basis"], bp, None, n, lambda e, p: sc.integer(e, p, 0, MAX_DEGREE))]
    return basis, sc.symmetric(g["gram"], join(path, "gram"), len(basis))


def psd(q: fmpq_mat, key: str) -> str:
    """Raise unless Q ⪰ 0 (the rejection names ``key``); the words."""
    covers.definite(q, f"{key}.gram is not positive semidefinite", semidefinite=True)
    return "its Gram matrix is ⪰ 0 (exact LDLᵀ, zero-pivot rule)"


def sos(alg: Algebra, key: str, target: fmpq_mpoly, gram: Gram, what: str) -> str:
    """Raise unless target = zᵀQz for ``gram`` (the basis and Q of ``key``) with Q ⪰ 0; the words."""
    residual = target - alg.gram(*gram)
    if not residual.is_zero():
        raise reject(f"{key}: {what} − zᵀQz = {alg.show(residual)} ≠ 0 (compared coefficient by coefficient)")
    return f"{what} = zᵀQz exactly over {len(gram[0])} monomials and {psd(gram[1], key)}"
