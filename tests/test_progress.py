"""Long work reports its progress in whole lines with a rate and the time left (readable in a log file)."""

import io

from ricl.verify import progress
from ricl.verify.progress import Progress


def test_each_update_is_one_line_with_rate_and_time_left(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    out = io.StringIO()
    p = Progress(4, "samples", out, every=0)
    for t, n, note in ((10.0, 1, "worst margin 0.5"), (20.0, 1, ""), (40.0, 2, "")):
        now[0] = t
        p.update(n, note=note)
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and len(lines) == 3
    assert lines[0] == "1/4 samples, 10 s per sample, 10 s so far, about 30 s left; worst margin 0.5"
    assert lines[1] == "2/4 samples, 10 s per sample, 20 s so far, about 20 s left"
    assert lines[2] == "4/4 samples, 10 s per sample, 40 s so far, done"


def test_a_resumed_run_counts_only_its_own_items_in_the_rate(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    out = io.StringIO()
    p = Progress(10, "samples", out, every=0, done=6)
    now[0] = 4.0
    p.update(2)
    assert out.getvalue() == "8/10 samples, 2 s per sample, 4 s so far, about 4 s left\n"


def test_an_upper_bound_says_so_and_durations_read_as_minutes_and_hours():
    p = Progress(32, "evaluations", None, bound=True)
    assert p.line() == "0 of at most 32 evaluations"
    assert [progress.duration(s) for s in (42, 185, 3720)] == ["42 s", "3 min 05 s", "1 h 02 min"]
