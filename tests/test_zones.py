"""A crowd's per-zone quantities kept as their extremes (ricl.verify.parts.zones): the same minima, arg-minima and
first values as the whole (steps, zones) array, streamed a row or a block at a time; and the memory of a crowd's
run flat in its horizon beyond the trace itself."""

from __future__ import annotations

import numpy as np
import pytest

from ricl.verify.parts import zones


@pytest.mark.parametrize("steps, n", [(1, 1), (499, 3), (500, 1), (1234, 7), (2, 0)])
def test_the_extremes_are_the_whole_arrays(steps, n):
    values = np.random.default_rng(steps + n).standard_normal((steps, n))
    values[steps // 2, :] = -5.0                       # a tie across zones: the first zone, as argmin says
    by_rows, by_block = zones.Stream(n), zones.Stream(n)
    for row in values:
        by_rows.append(row)
    by_block.add(values[:steps // 3])
    by_block.add(values[steps // 3:])
    for e in (zones.ZoneExtremes.of(values), by_rows.done(), by_block.done()):
        if n == 0:
            assert e.zones == 0 and np.all(np.isinf(e.step_min))
            continue
        assert np.array_equal(e.step_min, values.min(axis=1)) and np.array_equal(e.zone_min, values.min(axis=0))
        assert np.array_equal(e.first, values[0]) and e.min() == values.min()
        assert e.argmin() == np.unravel_index(int(np.argmin(values)), values.shape)


def test_a_crowds_memory_is_flat_in_its_horizon():
    """cbf-crowd with 300 humans at 0.5 s and 2 s: the Python allocations' peak (tracemalloc) grows by at most the
    trace itself (its per-step, not per-zone, arrays) and not by 300 zones x 1500 steps x 8 bytes per quantity; the
    (steps, zones) signals kept before grew by 3.6 MB per quantity here, five quantities."""
    import tracemalloc

    from ricl.verify import scenarios, schema
    from ricl.verify.parts.filter_loop import crowd

    sc = scenarios.get("cbf-crowd")
    peaks = {}
    for horizon in (0.5, 2.0):
        cfg = schema.plain(sc.resolve([f"horizon={horizon}"]))
        cfg["humans"] = crowd(300)
        sc.run(cfg)                                    # compiled once, outside the measurement
        tracemalloc.start()
        r = sc.run(cfg)
        sc.summary(r)
        peaks[horizon] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    per_zone = 300 * 1500 * 8                          # one (steps, zones) quantity over the extra 1.5 s
    assert peaks[2.0] - peaks[0.5] < per_zone, (peaks, per_zone)
