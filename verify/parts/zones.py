"""A per-step, per-zone quantity (a margin to each zone, a barrier of each) kept as what the claims, the summaries
and the figures read of it, without the (steps x zones) array: a 1000-human crowd's would be 8 kB a step, 480 MB
a minute at 1 ms for each quantity.

What is kept (:class:`ZoneExtremes`): at each step the least value over the zones and which zone it is; for each
zone its least value over the run and its value at the first step.  The least value of the run, where and at which
zone, and the steps spent below zero follow.  :class:`Stream` builds it a step or a chunk of steps at a time, so
that the memory is the chunk's, whatever the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: steps per chunk of a streamed quantity
CHUNK = 500


@dataclass(frozen=True)
class ZoneExtremes:
    """The extremes of a (steps, zones) quantity (module docstring).

    Attributes
    ----------
    step_min : (N,) ndarray
        The least value over the zones at each step (+inf with no zone).
    step_zone : (N,) ndarray of int
        Which zone gives it.
    zone_min : (H,) ndarray
        Each zone's least value over the run.
    first : (H,) ndarray
        Each zone's value at the first step.
    """

    step_min: np.ndarray
    step_zone: np.ndarray
    zone_min: np.ndarray
    first: np.ndarray

    @classmethod
    def of(cls, values) -> ZoneExtremes:
        """The extremes of a whole (steps, zones) array.

        Parameters
        ----------
        values : (N, H) array_like
            The quantity, a row per step.
        """
        s = Stream(np.shape(values)[1])
        s.add(np.asarray(values, float))
        return s.done()

    @property
    def zones(self) -> int:
        return int(self.zone_min.size)

    def min(self) -> float:
        """The least value over the run and the zones."""
        return float(self.zone_min.min())

    def argmin(self) -> tuple[int, int]:
        """(step, zone) of the least value (the first such step)."""
        k = int(np.argmin(self.step_min))
        return k, int(self.step_zone[k])


class Stream:
    """:class:`ZoneExtremes` built from rows (:meth:`append`, one step) or blocks (:meth:`add`, several), a chunk
    of :data:`CHUNK` steps held at a time.

    Parameters
    ----------
    zones : int
        The number of zones (columns).
    """

    def __init__(self, zones: int):
        self._buffer = np.empty((CHUNK, zones))
        self._used = 0
        self._step_min: list[np.ndarray] = []
        self._step_zone: list[np.ndarray] = []
        self._zone_min = np.full(zones, np.inf)
        self._first: np.ndarray | None = None

    def append(self, row) -> None:
        """One step's values (one per zone)."""
        self._buffer[self._used] = row
        self._used += 1
        if self._used == CHUNK:
            self._flush()

    def add(self, block: np.ndarray) -> None:
        """Several steps' values, a row per step."""
        self._flush()
        for a in range(0, block.shape[0], CHUNK):
            self._reduce(block[a:a + CHUNK])

    def _flush(self) -> None:
        if self._used:
            self._reduce(self._buffer[:self._used])
            self._used = 0

    def _reduce(self, block: np.ndarray) -> None:
        if not block.shape[0]:
            return
        if self._first is None:
            self._first = block[0].copy()
        if block.shape[1]:
            which = np.argmin(block, axis=1)
            self._step_zone.append(which)
            self._step_min.append(block[np.arange(block.shape[0]), which])
            np.minimum(self._zone_min, block.min(axis=0), out=self._zone_min)
        else:
            self._step_zone.append(np.zeros(block.shape[0], int))
            self._step_min.append(np.full(block.shape[0], np.inf))

    def done(self) -> ZoneExtremes:
        """The extremes of every step given."""
        self._flush()
        zones = self._zone_min.size
        return ZoneExtremes(np.concatenate(self._step_min) if self._step_min else np.empty(0),
                            np.concatenate(self._step_zone) if self._step_zone else np.empty(0, int),
                            self._zone_min.copy(), self._first if self._first is not None else np.full(zones, np.nan))
