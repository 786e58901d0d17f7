"""The report as one self-contained HTML page: the figures are embedded (base64 PNG), nothing is
loaded from elsewhere, so the file can be mailed or archived on its own."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from ricl.verify.jsonout import plain

STYLE = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.85em}td,th{border:1px solid #ccc;padding:3px 6px;
vertical-align:top}th{background:#f3f3f3}.holds,.pass{color:#176d17;font-weight:600}.violated,.FAIL{color:#b00020;
font-weight:600}.precondition-failed{color:#8a6d00;font-weight:600}img{max-width:48%;margin:0.3em}
pre{background:#f7f7f7;padding:0.5em;overflow:auto;font-size:0.8em}nav a{margin-right:0.8em}"""


def _e(x) -> str:
    return html.escape(str(x))


def _table(head: list[str], rows: list[list[str]]) -> str:
    """``rows`` hold already-escaped cell HTML."""
    return ("<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows) + "</table>")


def _margin(m) -> str:
    return "-" if m is None else f"{m:.3g}"


def _claims(verdicts: list[dict]) -> str:
    return _table(["claim", "equations", "verdict", "margin", "detail"],
                  [[f"<code>{_e(v['id'])}</code>", _e(v["equations"]), f"<span class='{v['verdict']}'>"
                    f"{_e(v['verdict'])}</span>", _margin(v["margin"]), _e(v["detail"])] for v in verdicts])


def _gains(checks: list[dict]) -> str:
    rows = [[_e(ch["controller"]), f"<code>{_e(c['id'])}</code>", _e(c["equations"]),
             f"<span class='{'pass' if c['holds'] else 'FAIL'}'>{'pass' if c['holds'] else 'FAIL'}</span>",
             _margin(c["margin"]), _e(c["detail"])] for ch in checks for c in ch["conditions"]]
    return _table(["controller", "condition", "equations", "", "margin", "detail"], rows) if rows else \
        "<p>No closed-form gain conditions for this scenario.</p>"


def _robust(agg: dict | None) -> str:
    if not agg:
        return ""
    rows = [[f"<code>{_e(cid)}</code>", str(c["holds"]), str(c["violated"]), str(c["precondition_failed"]),
             _margin(c["worst_margin"]), f"<code>{_e(c['worst'][0]['command'])}</code>" if c["worst"] else "-"]
            for cid, c in agg["claims"].items()]
    return (f"<h3>Robustness</h3><p>{agg['samples']} samples (seed {agg['seed']}) of "
            + _e(", ".join(f"{k} ~ {v}" for k, v in agg["vary"].items())) + "</p>"
            + _table(["claim", "holds", "violated", "precondition failed", "worst margin", "reproduce the worst"],
                     rows))


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{_e(path.stem)}' src='data:image/png;base64,{data}'>"


def page(index: dict, folder: Path) -> str:
    """The HTML text of the report in ``folder`` (whose PNGs it embeds)."""
    t = index["totals"]
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>ricl verification report</title>"
             f"<style>{STYLE}</style></head><body><h1>ricl verification report</h1>",
             f"<p>{len(index['scenarios'])} scenarios; claim evaluations: "
             + ", ".join(f"<span class='{k}'>{v} {_e(k)}</span>" for k, v in t.items())
             + ". Violated and precondition-failed claims are explained in <code>docs/deviations.md</code>.</p>",
             "<nav>" + "".join(f"<a href='#{_e(e['name'])}'>{_e(e['name'])}</a>" for e in index["scenarios"])
             + "</nav>", "<h2>The thesis's claims</h2>",
             _table(["claim", "equations", "holds", "violated", "precondition failed", "violated in"],
                    [[f"<code>{_e(r['id'])}</code>", _e(r["equations"]), str(r["holds"]),
                      f"<span class='{'violated' if r['violated'] else ''}'>{r['violated']}</span>",
                      str(r["precondition-failed"]), _e(", ".join(r["scenarios_violated"]) or "-")]
                     for r in index["thesis_claims"]])]
    for e in index["scenarios"]:
        parts += [f"<h2 id='{_e(e['name'])}'>{_e(e['name'])}</h2><p>{_e(e['description'])} "
                  f"({e['wall_time_s']:.1f} s)</p>", "<h3>Claims</h3>", _claims(e["claims"]),
                  "<h3>Gain check</h3>", _gains(e.get("gain_checks", [])), _robust(e.get("robustness")),
                  "<h3>Figures</h3>",
                  "".join(_img(folder / f) for f in e["figures"]),
                  "<details><summary>Summary and parameters (JSON)</summary><pre>"
                  + _e(json.dumps(plain({"summary": e["summary"], "parameters": e["parameters"]}), indent=1))
                  + "</pre></details>"]
    parts += ["<h2>Reproducibility</h2><pre>" + _e(json.dumps(plain(index["reproducibility"]), indent=2)) + "</pre>",
              "</body></html>"]
    return "\n".join(parts)
