"""The report's front page in words: the count of the thesis's statements by verdict, each other kind of claim
on its own line, and the scenarios that could not run.  ``index.md`` prints these lines and ``index.html``
renders the same ones."""

from __future__ import annotations


def headline(n_scenarios: int, claims: list[dict], by_kind: dict) -> list[str]:
    """The front page's count: the thesis's statements by verdict, then each other kind on its own line."""
    t = by_kind["thesis"]
    findings = sorted({v["id"] for v in claims if v["kind"] == "finding" and v["verdict"] == "violated"})
    lines = [f"{n_scenarios} scenarios, {len(claims)} claim evaluations. **The thesis's statements: "
             + ", ".join(f"{n} {k}" for k, n in t.items()) + ".**", ""]
    f, r, b, c = (by_kind[k] for k in ("finding", "ricl", "baseline", "consistency"))
    lines += [f"- findings about the thesis's text (each counted once): {f['violated']} of "
              f"{sum(f.values())}" + (f" ({', '.join(f'`{i}`' for i in findings)})" if findings else ""),
              f"- ricl's own targets: {r['holds']} of {sum(r.values())} hold",
              f"- baselines (their violation is the expected result): shown {b['violated']} of {sum(b.values())}",
              f"- consistency checks of ricl's own model: {c['holds']} of {sum(c.values())} hold"]
    return lines


def not_run_lines(not_run: list[dict]) -> list[str]:
    """The front page's list of the scenarios that could not run, each with its reason and the command that
    enables it (a missing package: :class:`ricl.ocp.errors.MissingDependency`)."""
    lines = [f"**{len(not_run)} scenario{'s' if len(not_run) != 1 else ''} could not run** (their claims are not "
             "in the counts above):", ""]
    return lines + [f"- `{r['name']}`: {r['reason']}" for r in not_run]


def lines(n_scenarios: int, claims: list[dict], by_kind: dict, not_run: list[dict]) -> list[str]:
    """Every line of the front page's summary: :func:`headline`, then :func:`not_run_lines` where any."""
    return headline(n_scenarios, claims, by_kind) + (["", *not_run_lines(not_run)] if not_run else [])
