"""``docs/deviations.md`` inside the report: the page that explains each violated claim, shipped with the
package (a wheel install has no ``docs/`` folder of its own), written into the report as ``deviations.html``,
and the index that links a claim id to its entry.

The index is the table of the document's first section: its first column lists claim ids (in backticks),
its last the entries that explain them, each the start of an entry's heading (``###``), several separated
by "; ", or a reference to another document (``learners.md: ...``).

A figure the document quotes from a report is marked with where it comes from,
``<!-- run:SOURCE SPEC -->VALUE<!-- /run -->`` (invisible where Markdown is rendered): SOURCE is
``scenario:path`` into that scenario's entry of ``report.json`` (``mj-ch4-lumibot:summary.gap.max_wheel_slip``,
``ch3-ke300:claims[ch3.gap].numbers.gap``; a list of records is indexed by ``[id]``, any list by position) or
``@:path`` into the report's top level (``@:statement_counts.total``; ``@:n_scenarios``, ``@:n_evaluations``);
SPEC is a format spec (``.3g``, ``,.0f``), ``%`` in front of it for a percentage, ``neg`` for the negated
value, ``sum`` for the sum of a dict's numbers, ``len`` for a list's length.  :func:`fill` writes a report's
values into the document (the report's copy shows its own run) and ``python -m ricl.verify.report.deviations
update|check docs/deviations.md report/report.json`` regenerates or checks the shipped one.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass
from importlib import resources


@dataclass(frozen=True)
class Entry:
    """One ``###`` entry: its heading, the anchor it gets in ``deviations.html`` and its Markdown body."""

    title: str
    anchor: str
    body: str


def text(name: str = "deviations.md") -> str:
    """The shipped document ``docs/<name>``."""
    return (resources.files("ricl") / "docs" / name).read_text(encoding="utf-8")


#: a figure quoted from a report (module docstring)
MARK = re.compile(r"<!-- run:(?P<src>\S+?)(?: (?P<spec>\S+))? -->(?P<val>.*?)<!-- /run -->", re.S)
_TOKEN = re.compile(r"\[([^\]]+)\]|([^.\[]+)")


def _lookup(index: dict, src: str):
    """The value SOURCE names in ``index`` (report.json); KeyError where the report has no such value."""
    where, _, path = src.partition(":")
    if where == "@":
        node = {**index, "n_scenarios": len(index["scenarios"]),
                "n_evaluations": sum(len(e["claims"]) for e in index["scenarios"])}
    else:
        node = next((e for e in index["scenarios"] if e["name"] == where), None)
        if node is None:
            raise KeyError(f"scenario {where} is not in this report")
    for bracket, plain in _TOKEN.findall(path):
        key = bracket or plain
        if isinstance(node, list):
            if bracket and node and isinstance(node[0], dict):
                hits = [x for x in node if x.get("id", x.get("name")) == key]
                if not hits:
                    raise KeyError(f"{src}: no record {key}")
                node = hits[0]
            else:
                node = node[int(key)]
        elif isinstance(node, dict):
            if key not in node:
                raise KeyError(f"{src}: no {key}")
            node = node[key]
        else:
            raise KeyError(f"{src}: {key} of a {type(node).__name__}")
    return node


def _format(value, spec: str | None) -> str:
    spec = spec or ""
    if spec == "sum":
        return str(sum(value.values()))
    if spec == "len":
        return str(len(value))
    if spec.startswith("neg"):
        value, spec = -value, spec[3:]
    if spec.startswith("%"):
        value, spec = 100 * value, spec[1:]
    if isinstance(value, str) or not spec:
        return str(value)
    return format(value, spec)


def fill(doc: str, index: dict) -> tuple[str, list[tuple[str, str, str]], list[str]]:
    """``doc`` with every marked figure set from ``index`` (report.json); the figures that changed, as
    (source, quoted, now), and the sources this report does not hold (left as quoted)."""
    changed, missing = [], []

    def one(m: re.Match) -> str:
        try:
            now = _format(_lookup(index, m["src"].strip()), m["spec"])
        except (KeyError, IndexError, ValueError, TypeError):
            missing.append(m["src"].strip())
            return m[0]
        if now != m["val"]:
            changed.append((m["src"].strip(), m["val"], now))
        return m[0].replace(f"-->{m['val']}<!--", f"-->{now}<!--", 1)

    return MARK.sub(one, doc), changed, missing


def unmarked(doc: str) -> str:
    """``doc`` with the markers of quoted figures removed (their values kept): what a page shows."""
    return MARK.sub(lambda m: m["val"], doc)


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "entry"


def entries(doc: str | None = None) -> list[Entry]:
    """The ``###`` entries of ``doc`` (default: the shipped deviations.md), in order; anchors are unique."""
    doc = text() if doc is None else doc
    out: list[Entry] = []
    seen: set[str] = set()
    for block in re.split(r"^### ", doc, flags=re.M)[1:]:
        title, _, body = block.partition("\n")
        body = re.split(r"^## ", body, flags=re.M)[0]
        a = base = _anchor(title)
        k = 1
        while a in seen:
            k += 1
            a = f"{base}-{k}"
        seen.add(a)
        out.append(Entry(title.strip(), a, body.strip()))
    return out


def index(doc: str | None = None) -> dict[str, list[str]]:
    """{claim id: [the names of the entries that explain it]} from the first table of ``doc``."""
    doc = text() if doc is None else doc
    out: dict[str, list[str]] = {}
    for line in doc.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else []
        if len(cells) < 2 or not cells[0].startswith("`"):
            continue
        names = [n.strip() for n in cells[-1].split(";") if n.strip()]
        for cid in re.findall(r"`([^`]+)`", cells[0]):
            out.setdefault(cid, []).extend(names)
    return out


def resolve(name: str, found: list[Entry]) -> Entry | None:
    """The entry whose heading starts with ``name`` (None for a reference to another document)."""
    hits = [e for e in found if e.title.startswith(name)]
    return hits[0] if len(hits) == 1 else None


#: the documents a report carries as pages: docs/<name>.md -> <name>.html
PAGES = {"deviations": "Deviations from the thesis", "learners": "The learners of chapter 3 (ricl's)"}


def href(name: str, found: list[Entry]) -> str | None:
    """Where the entry ``name`` of the index is in the report: ``deviations.html#anchor``, or the page of the
    other document it refers to (``learners.md: ...`` -> ``learners.html``); None if it names nothing."""
    other = name.split(".md", 1)[0]
    if other in PAGES and name.startswith(other + ".md"):
        return f"{other}.html"
    e = resolve(name, found)
    return None if e is None else f"deviations.html#{e.anchor}"


def links(claim_id: str, doc: str | None = None) -> list[tuple[str, str | None]]:
    """[(entry name, its :func:`href`)] that explain ``claim_id``; [] when none does."""
    found = entries(doc)
    return [(n, href(n, found)) for n in index(doc).get(claim_id, [])]


def _inline(s: str) -> str:
    s = html.escape(s)
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    s = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)
    return re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"\1", s)


def _body_html(md: str) -> str:
    """A small Markdown subset (paragraphs, "- " lists with indented continuation, tables, code spans, bold):
    what deviations.md uses."""
    out, items, para = [], [], []

    def flush():
        if para:
            out.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()
        if items:
            out.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in items) + "</ul>")
            items.clear()

    for line in md.splitlines():
        if line.startswith("|"):
            flush()
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= set("-: ") for c in cells):
                out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
        elif line.startswith("- "):
            if para:
                flush()
            items.append(line[2:])
        elif line.startswith("  ") and items:
            items[-1] += " " + line.strip()
        elif not line.strip():
            flush()
        elif items and not para:   # a list item's unindented continuation
            items[-1] += " " + line.strip()
        else:
            para.append(line)
    flush()
    joined = "\n".join(out)
    return re.sub(r"((?:<tr>.*</tr>\n?)+)", r"<table>\1</table>", joined)


def page(name: str, style: str, doc: str | None = None) -> str:
    """``<name>.html`` (a key of :data:`PAGES`; ``doc``: its text, by default as shipped): the document's
    introduction, every ``##`` section and ``###`` entry under its own anchor; for deviations, the claim index
    on top, linked to the entries."""
    doc = unmarked(text(f"{name}.md") if doc is None else doc)
    found = entries(doc)
    head = doc.split("\n## ", 1)[0].split("\n", 1)[1]
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>ricl: {html.escape(PAGES[name])}</title>"
             f"<style>{style}</style></head><body><h1>{html.escape(PAGES[name])}</h1>", _body_html(head),
             "<p><a href='index.html'>back to the report</a></p>"]
    if name == "deviations":
        rows = "".join(f"<tr><td><code>{html.escape(cid)}</code></td><td>" + "; ".join(
            f"<a href='{h}'>{html.escape(n)}</a>" if h else html.escape(n) for n, h in links(cid, doc))
            + "</td></tr>" for cid in index(doc))
        parts.append(f"<h2>Which entry explains which claim</h2><table><tr><th>claim</th><th>entry</th></tr>"
                     f"{rows}</table>")
    anchors = iter(e.anchor for e in found)
    for level, title, body in re.findall(r"^(#{2,3}) (.*)\n((?:(?!#{2,3} ).*\n?)*)", doc, flags=re.M):
        a = next(anchors) if level == "###" else _anchor(title)
        tag = "h2" if level == "##" else "h3"
        parts.append(f"<{tag} id='{a}'>{_inline(title.strip())}</{tag}>{_body_html(body)}")
    return "\n".join(parts + ["</body></html>"])


def main(argv: list[str] | None = None) -> int:
    """``update DOC REPORT``: write REPORT's figures into DOC (a temporary file, then renamed); ``check DOC
    REPORT``: exit 1, listing them, where DOC quotes a figure that differs from REPORT's or that REPORT lacks."""
    import argparse
    import json
    import os
    import sys
    import tempfile
    from pathlib import Path

    ap = argparse.ArgumentParser(prog="python -m ricl.verify.report.deviations")
    ap.add_argument("action", choices=["update", "check"])
    ap.add_argument("doc", type=Path)
    ap.add_argument("report", type=Path, help="a report.json of ricl report")
    args = ap.parse_args(argv)
    doc = args.doc.read_text(encoding="utf-8")
    new, changed, missing = fill(doc, json.loads(args.report.read_text(encoding="utf-8")))
    for src, old, now in changed:
        print(f"{args.doc}: {src}: {old} -> {now}" if args.action == "update" else
              f"{args.doc}: {src} quotes {old}, the report has {now}", file=sys.stderr)
    for src in missing:
        print(f"{args.doc}: {src}: not in {args.report}", file=sys.stderr)
    if args.action == "check":
        print(f"{len(MARK.findall(doc))} figures quoted, {len(changed)} differ, {len(missing)} not in the report",
              file=sys.stderr)
        return 1 if changed or missing else 0
    if changed:
        fd, tmp = tempfile.mkstemp(dir=args.doc.parent, prefix=f".{args.doc.name}.")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(new)
        os.chmod(tmp, args.doc.stat().st_mode & 0o777)
        os.replace(tmp, args.doc)
    return 1 if missing else 0


if __name__ == "__main__":
    raise SystemExit(main())
