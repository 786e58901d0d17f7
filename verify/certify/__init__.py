"""Certificates, not only falsifiers: g(x) < 0 proved over a box (minus a ball around an equilibrium) by branch and
bound with interval arithmetic (:func:`certify`), written as a file that a second, independent evaluator rechecks
(:func:`recheck_file`, ``ricl certify --recheck FILE``).  What a result means and does not: docs/regions.md."""

from __future__ import annotations

from ricl.verify.certify.recheck import Unreadable, Verdict, check_document, read
from ricl.verify.certify.search import Certificate, certify


def recheck_file(path) -> Verdict:
    """The recheck of the certificate at ``path`` (:class:`Unreadable` if it is not one)."""
    return check_document(read(path))


__all__ = ["Certificate", "Unreadable", "Verdict", "certify", "check_document", "read", "recheck_file"]
