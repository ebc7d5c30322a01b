"""``lpvtool export``: the scheduled controller K(θ) = Σ α_i(θ) K_i as C99, JSON or Python.

Each generated file carries the identity of the certificate it rests on (the
sha256 of the spec, of the check's options and of its JSON report; the verdict,
each test's status, γ and the rates assumed), and evaluates the law in the order of
:mod:`lpvtool.export.law`, so that in double precision it gives lpvtool's own bits.

This package sits above :mod:`lpvtool.pipeline` (the check it exports runs there)
and below ``batch``, which could export per job; it never writes files (the CLI does,
atomically) and never prints.
"""

from lpvtool.export.c_source import CSource, c_identifier, c_source
from lpvtool.export.identity import (
    CertificateIdentity,
    canonical_options,
    identity_of,
    report_text,
)
from lpvtool.export.law import (
    DOUBLE_UNIT,
    FLOAT_UNIT,
    OperationCount,
    ScheduledLaw,
    Status,
    blas_difference_bound,
)
from lpvtool.export.lookup import LOOKUP_FORMAT, law_from_lookup, lookup_document, lookup_schema
from lpvtool.export.python_source import python_source
from lpvtool.export.run import Exported, ExportOptions, export_check, refuse_unsupported

__all__ = [
    "DOUBLE_UNIT",
    "FLOAT_UNIT",
    "LOOKUP_FORMAT",
    "CSource",
    "CertificateIdentity",
    "ExportOptions",
    "Exported",
    "OperationCount",
    "ScheduledLaw",
    "Status",
    "blas_difference_bound",
    "c_identifier",
    "c_source",
    "canonical_options",
    "export_check",
    "identity_of",
    "law_from_lookup",
    "lookup_document",
    "lookup_schema",
    "python_source",
    "refuse_unsupported",
    "report_text",
]
