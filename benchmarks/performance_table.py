"""The README's performance table, generated from the benchmarks' stored results.

``python benchmarks/performance_table.py`` reads ``benchmarks/results/*.json`` (written by
``bench_care.py``, ``bench_cli.py``, ``bench_scenario.py``, ``bench_cbf.py``, ``bench_ch5.py``,
``bench_sweep.py``, ``bench_report.py`` and ``bench_adp_noise.py`` through ``timing.emit``) and rewrites
the block between the README's ``<!-- performance:begin -->`` and ``<!-- performance:end -->`` lines
(to a temporary file, then renamed).  ``--check`` only reports whether the README is current (exit 1 if
not); the test suite runs it, so no figure in that block is typed by hand.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
README = HERE.parent / "README.md"
BEGIN, END = "<!-- performance:begin -->", "<!-- performance:end -->"
ORDER = ("scenario", "ch5", "filter", "cli", "care", "report", "sweep", "adp_noise")


def _num(x: float) -> str:
    return f"{x:.3g}"


def table(results: Path = HERE / "results") -> str:
    docs = {p.stem: json.loads(p.read_text()) for p in sorted(results.glob("*.json"))}
    names = [n for n in ORDER if n in docs] + sorted(set(docs) - set(ORDER))
    lines = ["| item | what | ricl | floor or peer | ratio | goal | benchmark, machine |",
             "|---|---|---|---|---|---|---|"]
    for name in names:
        doc = docs[name]
        m = doc["machine"]
        where = f"`{doc['benchmark']}`, {m['cores']} cores, {m['date']}"
        for r in doc["rows"]:
            u = f" {r['unit']}" if r["unit"] else ""
            ricl, floor = r["ricl"], r["floor"]
            lines.append(f"| {r['item']} | {r['what']} | {_num(ricl['median'])}{u} ({_num(ricl['min'])}–"
                         f"{_num(ricl['max'])}, n = {ricl['repeats']}) | {r['floor_is']}: {_num(floor['median'])}{u} | "
                         f"{r['ratio']:.2f} | {r['goal'] or '-'} | {where} |")
    cpus = sorted({d["machine"]["cpu"] for d in docs.values()})
    return "\n".join(lines) + f"\n\nMeasured on: {'; '.join(cpus)} (medians, min–max, n repeats or calls).\n"


def render(readme: str, body: str) -> str:
    head, rest = readme.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{body}{END}{tail}"


def main(argv: list[str]) -> int:
    text = README.read_text()
    new = render(text, table())
    if "--check" in argv:
        return 0 if new == text else 1
    tmp = README.with_suffix(".md.tmp")
    tmp.write_text(new)
    os.replace(tmp, README)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
