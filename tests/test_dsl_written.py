"""The canonical system is what the file wrote: sympy's automatic rewrites never reach the kernel.

Each rewrite in the table changes where the right-hand side is defined (``x^2/x`` is undefined at
0, sympy makes it ``x``). The canonical dynamics must keep the written form, and no certificate
whose claim is false for the written system may verify. Expected texts are derived by hand from
the printing rules in certify/dsl/written.py.
"""

from __future__ import annotations

import pytest
import sympy
from helpers import SYSTEMS

from certify.dsl import load, parse
from certify.errors import InputError
from certify.kernel.expr import parse_expression
from certify.pipeline import check
from certify.results import VERIFIED

GLOBAL, LOCAL = "certificate sos_lyapunov", "certificate lyapunov_lmi at origin"
x = sympy.Symbol("x", real=True)

# (der lines, text the canonical dynamics of x keep, the certificates whose claims are false for the
# written system: a global one where it is undefined somewhere, a local one where undefined at or
# near the origin)
REWRITES = [
    ("der x = -x*sqrt(x - 1)^2/(x - 1)", ["sqrt(x - 1)^2", "/(x - 1)"], [GLOBAL, LOCAL]),  # x ≥ 1 only
    ("der x = -x^2/x", ["x^2/x"], [GLOBAL, LOCAL]),                                      # x ≠ 0
    ("der x = -exp(log(x))", ["exp(log(x))"], [GLOBAL, LOCAL]),                           # x > 0
    ("der x = -x + 0*log(x)", ["0*log(x)"], [GLOBAL, LOCAL]),                             # x > 0
    ("der x = -x*abs(y)/abs(y)\nder y = -y", ["/abs(y)"], [GLOBAL, LOCAL]),              # y ≠ 0
    ("der x = -x*(x - 1)/(x - 1)", ["/(x - 1)"], [GLOBAL]),  # x ≠ 1: local at 0 is true
    ("der x = -sqrt(x)^2", ["sqrt(x)^2"], [GLOBAL, LOCAL]),                               # x ≥ 0
    ("der x = -sqrt(x^2)", ["sqrt(x^2)"], [GLOBAL, LOCAL]),  # -|x|: x(t) runs off for x(0) < 0
    ("der x = -x + log(x) - log(x)", ["log(x) - log(x)"], [GLOBAL, LOCAL]),               # x > 0
    ("der x = -x*tan(x)/tan(x)", ["/tan(x)"], [GLOBAL, LOCAL]),                           # tan(x) ≠ 0
    ("der x = -x^3/x^2", ["x^3/x^2"], [GLOBAL, LOCAL]),                                   # x ≠ 0
    ("let k = x/x\nder x = -k*x", ["x/x"], [GLOBAL, LOCAL]),                              # a let, inlined
    ("der [x, y] = [[-1, 0], [0, -1]]*[x, y] + zeros(2, 2)*[log(x), y]", ["0*log(x)"],
     [GLOBAL, LOCAL]),                                                                    # matrix, x > 0
    ("der [x, y] = inverse([[x, 0], [0, 1]])*[-x^2, -y]", ["1/x"], [GLOBAL, LOCAL]),     # x ≠ 0
]


def _system(der: str, certificates: list[str]):
    states = ["x", "y"] if "y" in der else ["x"]
    if "der y" not in der and "der [" not in der and "y" in states:
        der += "\nder y = -y"
    text = (f"system rewrite\nstate {', '.join(states)}\n{der}\n"
            f"equilibrium origin: {', '.join(f'{s} = 0' for s in states)}\n" + "\n".join(certificates) + "\n")
    return parse(text, "rewrite.sys")


@pytest.mark.parametrize(("der", "kept", "false_claims"), REWRITES, ids=[r[0] for r in REWRITES])
def test_domain_changing_rewrites_stay_in_the_canonical_system_and_do_not_verify(der, kept, false_claims):
    system = _system(der, false_claims)
    written = system.canonical()["dynamics"][0][1]
    for text in kept:
        assert text in written, (written, text)
    sympy_made = -sympy.Abs(x) if "sqrt(x^2)" in der else -x   # what generators see
    assert sympy.simplify(system.dynamics[0] - sympy_made) == 0
    result = check(system, samples=0)
    assert len(result.certificates) == len(false_claims)
    for certificate in result.certificates:
        assert certificate.verdict != VERIFIED, (der, certificate.id, certificate.obligations)


@pytest.mark.parametrize(("rhs", "text"), [
    ("a - (b - c)", "a - (b - c)"),                     # parentheses kept where they matter
    ("a/(b*c) + a*(b/c)", "a/(b*c) + a*(b/c)"),
    ("2^3^2 + (x^2)^3 + x^-1 + (-x)^2 - -x^2", "2^3^2 + (x^2)^3 + x^-1 + (-x)^2 + x^2"),
    ("0.5*x + x*0.25", "1/2*x + x*(1/4)"),              # decimals are exact rationals
    ("0*x - x + 1*y*1 - 0", "-x + y"),                  # neutral elements of total factors only
    ("[[0, 1]]*[log(x), -x]", "0*log(x) - x"),          # 0*log(x) is not 0: undefined for x ≤ 0
    ("det([[x, y], [1, 2]])", "x*2 - y"),               # cofactor expansion along the first row
    ("-inverse([[x, 0], [0, 1]])[0, 0]*x^2", "-(1/x)*x^2"),
    ("inverse([[2, 0], [0, 4]])[1, 1]*y", "1/4*y"),     # constant matrices: the exact value
    ("jacobian([x*y, sin(x)*y], [x, y])[1, 0]", "cos(x)*y"),
    ("-jacobian(log(x), [x])[0, 0]*x^2", "-(1/x + 0*log(x))*x^2"),  # d log keeps x > 0
    ("transpose([x, y])*[[1, 2], [3, 4]]*[x, y]", "(x + y*3)*x + (x*2 + y*4)*y"),
])
def test_written_forms(rhs, text):
    system = parse(f"system t\nparameter a = 2\nparameter b = 3\nparameter c = 5\nstate x, y\n"
                   f"der x = {rhs}\nder y = 0\n", "t.sys")
    assert system.canonical()["dynamics"][0][1] == text
    again = parse(f"system t\nparameter a = 2\nparameter b = 3\nparameter c = 5\nstate x, y\n"
                  f"der x = {text}\nder y = 0\n", "t.sys")
    assert sympy.simplify(again.dynamics[0] - system.dynamics[0]) == 0  # same function


def test_every_shipped_canonical_expression_is_read_by_the_kernel_as_the_same_function():
    for path in sorted(SYSTEMS.glob("*.sys")):
        system = load(path)
        canonical = system.canonical()
        strings = [e for _, e in canonical["parameters"] + canonical["dynamics"] + canonical["outputs"]
                   + canonical["feedback"]]
        strings += [v for eq in canonical["equilibria"] for _, v in eq["state"] + eq["input"]]
        strings += [b for r in canonical["regions"] for _, *bounds in r["bounds"] for b in bounds]
        for text in strings:
            parse_expression(text)
        header = "system r\n" + "".join(f"parameter {p} = {e}\n" for p, e in canonical["parameters"])
        header += f"state {', '.join(canonical['states'])}\n" if canonical["states"] else ""
        header += f"variable {', '.join(canonical['variables'])}\n" if "variables" in canonical else ""
        header += f"input {', '.join(canonical['inputs'])}\n" if canonical["inputs"] else ""
        again = parse(header + "".join(f"der {s} = {e}\n" for s, e in canonical["dynamics"]), "r.sys")
        for old, new in zip(system.dynamics, again.dynamics, strict=True):
            assert sympy.simplify(old - new) == 0, path.name


def test_lets_that_double_at_each_step_are_refused_written_out():
    chain = "".join(f"let a{k + 1} = a{k}*a{k}\n" for k in range(1, 20))
    text = f"system t\nstate x\nlet a1 = x + 1\n{chain}der x = -a20\n"
    with pytest.raises(InputError) as info:
        parse(text, "big.sys")
    exc = info.value  # line 23: system, state, 20 lets, der
    assert (exc.line, exc.column) == (23, 9) and "too large once written out" in exc.message


def test_det_of_a_large_state_dependent_matrix_is_refused():
    with pytest.raises(InputError) as info:
        parse("system t\nstate x\nder x = -x*det(diag(x, x, x, x, x, x, x))\n", "big.sys")
    assert info.value.line == 3 and "up to 6x6, not 7x7" in info.value.message


def test_a_rewrite_that_keeps_the_origin_in_the_domain_still_gives_the_true_local_claim():
    # -x*(x - 1)/(x - 1) is -x wherever x ≠ 1, so the origin is locally exponentially stable; it is
    # not linear as written, so the certificate is about the linearization at origin, not global.
    system = _system("der x = -x*(x - 1)/(x - 1)", [LOCAL])
    assert not system.is_linear()
    [certificate] = check(system, samples=0).certificates
    assert certificate.verdict == VERIFIED and certificate.id == "lyapunov_lmi@origin"
