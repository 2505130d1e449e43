"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated``; :data:`GENERATORS` maps a certificate
kind, as written after ``certificate`` in a system file, to its generator.
"""

from __future__ import annotations

from collections.abc import Callable

from certify.dsl import CertificateRequest, System
from certify.generators import (
    composite,
    delay,
    feedback_linearizable,
    host,
    identity,
    interval,
    kalman,
    linearizing_law,
    lmi,
    relative_degree,
    roa,
    singular,
    sliding,
    sos_lyapunov,
)
from certify.generators.base import Generated, GenerationFailed
from certify.generators.closed_loop import request_error, requested_region
from certify.kernel.kalman import singular_refusal
from certify.kernel.lyapunov import SPEC

Generator = Callable[[System, CertificateRequest], Generated]

#: The options each kind understands (``certificate KIND ... with NAME = VALUE``); see docs/dsl.md.
OPTIONS: dict[str, frozenset[str]] = {
    "kalman": frozenset(),
    "lyapunov_lmi": frozenset({"delta", "solver"}),
    "sos_lyapunov": frozenset({"degree", "epsilon", "solver"}),
    "region_of_attraction": frozenset({"V", "multiplier_degree", "epsilon", "solver"}),
    "lyapunov_identity": frozenset({"V"}),
    "lasalle": frozenset({"V", "L", "K"}),
    "interval_lyapunov": frozenset({"region", "bisections"}),
    "singular_perturbation": frozenset(),
    "delay_margin": frozenset(),
    "singular_perturbation_lyapunov": composite.OPTIONS,
    "sliding_mode": sliding.OPTIONS,
    "host": host.OPTIONS,
    "relative_degree": relative_degree.OPTIONS,
    "feedback_linearizable": feedback_linearizable.OPTIONS,
    "linearizing_law": linearizing_law.OPTIONS,
}

#: The kinds the kernel checks about ẋ = f(x, u): refused on a singularly perturbed system.
ORDINARY_KINDS = frozenset({"kalman", "delay_margin", "sliding_mode", "host", "relative_degree",
                           "feedback_linearizable", "linearizing_law", *SPEC})

#: Options a kind cannot do without.
REQUIRED: dict[str, frozenset[str]] = {"lyapunov_identity": frozenset({"V"}),
                                       "lasalle": frozenset({"V", "L", "K"}),
                                       "interval_lyapunov": frozenset({"region"}),
                                       "singular_perturbation_lyapunov": frozenset({"region"}),
                                       "sliding_mode": frozenset({"sliding", "perturbation"}),
                                       "host": frozenset({"inner", "root", "u0", "integral", "weights"})}

#: The kinds about the closed loop: every input needs a feedback law.
CLOSED_LOOP_KINDS = frozenset({*SPEC, "singular_perturbation", "singular_perturbation_lyapunov",
                               "delay_margin", "sliding_mode", "host"})

#: The kinds about ẋ = f(x, z), ε·ż = g(x, z): refused on a system without fast states.
SINGULAR_KINDS = frozenset({"singular_perturbation", "singular_perturbation_lyapunov"})

#: Options whose value is a quoted string; every other option's value is an expression.
STRING_OPTIONS = frozenset({"solver", "region", "extend"})

GENERATORS: dict[str, Generator] = {
    "kalman": kalman.generate,
    "lyapunov_lmi": lmi.generate,
    "sos_lyapunov": sos_lyapunov.generate,
    "region_of_attraction": roa.generate,
    "lyapunov_identity": identity.generate,
    "lasalle": identity.generate,
    "interval_lyapunov": interval.generate,
    "singular_perturbation": singular.generate,
    "delay_margin": delay.generate,
    "singular_perturbation_lyapunov": composite.generate,
    "sliding_mode": sliding.generate,
    "host": host.generate,
    "relative_degree": relative_degree.generate,
    "linearizing_law": linearizing_law.generate,
    "feedback_linearizable": feedback_linearizable.generate,
}


#: Per-kind checks of a request before any work (an InputError on the certificate line).
CHECK_REQUEST: dict[str, Callable[[System, CertificateRequest], None]] = {
    "kalman": kalman.check_request, "sliding_mode": sliding.check_request, "host": host.check_request,
    "feedback_linearizable": feedback_linearizable.check_request,
    "linearizing_law": linearizing_law.check_request}


def validate(system: System) -> None:
    """Reject, before anything runs, a certificate line that cannot be answered as written.

    Checks: a kind about ẋ = f(x, u) (``ORDINARY_KINDS``) is not asked of a singularly perturbed
    system, as the kernel would refuse it; every option is one its kind knows, with a value of its type
    (a quoted string or an expression, ``STRING_OPTIONS``) and the ones it needs (``REQUIRED``); a kind
    about the closed loop (``CLOSED_LOOP_KINDS``) has a feedback law for every input; the kind's own
    ``CHECK_REQUEST`` passes (``kalman`` has an input to control with and a known equilibrium, …); a kind
    that needs a region names a declared region that bounds every state.

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line, or at the ``region`` line for a region that falls short.
    """
    for request in system.certificates:
        if system.fast and request.kind in ORDINARY_KINDS:
            raise request_error(request, singular_refusal(request.kind, [z.name for z in system.fast],
                                                          str(system.perturbation)))
        if request.kind in SINGULAR_KINDS and not system.fast:
            raise request_error(request, f"{request.kind} is about ẋ = f(x, z), ε·ż = g(x, z), but "
                                         "the system has no fast state (declare 'perturbation eps' and "
                                         "'fast z')")
        known = OPTIONS.get(request.kind, frozenset())
        unknown = sorted(set(request.options) - known)
        if unknown:
            hint = f"; '{request.kind}' takes {', '.join(sorted(known))}" if known else \
                f"; '{request.kind}' takes no options"
            raise request_error(request, f"unknown option '{unknown[0]}'{hint}")
        missing = sorted(REQUIRED.get(request.kind, frozenset()) - set(request.options))
        if missing:
            raise request_error(request, f"'{request.kind}' needs the option(s) {', '.join(missing)} "
                                         f"(with {missing[0]} = ...)")
        open_inputs = [u.name for u in system.inputs if u.name not in system.feedback]
        if request.kind in CLOSED_LOOP_KINDS and open_inputs:
            raise request_error(request, f"'{request.kind}' is about the closed loop: give input(s) "
                                         f"{', '.join(open_inputs)} a law (feedback {open_inputs[0]} = ...)")
        for name, value in request.options.items():
            if (name in STRING_OPTIONS) != isinstance(value, str):
                wanted = "a quoted string" if name in STRING_OPTIONS else \
                    f"an expression, not a quoted string (write {name} = {value}, without quotes)"
                raise request_error(request, f"option {name} must be {wanted}")
        if request.kind in CHECK_REQUEST:
            CHECK_REQUEST[request.kind](system, request)
        if "region" in REQUIRED.get(request.kind, frozenset()):
            requested_region(system, request)


__all__ = ["GENERATORS", "OPTIONS", "ORDINARY_KINDS", "GenerationFailed", "Generated", "Generator",
           "validate"]
