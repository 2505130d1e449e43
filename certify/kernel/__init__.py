"""The trusted kernel of certify: checks certificate documents exactly or with rigorous balls.

Imports only the standard library and python-flint. It never searches: it replays the hints of a
certificate, and it is the only code that constructs a ``verified`` verdict.
"""

from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters, jacobian_at
from certify.kernel.expr import parse_expression
from certify.kernel.numbers import PiMultiple, Value, is_zero
from certify.kernel.schema import canonical_json, read_system, system_hash
from certify.kernel.verdict import CertificateVerdict, DocumentVerdict, ObligationVerdict
from certify.kernel.verify import verify_document, verify_file

__all__ = ["CertificateVerdict", "DocumentVerdict", "DomainError", "FormatError", "ObligationVerdict",
           "PiMultiple", "Undecidable", "Value", "canonical_json",
           "evaluate", "evaluate_parameters", "is_zero", "jacobian_at",
           "parse_expression", "read_system", "system_hash", "verify_document",
           "verify_file"]
