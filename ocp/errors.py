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


class MissingDependency(InputError):
    """A package that one computation needs is not installed; everything else still runs.

    Parameters
    ----------
    package : the import name of the missing package (e.g. "mujoco").
    needed_for : what needs it (e.g. "this scenario runs on MuJoCo").
    install : the pip requirement that brings it (e.g. "mujoco>=3.1"); the message gives the command for an
        installed ricl and for a clone of its repository.
    extra : the extra of ricl's that brings it from a clone (``pip install '.[extra]'``), or None where it is
        a dependency of ricl's (then ``pip install .``)."""

    def __init__(self, package: str, needed_for: str, install: str, extra: str | None = None):
        self.package, self.needed_for, self.install, self.extra = package, needed_for, install, extra
        clone = f"pip install '.[{extra}]'" if extra else "pip install ."
        self.commands = [f"pip install '{install}'", clone]
        super().__init__(package, f"{needed_for}, and {package} is not installed: {self.commands[0]} in ricl's "
                                  f"environment (from a clone of ricl's repository: {clone})")

    def __reduce__(self):
        return type(self), (self.package, self.needed_for, self.install, self.extra)


class NumericalError(RuntimeError):
    """A well-posed computation failed numerically (e.g. a solver did not converge)."""
