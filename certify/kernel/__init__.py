"""The trusted kernel of certify: checks certificate documents exactly or with rigorous balls.

Imports only the standard library and python-flint. It never searches: it replays the hints of a
certificate, and it is the only code that constructs a ``verified`` verdict.
"""

from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters, jacobian_at
from certify.kernel.expr import parse_expression
from certify.kernel.kalman import linearize
from certify.kernel.lyapunov import closed_loop, lie_derivative
from certify.kernel.numbers import PiMultiple, Value, certificate_number, enclosure_to_interval, is_zero
from certify.kernel.schema import canonical_json, read_system, system_hash
from certify.kernel.verdict import CertificateVerdict, DocumentVerdict, ObligationVerdict
from certify.kernel.verify import verify_document, verify_file

__all__ = ["CertificateVerdict", "DocumentVerdict", "DomainError", "FormatError", "ObligationVerdict",
           "PiMultiple", "Undecidable", "Value", "canonical_json", "certificate_number", "closed_loop",
           "enclosure_to_interval", "evaluate", "evaluate_parameters", "is_zero", "jacobian_at",
           "lie_derivative", "linearize", "parse_expression", "read_system", "system_hash", "verify_document",
           "verify_file"]
