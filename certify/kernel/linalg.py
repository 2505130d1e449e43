"""Exact rational (``fmpq_mat``) and rigorous ball (``arb_mat``) matrices for the kernel's obligations."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from flint import arb_mat, fmpq, fmpq_mat

from certify.kernel import numbers as nb
from certify.kernel.errors import Undecidable
from certify.kernel.numbers import Value, to_arb

Matrix = fmpq_mat | arb_mat


def _new(exact: bool, nrows: int, ncols: int, entries: Sequence[Any]) -> Matrix:
    return fmpq_mat(nrows, ncols, entries) if exact else arb_mat(nrows, ncols, entries)


def _words(m: Matrix) -> int:
    """Machine words of m's largest entry (a ball at 128 bits counts as 8)."""
    return 8 if isinstance(m, arb_mat) else 1 + max((x.height_bits() for x in m.entries()), default=0) // 64


def charge_product(a: Matrix, b: Matrix) -> None:
    """Charge the product a·b to the work budget."""
    nb.charge(5 * a.nrows() * a.ncols() * b.ncols() * (_words(a) + _words(b)))


def charge_elimination(m: Matrix) -> None:
    """Charge a Gaussian elimination of m (det, rank, inverse): n³ operations on entries that grow to n
    times their size when exact."""
    n = max(m.nrows(), m.ncols())
    nb.charge(5 * n**3 * _words(m) * (1 if isinstance(m, arb_mat) else n))


def matrices(*blocks: Sequence[Sequence[Value]]) -> list[Matrix]:
    """Row lists as ``fmpq_mat`` if all entries of all blocks are rational, else as ``arb_mat``."""
    exact = all(isinstance(x, fmpq) for rows in blocks for row in rows for x in row)
    out: list[Matrix] = []
    for rows in blocks:
        flat = [x if exact else to_arb(x) for row in rows for x in row]
        out.append(_new(exact, len(rows), len(rows[0]) if rows else 0, flat))
    return out


def controllability(a: Matrix, b: Matrix, blocks: int) -> Matrix:
    """The first ``blocks`` column blocks of C = [B AB … A^{n−1}B], of the same type as ``b``."""
    n, m = b.nrows(), b.ncols()
    powers = [b]
    while len(powers) < blocks:
        charge_product(a, powers[-1])
        powers.append(a * powers[-1])
    entries = [powers[k][i, j] for i in range(n) for k in range(blocks) for j in range(m)]
    return _new(isinstance(b, fmpq_mat), n, blocks * m, entries)


def scaled_identity(n: int, k: fmpq | int = 1) -> fmpq_mat:
    """k·I, n × n."""
    return fmpq_mat(n, n, [k if i == j else 0 for i in range(n) for j in range(n)])


def chains(r: Sequence[int]) -> tuple[fmpq_mat, fmpq_mat]:
    """(A, B) of the chains of integrators of lengths r: ξ̇_{i,k} = ξ_{i,k+1}, ξ̇_{i,r_i−1} = v_i."""
    n = sum(r)
    a, b, row = fmpq_mat(n, n), fmpq_mat(n, len(r)), 0
    for i, ri in enumerate(r):
        for k in range(ri):
            if k + 1 < ri:
                a[row, row + 1] = 1
            else:
                b[row, i] = 1
            row += 1
    return a, b


def minor(m: Matrix, rows: Sequence[int], cols: Sequence[int]) -> Value:
    """det of ``m`` restricted to ``rows`` × ``cols`` (1 for the empty minor): exact or an enclosure."""
    if not rows:
        return fmpq(1)
    sub = _new(isinstance(m, fmpq_mat), len(rows), len(cols), [m[i, j] for i in rows for j in cols])
    charge_elimination(sub)
    return sub.det()


def rank(m: fmpq_mat) -> int:
    """Exact rank of a rational matrix."""
    charge_elimination(m)
    return int(m.rank())


def ldlt_failing_pivot(m: Matrix, semidefinite: bool = False) -> tuple[int, Value] | None:
    """LDLᵀ of a symmetric ``m`` (read from its lower triangle): ``None`` when every pivot is > 0 (m ≻ 0)
    or, with ``semidefinite``, = 0 with the rest of its column 0 (the zero-pivot rule: m ⪰ 0); else the
    index and value of the first pivot that fails. An ``arb_mat`` stands for every matrix in its balls: a
    pivot ball neither > 0 nor ≤ 0 raises Undecidable. ValueError if an ``fmpq_mat`` is not symmetric."""
    n, exact = m.nrows(), isinstance(m, fmpq_mat)
    if m.ncols() != n or (exact and m.transpose() != m):
        raise ValueError("LDLᵀ needs a symmetric matrix")
    a = [[m[i, j] for j in range(i + 1)] for i in range(n)]  # lower triangle
    for k in range(n):
        d = a[k][k]
        nb.charge(nb.STEP * (n - k) ** 2 * (1 + d.height_bits() // 64 if isinstance(d, fmpq) else 2))
        if semidefinite and exact and d == 0 and all(a[i][k] == 0 for i in range(k + 1, n)):
            continue
        if not d > 0:
            if exact or d <= 0:
                return k, d
            raise Undecidable(f"pivot {k} is the ball {d}, which contains 0")
        for i in range(k + 1, n):
            f = a[i][k] / d
            if exact and f == 0:
                continue
            for j in range(k + 1, i + 1):
                a[i][j] -= f * a[j][k]
    return None
