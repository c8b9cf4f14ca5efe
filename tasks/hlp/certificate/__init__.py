"""Checkable certificates of lexicographic optimality: certify an answer, verify it anywhere.

:func:`certify` computes, per level, multipliers of that level's elastic LP with HiGHS;
:func:`verify` checks them from the numbers alone (numpy only: importing this package, or
:func:`verify_result`, loads no solver). :class:`Certificate` states the maths. Modules:
``_schema`` (types, JSON), ``_form`` (the problem as a certificate sees it), ``_verifier``,
``_certifier`` and ``_highs_lp`` (its LP); the last two load on first use of ``certify``.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from taskstack.hlp.certificate._schema import (
    FORMAT,
    L2_STEP,
    LP_LEVEL,
    REGULARIZATION_LEVEL,
    Certificate,
    CertificateError,
    CertifyError,
    LevelCertificate,
)
from taskstack.hlp.certificate._verifier import LevelCheck, VerifyReport, verify, verify_result

if TYPE_CHECKING:
    from taskstack.hlp.certificate._certifier import certify, certify_result

_LAZY = {"certify", "certify_result"}  # in _certifier, which imports HiGHS

__all__ = [
    "FORMAT",
    "L2_STEP",
    "LP_LEVEL",
    "REGULARIZATION_LEVEL",
    "Certificate",
    "CertificateError",
    "CertifyError",
    "LevelCertificate",
    "LevelCheck",
    "VerifyReport",
    "certify",
    "certify_result",
    "verify",
    "verify_result",
]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'taskstack.hlp.certificate' has no attribute {name!r}")
    value = getattr(import_module("taskstack.hlp.certificate._certifier"), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | _LAZY)
