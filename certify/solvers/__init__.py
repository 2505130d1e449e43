"""Untrusted numerical core of the generators: conic solves, SOS programs, bases, exact rounding.

Modules: :mod:`~certify.solvers.polynomials` (dict polynomials), :mod:`~certify.solvers.backends`
(Clarabel / SCS), :mod:`~certify.solvers.lmi`, :mod:`~certify.solvers.sos`,
:mod:`~certify.solvers.newton`, :mod:`~certify.solvers.rounding`. Nothing is re-exported here, so
importing the exact helpers (polynomials, rounding) does not load cvxpy. A solver status never decides
a verdict: these functions return numbers (or ``None``), and only the kernel verifies.
"""
