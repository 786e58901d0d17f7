"""The report's front page in words: the thesis's statements counted once each (:mod:`ricl.verify.ledger`), split
by what their verdicts rest on, the defects of the text they follow from, each other kind of claim evaluation on
its own line, and the scenarios that could not run.  ``index.md`` prints these lines and ``index.html`` renders
the same ones."""

from __future__ import annotations

from ricl.verify import ledger


def _count(c: dict) -> str:
    return ", ".join(f"{n} {k}" for k, n in c.items() if n) or "none"


def _certified_line(index: dict) -> str:
    """How many statements rest on a certificate, and how many region inequalities the certifier settled."""
    tried = [c for e in index["scenarios"] for v in e["claims"] for c in v.get("certificates", ())]
    if not tried:
        return ("- certified: none tried (`ricl report --certify` puts each region claim's inequality to the "
                "certifier)")
    n = sum(s["evidence"] == "certified" for s in index["statements"])
    status = {k: sum(c["status"] == k for c in tried) for k in ("certified", "counterexample", "undecided")}
    return (f"- certified: {n} statement{'s' * (n != 1)}; the certifier's answers over {len(tried)} region "
            "inequalities: " + ", ".join(f"{v} {k}" for k, v in status.items())
            + " (each proved one's file beside its scenario)")


def headline(index: dict) -> list[str]:
    """The front page's count: statements by evidence and verdict, their root causes, then the evaluations."""
    statements, causes, by_kind = index["statements"], index["root_causes"], index["totals_by_kind"]
    n_eval = sum(len(e["claims"]) for e in index["scenarios"])
    c = ledger.counts(statements)
    lines = [f"{len(index['scenarios'])} scenarios, {n_eval} claim evaluations. **The thesis's statements, each "
             f"counted once: {c['total']}; evidence about the thesis: {_count(c['about_the_thesis'])}.**", "",
             "- evidence about the thesis: a check that a named legitimate change makes fail, a region searched "
             "for a violation (a falsifier, not a proof), or an inequality the certifier settled over its region "
             "(proved, or refuted at a state whose sign arb arithmetic confirms)",
             _certified_line(index),
             f"- checks of ricl's code rather than of the thesis (fault-only, arithmetic, by construction, "
             f"identities): {_count(c['not_evidence'])}"]
    shown = [d for d in causes if d["explains"]]
    if shown:
        bad = [s for s in statements if s["verdict"] in ("violated", "conditional")]
        alone = [s["id"] for s in bad if not s["root_cause"]]
        lines.append(f"- {sum(len(d['explains']) for d in shown)} of the {len(bad)} violated or conditional "
                     f"statements follow from {len(shown)} defects of the thesis's text, each counted once: "
                     + "; ".join(f"`{d['id']}` {d['equations']} ({', '.join(d['explains'])})" for d in shown)
                     + (f"; with no root cause: {', '.join(alone)}" if alone else ""))
    cond = [s for s in statements if s["verdict"] == "conditional"]
    if cond:
        lines.append("- conditional (the verdict flips within the range of a constant ricl chose): " + "; ".join(
            f"{s['id']} on {', '.join(d['constant'] for d in s['depends_on'])}" for s in cond))
    only = [d for d in causes if not d["explains"] and d["shown"]]
    if only:
        lines.append("- defects of the text shown by findings only: " + "; ".join(
            f"`{d['id']}` {d['equations']}" for d in only))
    t, r, b, k = (by_kind[x] for x in ("thesis", "ricl", "baseline", "consistency"))
    f = by_kind["finding"]
    lines += ["", f"Claim evaluations (one statement, many runs): the thesis's {_count(t)}; findings "
              f"{f['violated']} of {sum(f.values())} shown (each finding counted once); ricl's own targets "
              f"{r['holds']} of {sum(r.values())} hold; baselines (their violation is the expected result) "
              f"{b['violated']} of {sum(b.values())} shown; consistency checks of ricl's own model {k['holds']} of "
              f"{sum(k.values())} hold."]
    return lines


def not_run_lines(not_run: list[dict]) -> list[str]:
    """The front page's list of the scenarios that could not run, each with its reason and the command that
    enables it (a missing package: :class:`ricl.ocp.errors.MissingDependency`)."""
    lines = [f"**{len(not_run)} scenario{'s' if len(not_run) != 1 else ''} could not run** (their claims are not "
             "in the counts above):", ""]
    return lines + [f"- `{r['name']}`: {r['reason']}" for r in not_run]


def quoted_lines(quoted: dict) -> list[str]:
    """Where a document the report carries quotes a figure this run gives otherwise: how many, and which."""
    out = []
    for doc, q in quoted.items():
        if q["differ"]:
            out.append(f"- docs/{doc} quotes {q['figures']} figures from a report; {len(q['differ'])} differ in this "
                       f"run (the copy in this report shows this run's): " + "; ".join(
                           f"{d['source']} {d['shipped']} -> {d['this_run']}" for d in q["differ"][:5])
                       + ("; ..." if len(q["differ"]) > 5 else ""))
    return out


def lines(index: dict) -> list[str]:
    """Every line of the front page's summary: :func:`headline`, the documents' quoted figures this run changes,
    then :func:`not_run_lines` where any."""
    not_run = index.get("not_run", [])
    quoted = quoted_lines(index.get("quoted", {}))
    return headline(index) + (["", *quoted] if quoted else []) + (["", *not_run_lines(not_run)] if not_run else [])


def statement_rows(statements: list[dict]) -> list[list[str]]:
    """The ledger as table rows (Markdown cells): statement, where, verdict, evidence, root cause, the scenarios
    with each one's verdict, what it depends on."""
    rows = []
    for s in statements:
        runs = {}
        for e in s["evaluations"]:
            mark = e["verdict"] + (" (not credited)" if e.get("credited") is False else "")
            runs.setdefault(e["scenario"], []).append(f"{e['claim']} {mark}" if e["role"] == "decides"
                                                       else f"{e['claim']} {mark} (beside)")
        dep = "; ".join(f"{d['constant']}: " + ", ".join(f"{_value(v['value'])} {v['verdict']}" for v in d["values"])
                        for d in s["depends_on"]) or "-"
        rows.append([f"`{s['id']}`", s["where"], s["statement"], f"**{s['verdict']}**", s["evidence"],
                     f"`{s['root_cause']}`" if s["root_cause"] else "-",
                     "; ".join(f"{n}: {', '.join(v)}" for n, v in runs.items()), dep])
    return rows


def _value(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v.values()) + ")" if isinstance(v, dict) else f"{v:g}"


STATEMENT_HEAD = ["statement", "where", "what the thesis says", "verdict", "evidence", "root cause",
                  "evaluated on", "depends on ricl's"]
