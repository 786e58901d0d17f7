"""ricl.controllers: adaptive controllers, safety filters and the factory ``make``."""

from .factory import available, make

__all__ = ["available", "make"]
