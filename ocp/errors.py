"""Error types shared by every ricl package.

Bad input (wrong shapes, indefinite weights, a non-stabilising initial gain, too little
excitation) raises :class:`InputError`, a :class:`ValueError` subclass whose message names
the field, what was found and what is allowed.  Numerical failure of a well-posed problem
raises :class:`NumericalError`.  The ``ricl`` command turns the first into exit code 2.
"""


class InputError(ValueError):
    """Input a user can fix; the message names the field and what is allowed.

    Parameters
    ----------
    field : the dotted name of the offending input (e.g. "humans.0.center", "adp.K0").
    message : what is wrong and what is allowed."""

    def __init__(self, field: str, message: str):
        self.field, self.message = field, message
        super().__init__(f"{field}: {message}")

    def __reduce__(self):   # picklable, so that it crosses process boundaries (report workers)
        return type(self), (self.field, self.message)


class NumericalError(RuntimeError):
    """A well-posed computation failed numerically (e.g. a solver did not converge)."""
