"""One cache of the closed loops the scenarios compile (their Simulators, signals and gains), kept for the process:
a loop is built once per structure (what does not change the compiled code, such as the start or the horizon, is
left out of the key), so that a sweep or a report reuses it.  :func:`clear` forgets every loop (a test that plants
a fault in a law must not reuse one compiled before)."""

from __future__ import annotations

from collections.abc import Callable

_LOOPS: dict = {}


def loop(owner: str, key, build: Callable):
    """What ``build()`` returns, made once per (``owner``, ``key``) in this process."""
    k = (owner, key)
    if k not in _LOOPS:
        _LOOPS[k] = build()
    return _LOOPS[k]


def clear() -> None:
    """Forget every compiled loop."""
    _LOOPS.clear()
