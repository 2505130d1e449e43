"""A mutation corpus over every proof in proofs/, each verified mutant re-judged by a float judge.

The random fuzz of tests/test_kernel_adversarial.py changes one value anywhere; this corpus makes, for every
certificate of every committed proof, the changes an attacker of the *system* would make (rehashed):

- ``cancelled``: one rate multiplied by (x_j − a)/(x_j − a), which the exact algebra reduces to 1, or every
  rate by 1 + 1/(x_j − a) (blocks sped up without bound), a = x_j at the certificate's point (x°, the named
  equilibrium, or the origin);
- ``inside``: the same with a = x_j ± 2^-k, a point of the certificate's set off its point, for the kinds
  whose set the judge can test in floats (global claims, {V ≤ c}, Λ): the covers and boxes must see it;
- ``moved``: the named equilibrium's state x_j moved by 1/3 (the certificate's point with it);
- ``claim``: one rational claim changed by one part in a thousand;
- ``control``: one rate multiplied by ((x_j − a)² + 1)/((x_j − a)² + 1), defined everywhere: mutants the
  judge calls true, so that its verified path is exercised too.

The judge never asks the kernel: it evaluates the mutated system in Python floats (math, on the kernel's
parse tree) at the mutant's point. A system undefined there (a ZeroDivisionError) makes the claim about that
point, or a set holding it, false; a moved equilibrium is false where some rate is not 0 at it in floats
(|f| > 1e-9); a changed claim was not checked. A verified mutant the judge calls false fails the test; the
counts are printed.
"""

from __future__ import annotations

import copy
import json
import math
import random
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum, parse_expression
from certify.kernel.schema import system_hash
from certify.kernel.verify import verify_document

Doc = dict[str, Any]
PROOFS = sorted((Path(__file__).parent.parent / "proofs").glob("*.cert.json"))
_F = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "log": math.log, "sqrt": math.sqrt,
      "abs": abs, "sign": lambda x: float((x > 0) - (x < 0))}


def value(node: Expr, env: dict[str, float]) -> float:
    """``node`` in floats; ZeroDivisionError or ValueError where it is undefined."""
    if isinstance(node, Num):
        return float(node.value)
    if isinstance(node, Name):
        return math.pi if node.id == "pi" and "pi" not in env else env[node.id]
    if isinstance(node, Neg):
        return -value(node.operand, env)
    if isinstance(node, Sum):
        return sum(value(t, env) * (1 if op == "+" else -1) for op, t in node.terms)
    if isinstance(node, Prod):
        acc = value(node.factors[0][1], env)
        for op, f in node.factors[1:]:
            acc = acc * value(f, env) if op == "*" else acc / value(f, env)
        return acc
    if isinstance(node, Pow):
        base, e = value(node.base, env), value(node.exponent, env)
        if base < 0 and not e.is_integer():
            raise ValueError("a real power of a negative number")
        return base ** e
    assert isinstance(node, Call)
    return _F[node.func](value(node.arg, env))


def point_texts(doc: Doc, cert: Doc) -> dict[str, str]:
    """The certificate's point as written: x°, else its equilibrium's state, else the origin."""
    inst, states = cert["instantiation"], doc["system"]["states"]
    if isinstance(inst.get("point"), dict) and set(inst["point"]) >= set(states):
        return {x: inst["point"][x] for x in states}
    eq = inst.get("equilibrium")
    if isinstance(eq, str):
        found = next(e for e in doc["system"]["equilibria"] if e["name"] == eq)
        given = dict(found["state"])
        return {x: given.get(x, "0") for x in states}
    return {x: "0" for x in states}


def environment(doc: Doc, at: dict[str, str], eq: str | None) -> dict[str, float]:
    env: dict[str, float] = {}
    for name, text in doc["system"]["parameters"]:
        env[name] = value(parse_expression(text), env)
    for x, text in at.items():
        env[x] = value(parse_expression(text), env)
    found = [e for e in doc["system"]["equilibria"] if e["name"] == eq]
    for u, text in (found[0]["input"] if found else []):
        env[u] = value(parse_expression(text), env)
    for u, text in doc["system"]["feedback"]:
        env[u] = value(parse_expression(text), env)
    return {**{u: 0.0 for u in doc["system"]["inputs"]}, **env}  # a free input: its rates' domain is u's too


def rates_at(doc: Doc, env: dict[str, float]) -> list[float] | None:
    """Every written rate at ``env`` in floats; None where one is undefined."""
    try:
        return [value(parse_expression(f), env) for _, f in doc["system"]["dynamics"]]
    except (ZeroDivisionError, ValueError, OverflowError):
        return None


def _rehash(doc: Doc) -> Doc:
    doc["system_hash"] = system_hash(doc["system"])
    return doc


def _factor(doc: Doc, i: int | None, factor: str) -> Doc:
    """``doc`` with rate i (every rate when None) multiplied by ``factor``, rehashed."""
    out = copy.deepcopy(doc)
    out["system"]["dynamics"] = [[x, f"({f})*({factor})" if i in (None, k) else f]
                                 for k, (x, f) in enumerate(out["system"]["dynamics"])]
    return _rehash(out)


Mutant = tuple[Doc, dict[str, str]]  # the mutated document, and the point (as written) the judge looks at


def _singular(doc: Doc, at: dict[str, str], j: str, rng: random.Random) -> Doc:
    """One rate times (x_j − a)/(x_j − a), or every rate times 1 + 1/(x_j − a), a = at[j]."""
    if rng.random() < 0.5:
        ratio = f"({j} - ({at[j]}))/({j} - ({at[j]}))"
        return _factor(doc, rng.randrange(len(doc["system"]["dynamics"])), ratio)
    return _factor(doc, None, f"1 + 1/({j} - ({at[j]}))")


def cancelled(doc: Doc, cert: Doc, rng: random.Random) -> Mutant | None:
    at = point_texts(doc, cert)
    if not at:  # no states, no rates (a polynomial question over variables)
        return None
    return _singular(doc, at, rng.choice(list(at)), rng), at


def control(doc: Doc, cert: Doc, rng: random.Random) -> Mutant | None:
    at = point_texts(doc, cert)
    if not at:
        return None
    j = rng.choice(list(at))
    square = f"({j} - ({at[j]}))^2 + 1"
    return _factor(doc, rng.randrange(len(doc["system"]["dynamics"])), f"({square})/({square})"), at


def in_set(cert: Doc, env: dict[str, float]) -> bool | None:
    """Whether the state ``env`` lies in the certificate's set, in floats with a margin of 10 %; None when the
    judge cannot tell for this kind."""
    kind, claims, inst = cert["kind"], cert["claims"], cert["instantiation"]
    if kind in ("sos_lyapunov", "lyapunov_identity", "lasalle", "host"):
        return True  # global claims
    if kind == "region_of_attraction":
        return value(parse_expression(claims["V"]), env) <= 0.9 * float(Fraction(claims["level"]))
    if kind != "sliding_mode":
        return None

    def quadratic(p: list[list[str]], y: list[float]) -> float:
        return sum(y[i] * float(Fraction(p[i][j])) * y[j] for i in range(len(y)) for j in range(len(y)))
    if any(quadratic(b["P"], [env[x] for x in b["states"]]) > 0.9 * float(Fraction(b["level"]))
           for b in inst["exogenous"] + inst["iss"]):
        return False
    s = value(parse_expression(inst["sliding"]), env)
    if inst["law"] == "first_order":
        return abs(s) <= 0.9 * float(Fraction(inst["level"]))
    g = {k: float(Fraction(v)) for k, v in inst["gains"].items()}
    w = g["beta"] * env[inst["integral"]] + value(parse_expression(inst["perturbation"]), env)
    return quadratic(inst["P_s"], [math.copysign(math.sqrt(abs(s)), s), g["mu"] * w]) <= 0.9 * float(
        Fraction(claims["k"]))


def inside(doc: Doc, cert: Doc, rng: random.Random) -> Mutant | None:
    """A cancelled or sped-up mutant whose singular surface x_j = a crosses the set off the certificate's
    point: a = x_j ± 2^-k, the largest such offset the judge finds in the set."""
    at, eq = point_texts(doc, cert), cert["instantiation"].get("equilibrium")
    if not at:
        return None
    j, side = rng.choice(list(at)), rng.choice((1, -1))
    for k in range(1, 12):
        offset = dict(at, **{j: f"({at[j]}) + ({side}/{2 ** k})"})
        found = in_set(cert, environment(doc, offset, eq if isinstance(eq, str) else None))
        if found is None:
            return None
        if found:
            return _singular(doc, offset, j, rng), offset
    return None


def moved(doc: Doc, cert: Doc, rng: random.Random) -> Mutant | None:
    eq = cert["instantiation"].get("equilibrium")
    if not isinstance(eq, str):
        return None
    out = copy.deepcopy(doc)
    found = next(e for e in out["system"]["equilibria"] if e["name"] == eq)
    k = rng.randrange(len(found["state"]))
    x, v = found["state"][k]
    found["state"][k] = [x, f"({v}) + 1/3"]
    point = out["certificates"][doc["certificates"].index(cert)]["instantiation"].get("point")
    if isinstance(point, dict) and x in point:
        point[x] = str(Fraction(point[x]) + Fraction(1, 3))
    return _rehash(out), point_texts(out, out["certificates"][doc["certificates"].index(cert)])


def changed_claim(doc: Doc, cert: Doc, rng: random.Random) -> Mutant | None:
    keys = [k for k, v in cert["claims"].items() if isinstance(v, str) and _rational(v)]
    if not keys:
        return None
    out, key = copy.deepcopy(doc), rng.choice(keys)
    c = out["certificates"][doc["certificates"].index(cert)]
    old = Fraction(c["claims"][key])
    c["claims"][key] = str(old * Fraction(1001, 1000) if old else Fraction(1, 1000))
    return out, {}


def _rational(text: str) -> bool:
    try:
        Fraction(text)
        return True
    except (ValueError, ZeroDivisionError):
        return False


def false_verify(kind: str, mutant: Doc, cert: Doc, at: dict[str, str]) -> str | None:
    """Why a verified mutant is false, judged in floats at the point ``at``; None when the judge finds nothing
    false there."""
    if kind == "claim":
        return "a claim changed by 1/1000 still verified: it was not checked"
    eq = cert["instantiation"].get("equilibrium")
    rates = rates_at(mutant, environment(mutant, at, eq if isinstance(eq, str) else None))
    if kind in ("cancelled", "inside", "control"):
        return f"the written rates are undefined at {at}, in the certificate's set" if rates is None else None
    if rates is None or max(abs(r) for r in rates) > 1e-9:
        return f"the moved point {at} is not at rest in floats (rates {rates})"
    return None


MUTATIONS = {"cancelled": cancelled, "inside": inside, "moved": moved, "claim": changed_claim,
             "control": control}


@pytest.mark.parametrize("path", PROOFS, ids=lambda p: p.name.removesuffix(".cert.json"))
def test_no_mutant_the_float_judge_calls_false_verifies(path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    original = json.loads(path.read_text())
    rng = random.Random(path.name)
    tally = {"verified": 0, "rejected": 0, "inconclusive": 0}
    controls = 0
    false = []
    for cert in original["certificates"]:
        for kind, mutate in MUTATIONS.items():
            made = mutate(original, cert, rng)
            if made is None:
                continue
            mutant, at = made
            index = original["certificates"].index(cert)
            checked = verify_document(mutant)  # a document rejected whole has no certificate verdicts
            verdict = checked.certificates[index].verdict if len(checked.certificates) > index else \
                checked.verdict
            tally[verdict] += 1
            controls += kind == "control" and verdict == "verified"
            if verdict == "verified":
                why = false_verify(kind, mutant, cert, at)
                if why is not None:
                    false.append((cert["id"], kind, why))
    with capsys.disabled():
        print(f"\nmutation corpus {path.name}: {sum(tally.values())} mutants, {tally}, "
              f"{controls} defined-everywhere controls verified, {len(false)} verified-false")
    assert not false, false
