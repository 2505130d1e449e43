"""What every certificate kind shares: obligation outcomes, the schema of a certificate, the run loop."""

from __future__ import annotations

import re
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial, wraps
from typing import Any, Concatenate, ParamSpec, Protocol, TypeVar

from flint import fmpq

from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.numbers import PiMultiple, Value, contained_in, is_zero, show, sub
from certify.kernel.schema import Number, System, array, describe, fields, join, string
from certify.kernel.statements import DISCRETE_TIME, THEOREMS
from certify.kernel.verdict import VERIFIED, CertificateVerdict, ObligationVerdict, certificate, obligation

_LABEL = re.compile(r"[A-Za-z0-9_]{1,64}")  # a request's name: 'wide', or '2' for a second unnamed one
Check = Callable[[], tuple[str, str]]  # an obligation: returns (method, detail) or raises


class Outcome(Exception):
    """An obligation that is not verified: its verdict, detail and method."""

    def __init__(self, verdict: str, detail: str, method: str) -> None:
        super().__init__(detail)
        self.verdict, self.detail, self.method = verdict, detail, method


def reject(detail: str, method: str = "exact") -> Outcome:
    return Outcome("rejected", detail, method)


def undecided(detail: str, method: str = "rigorous") -> Outcome:
    return Outcome("inconclusive", detail, method)


def run(name: str, check: Check) -> ObligationVerdict:
    """The verdict of one obligation; its detail starts with its name (claims details name the claim)."""
    try:
        method, detail = check()
        return obligation(name, method, VERIFIED, detail)
    except Outcome as o:
        return obligation(name, o.method, o.verdict, o.detail if name == "claims" else f"{name}: {o.detail}")
    except (FormatError, DomainError) as e:
        return obligation(name, "exact", "rejected", f"{name}: {e}")
    except Undecidable as e:
        return obligation(name, "rigorous", "inconclusive", f"{name}: cannot decide: {e}")


def method_of(values: Sequence[Value]) -> str:
    return "exact" if all(isinstance(v, fmpq) for v in values) else "rigorous"


def vanish(labels: Sequence[str], values: Sequence[Value], where: str) -> str:
    """Raise unless every value is 0; the method used."""
    for label, v in zip(labels, values, strict=True):
        z = is_zero(v)
        if z is None:
            raise undecided(f"cannot decide whether {label} = {show(v)} is 0 at {where}")
        if not z:
            raise reject(f"{label} = {show(v)} ≠ 0 at {where}")
    return method_of(values)


def compare(label: str, mine: Sequence[Sequence[Value]], theirs: Sequence[Sequence[Number]]) -> str:
    """Raise unless the certificate's matrix matches the kernel's (exact entries equal, intervals contain
    the kernel's enclosure); the method used."""
    method, undecidable = method_of([v for row in mine for v in row]), None
    for i, row in enumerate(mine):
        for j, v in enumerate(row):
            c, at = theirs[i][j], f"{label}[{i}][{j}] = {show(v)}"
            if isinstance(c, tuple):
                ok, claim = contained_in(v, *c), f"lies in [{c[0]}, {c[1]}]"
            else:
                ok, claim = False if isinstance(v, PiMultiple) else is_zero(sub(v, c)), f"equals {c}"
            if ok is False:
                raise reject(f"{at} by the kernel, but the certificate says it {claim}", method)
            undecidable = undecidable or (f"cannot decide whether {at} {claim}" if ok is None else None)
    if undecidable is not None:
        raise undecided(undecidable)
    return method


class Cached(Protocol):
    cache: dict[Any, Any]


_C = TypeVar("_C", bound=Cached)
_P = ParamSpec("_P")
_T = TypeVar("_T")


def once(method: Callable[Concatenate[_C, _P], _T]) -> Callable[Concatenate[_C, _P], _T]:
    """``method(instance, *args)`` computed once per instance and arguments and kept in ``instance.cache``
    (under the method's name, with the arguments if any): what several obligations use. A failure is not
    kept: the next call raises again."""
    @wraps(method)
    def cached(instance: _C, /, *args: _P.args, **kwargs: _P.kwargs) -> _T:
        key = (method.__name__, *args) if args else method.__name__
        if key not in instance.cache:
            instance.cache[key] = method(instance, *args, **kwargs)
        out: _T = instance.cache[key]
        return out
    return cached


def certificate_id(kind: str, equilibrium: str | None, name: str | None) -> str:
    """The id a certificate must carry: ``KIND[@EQUILIBRIUM][:NAME]`` (docs/formats.md)."""
    return kind + (f"@{equilibrium}" if equilibrium is not None else "") + (f":{name}" if name else "")


def read(cert: Mapping[str, object], path: str, instantiation: Collection[str],
         claims: Collection[str]) -> tuple[dict[str, object], dict[str, object], str]:
    """The instantiation and claims (with exactly the given keys) and the theorem name, which must be one
    of ``statements.THEOREMS[kind]`` exactly; the id must be the one derived from the kind, the
    instantiation's equilibrium and the certificate's name."""
    d = fields(cert, path, ("id", "kind", "name", "theorem", "instantiation", "claims", "obligations"))
    kind, tp = str(d["kind"]), join(path, "theorem")
    th = fields(d["theorem"], tp, ("name", "citation"))
    string(th["citation"], join(tp, "citation"))
    theorem = string(th["name"], join(tp, "name"))
    if theorem not in THEOREMS[kind]:
        raise FormatError(f"{tp}.name: a {kind} certificate instantiates exactly "
                          + " or ".join(f"'{t}'" for t in THEOREMS[kind]))
    inst = fields(d["instantiation"], join(path, "instantiation"), instantiation)
    eq = inst.get("equilibrium")
    eq = None if eq is None else string(eq, join(path, "instantiation.equilibrium"))
    name = None if d["name"] is None else string(d["name"], join(path, "name"))
    if name is not None and not _LABEL.fullmatch(name):
        raise FormatError(f"{join(path, 'name')}: expected null or 1 to 64 letters, digits and '_', found "
                          f"{describe(name)}")
    expected = certificate_id(kind, eq, name)
    if d["id"] != expected:
        raise FormatError(f"{join(path, 'id')}: the id of this certificate is '{expected}' (from its kind, "
                          f"equilibrium and name), not {describe(d['id'])}")
    return inst, fields(d["claims"], join(path, "claims"), claims), theorem


def sequence(x: object, path: str, order: Sequence[str], required: int,
             hints: Mapping[str, Collection[str]]) -> list[tuple[str, dict[str, object], str]]:
    """The obligations' ``(name, hint, hint path)``: the first ``required`` names of ``order``, then
    optionally more of them, in this order; ``hints`` gives the keys of each hint (none when absent)."""
    todo = []
    for i, o in enumerate(array(x, path, len(order))):
        oi = join(path, i)
        f = fields(o, oi, ("name", "method", "hint"))
        name, method = string(f["name"], join(oi, "name")), f["method"]
        if name not in order or method not in ("exact", "rigorous"):
            raise FormatError(f"{oi}: unknown obligation '{name}' or method {describe(method)}")
        todo.append((name, fields(f["hint"], join(oi, "hint"), hints.get(name, ())), join(oi, "hint")))
    present = [t[0] for t in todo]
    indices = [order.index(x) for x in present]
    if present[:required] != list(order[:required]) or indices != sorted(set(indices)):
        optional = f", then optionally {list(order[required:])}" if required < len(order) else ""
        raise FormatError(f"{path}: expected {list(order[:required])}{optional}, in this order; "
                          f"found {present}")
    return todo


Spec = tuple[Collection[str], Sequence[str], Sequence[str]]
DIFFERS = "claims.{key}: claimed {claimed}, but the instantiation gives {mine}"


@dataclass(frozen=True)
class Claims:
    """How a kind's claims follow from its instance: ``values(instance)[key]`` is what the instance gives,
    and the claim read by ``readers[key]`` (in this order) must equal it; ``messages[key]`` replaces
    :data:`DIFFERS` (fields ``key``, ``claimed``, ``mine`` = ``show`` of the instance's value, ``raw``,
    ``shown`` = the raw claim described); ``words`` is the detail when every claim matches."""

    values: Callable[[Any], Mapping[str, object]]
    readers: Mapping[str, Callable[[object, str], object]]
    words: str
    messages: Mapping[str, str] = field(default_factory=dict)
    show: Callable[[object], str] = str


def claims_match(table: Claims, instance: Any, claims: Mapping[str, object], path: str) -> tuple[str, str]:
    """Raise unless every claim of ``table`` equals what the instance gives; the method and words."""
    mine = table.values(instance)
    for key, read in table.readers.items():
        raw = claims[key]
        claimed = read(raw, join(path, key))
        if claimed != mine[key]:
            message = table.messages.get(key, DIFFERS)
            raise reject(message.format(key=key, claimed=claimed, mine=table.show(mine[key]), raw=raw,
                                        shown=describe(raw)))
    return "exact", table.words


@dataclass(frozen=True)
class Kind:
    """One kind the kernel checks, a row of ``verify.KINDS`` (docs/kinds.md). ``spec`` is (instantiation
    keys, claim keys, obligations in order), or its selector ``spec(cert, system, path)`` (a theorem or a law
    may have its own shape; a FormatError there is a schema rejection); ``read(cert, system, path)`` reads
    the instance (``read(cert, system, path, theorem, claims)`` with ``theorem``); ``checks[name](instance)``
    (``(instance, hint, hint path)`` when the kind has ``hints``), the claims (a :class:`Claims` table, or a
    check ``(instance, claims, path)``) and ``statement(instance)`` do the rest. The first ``required``
    obligations (all when ``None``) must be there, in order; the others may follow; with ``present``, the
    instance's ``present`` is set to the names of those listed. Only a kind with ``variables`` reads a system
    without states (docs/dsl.md, ``variable``); only the kinds in ``discrete`` read a discrete-time system,
    and then only with a discrete-time theorem (``statements.DISCRETE_TIME``), a continuous-time system only
    with a continuous-time one."""

    spec: Spec | Callable[[Mapping[str, object], System, str], Spec]
    read: Callable[..., Any]
    checks: Mapping[str, Callable[..., tuple[str, str]]]
    claims: Claims | Callable[[Any, dict[str, object], str], tuple[str, str]]
    statement: Callable[[Any], tuple[str, str]]
    hints: Mapping[str, Collection[str]] | None = None
    required: int | None = None
    present: bool = False
    theorem: bool = False
    variables: bool = False  # about the system's variables (a polynomial), not its dynamics
    discrete: Collection[str] = ()  # the kinds of this row that read a discrete-time system x⁺ = f(x, u)

    def check(self, cert: Mapping[str, object], system: System, path: str) -> CertificateVerdict:
        """Run one certificate of this kind found at JSON ``path``: one verdict per obligation listed (named
        as in docs/formats.md), then ``claims``, and the conclusion and statement (empty when what they need
        cannot be read); a certificate that does not follow the format gets a single rejected ``schema``
        verdict (inconclusive when the work budget is spent reading it)."""
        raw, theorem = cert.get("claims"), cert.get("theorem")
        claims = dict(raw) if isinstance(raw, dict) else {}
        name = theorem.get("name") if isinstance(theorem, dict) else None
        name = name if isinstance(name, str) else ""
        cid, kind = str(cert["id"]), str(cert["kind"])
        try:
            if not system.states and not self.variables:
                raise FormatError(f"{kind} is about the dynamics, but the system has no states (only "
                                  "variables)")
            if system.discrete and kind not in self.discrete:
                raise FormatError(f"{kind} is about continuous time (ẋ = f), but the system is discrete-time "
                                  "(x⁺ = f(x, u))")
            if name in THEOREMS.get(kind, {}) and (name in DISCRETE_TIME) != system.discrete:
                domains = ("continuous", "discrete") if system.discrete else ("discrete", "continuous")
                raise FormatError(f"{join(path, 'theorem.name')}: '{name}' is a {domains[0]}-time theorem, "
                                  f"but the system is {domains[1]}-time")
            keys, claim_keys, order = self.spec(cert, system, path) if callable(self.spec) else self.spec
            _, read_claims, theorem_name = read(cert, path, keys, claim_keys)
            st = self.read(cert, system, path, *((theorem_name, read_claims) if self.theorem else ()))
            todo = sequence(cert["obligations"], join(path, "obligations"), order,
                            len(order) if self.required is None else self.required, self.hints or {})
        except (FormatError, Undecidable) as e:
            verdict = "rejected" if isinstance(e, FormatError) else "inconclusive"
            return certificate(cid, kind, name, ("", ""), claims,
                               [obligation("schema", "exact", verdict, f"schema: {e}")])
        if self.present:
            st.present = [t[0] for t in todo]
        verdicts = [run(o, partial(self.checks[o], st, hint, hp) if self.hints is not None else
                        partial(self.checks[o], st)) for o, hint, hp in todo]
        cp, table = join(path, "claims"), self.claims
        verdicts.append(run("claims", partial(claims_match, table, st, read_claims, cp)
                            if isinstance(table, Claims) else partial(table, st, read_claims, cp)))
        try:
            words = self.statement(st)
        except (FormatError, DomainError, Undecidable, Outcome):
            words = ("", "")
        return certificate(cid, kind, name, words, claims, verdicts)
