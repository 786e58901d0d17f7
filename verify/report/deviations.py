"""``docs/deviations.md`` inside the report: the page that explains each violated claim, shipped with the
package (a wheel install has no ``docs/`` folder of its own), written into the report as ``deviations.html``,
and the index that links a claim id to its entry.

The index is the table of the document's first section: its first column lists claim ids (in backticks),
its last the entries that explain them, each the start of an entry's heading (``###``), several separated
by "; ", or a reference to another document (``learners.md: ...``).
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


def page(name: str, style: str) -> str:
    """``<name>.html`` (a key of :data:`PAGES`): the document's introduction, every ``##`` section and ``###``
    entry under its own anchor; for deviations, the claim index on top, linked to the entries."""
    doc = text(f"{name}.md")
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
