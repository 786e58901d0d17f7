"""The report as one self-contained HTML page: the figures are embedded (base64 PNG), nothing is
loaded from elsewhere, so the file can be mailed or archived on its own."""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path

from ricl.verify.gain_check import label
from ricl.verify.jsonout import plain
from ricl.verify.report.front import STATEMENT_HEAD, statement_rows
from ricl.verify.report.front import lines as front_lines

STYLE = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.85em}td,th{border:1px solid #ccc;padding:3px 6px;
vertical-align:top}th{background:#f3f3f3}.holds,.pass{color:#176d17;font-weight:600}.violated,.FAIL{color:#b00020;
font-weight:600}.precondition-failed{color:#8a6d00;font-weight:600}img{max-width:48%;margin:0.3em}
pre{background:#f7f7f7;padding:0.5em;overflow:auto;font-size:0.8em}nav a{margin-right:0.8em}
figure{display:inline-block;width:48%;margin:0.3em;vertical-align:top}figure img{max-width:100%;margin:0}
figcaption{font-size:0.8em;color:#444}.stmt{color:#555;font-size:0.95em}"""


def _e(x) -> str:
    return html.escape(str(x))


def _table(head: list[str], rows: list[list[str]]) -> str:
    """``rows`` hold already-escaped cell HTML."""
    return ("<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows) + "</table>")


def _margin(m) -> str:
    return "-" if m is None else f"{m:.3g}"


def _claims(verdicts: list[dict]) -> str:
    return _table(["claim", "what it asserts", "equations", "verdict", "margin", "detail"],
                  [[f"<code>{_e(v['id'])}</code>", f"<span class='stmt'>{_e(v.get('statement', ''))}</span>",
                    _e(v["equations"]), f"<span class='{v['verdict']}'>{_e(v['verdict'])}</span>",
                    _margin(v["margin"]), _e(v["detail"])] for v in verdicts])


def _explained(links: list) -> str:
    return "; ".join(f"<a href='{_e(h)}'>{_e(n)}</a>" if h else _e(n) for n, h in links) or "-"


def _printed(rows: list[dict], with_scenario: bool) -> str:
    if not rows:
        return ""
    head = (["scenario"] if with_scenario else []) + ["quantity", "thesis (section)", "ricl"]
    return _table(head, [([f"<a href='#{_e(r['scenario'])}'>{_e(r['scenario'])}</a>"] if with_scenario else [])
                         + [_e(r["quantity"]), f"{_e(r['thesis'])} ({_e(r['where'])})", _e(r["ricl"])]
                         for r in rows])


def _gains(checks: list[dict]) -> str:
    rows = [[_e(ch["controller"]), f"<code>{_e(c['id'])}</code>", _e(c["equations"]),
             f"<span class='{label(c)}'>{label(c)}</span>",
             _margin(c["margin"]), _e(c["detail"])] for ch in checks for c in ch["conditions"]]
    if not rows:
        return "<p>No closed-form gain conditions for this scenario.</p>"
    from ricl.verify.tune import nearest_line

    return _table(["controller", "condition", "equations", "", "margin", "detail"], rows) + "".join(
        f"<p>{_e(nearest_line(ch['controller'], ch['nearest_passing']))}</p>"
        for ch in checks if "nearest_passing" in ch)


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


def _img(path: Path, caption: dict | None = None) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    img = f"<img alt='{_e(path.stem)}' src='data:image/png;base64,{data}'>"
    if not caption:
        return img
    return (f"<figure>{img}<figcaption><b>{_e(caption['title'])}</b> ({_e(caption['thesis'])}). "
            f"{_e(caption['look'])}</figcaption></figure>")


def _inline(md: str) -> str:
    """One line of the front page's Markdown (``code``, **bold**, a leading "- ") as HTML."""
    text = _e(md[2:] if md.startswith("- ") else md)
    text = re.sub(r"`([^`]*)`", r"<code>\1</code>", text)
    return re.sub(r"\*\*(.*?)\*\*", r"<b>\1</b>", text)


def _front(lines: list[str]) -> str:
    """Markdown lines (paragraphs and "- " items) as HTML paragraphs and lists."""
    out, items = [], []
    for line in [*lines, ""]:
        if line.startswith("- "):
            items.append(f"<li>{_inline(line)}</li>")
            continue
        if items:
            out.append("<ul>" + "".join(items) + "</ul>")
            items = []
        if line:
            out.append(f"<p>{_inline(line)}</p>")
    return "".join(out)


def page(index: dict, folder: Path) -> str:
    """The HTML text of the report in ``folder`` (whose PNGs it embeds)."""
    front = front_lines(index)
    numbers = [dict(row, scenario=e["name"]) for e in index["scenarios"] for row in e.get("printed", [])]
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>ricl verification report</title>"
             f"<style>{STYLE}</style></head><body><h1>ricl verification report</h1>",
             _front(front),
             "<p>Each violated or precondition-failed claim links to the entry of "
             "<a href='deviations.html'>the deviations from the thesis</a> that explains it.</p>",
             "<nav>" + "".join(f"<a href='#{_e(e['name'])}'>{_e(e['name'])}</a>" for e in index["scenarios"])
             + "</nav>", "<h2>The thesis's statements</h2>",
             "<p>Each statement once, whatever the number of runs and claims that evaluate it.</p>",
             _table(STATEMENT_HEAD, [[_inline(c) for c in row] for row in statement_rows(index["statements"])]),
             "<h2>Root causes: the defects of the thesis's text</h2>",
             _table(["defect", "equations", "what the text says", "what it breaks", "statements it explains",
                     "findings that show it"],
                    [[f"<code>{_e(d['id'])}</code>", _e(d["equations"]), _e(d["text"]), _e(d["breaks"]),
                      _e(", ".join(d["explains"]) or "-"), _e(", ".join(d["findings"]) or "-")]
                     for d in index["root_causes"]]),
             "<h2>The claims evaluated</h2>",
             _table(["claim", "kind", "what it asserts", "equations", "holds", "violated", "precondition failed",
                     "violated in", "explained in"],
                    [[f"<code>{_e(r['id'])}</code>", _e(r["kind"]),
                      f"<span class='stmt'>{_e(r.get('statement', ''))}</span>",
                      _e(r["equations"]), str(r["holds"]),
                      f"<span class='{'violated' if r['violated'] else ''}'>{r['violated']}</span>",
                      str(r["precondition-failed"]), _e(", ".join(r["scenarios_violated"]) or "-"),
                      _explained(r.get("explained", []))]
                     for r in index["thesis_claims"]])]
    if numbers:
        parts += ["<h2>The thesis's printed numbers beside ricl's</h2><p>For comparison only: no claim tests "
                  "against them.</p>", _printed(numbers, True)]
    for e in index["scenarios"]:
        parts += [f"<h2 id='{_e(e['name'])}'>{_e(e['name'])}</h2><p>{_e(e['description'])} "
                  f"({e['wall_time_s']:.1f} s)</p>", "<h3>Claims</h3>", _claims(e["claims"]),
                  "<h3>Gain check</h3>", _gains(e.get("gain_checks", [])), _robust(e.get("robustness")),
                  *(["<h3>The thesis's printed numbers</h3>", _printed(e["printed"], False)] if e.get("printed")
                    else []),
                  "<h3>Figures</h3>",
                  "".join(_img(folder / f, c) for f, c in zip(e["figures"], e.get("captions") or [None] * len(
                      e["figures"]), strict=True)),
                  "<details><summary>Summary and parameters (JSON)</summary><pre>"
                  + _e(json.dumps(plain({"summary": e["summary"], "parameters": e["parameters"]}), indent=1))
                  + "</pre></details>"]
    parts += ["<h2>Reproducibility</h2><pre>" + _e(json.dumps(plain(index["reproducibility"]), indent=2)) + "</pre>",
              "</body></html>"]
    return "\n".join(parts)
