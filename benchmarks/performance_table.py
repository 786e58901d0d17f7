"""The README's performance table, generated from the benchmarks' stored results.

``python benchmarks/performance_table.py`` reads ``benchmarks/results/*.json`` (written by ``bench_care.py``,
``bench_step.py``, ``bench_cli.py``, ``bench_scenario.py``, ``bench_cbf.py``, ``bench_ch5.py``, ``bench_sweep.py``,
``bench_report.py``, ``bench_crowd.py`` and ``bench_adp_noise.py`` through ``timing.emit``) and rewrites the block
between the README's ``<!-- performance:begin -->`` and ``<!-- performance:end -->`` lines (to a temporary file,
then renamed), and every inline figure ``<!-- figure:NAME -->...<!-- /figure -->`` in the README's prose
(:data:`FIGURES`: the set-up lines' times, a sweep's time per sample). ``--check`` only reports whether the README
is current (exit 1 if not); the test suite runs it, so no figure in that block or in those markers is typed by
hand.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
README = HERE.parent / "README.md"
BEGIN, END = "<!-- performance:begin -->", "<!-- performance:end -->"
ORDER = ("newcomer", "scenario", "ch5", "step", "mujoco", "filter", "crowd", "cli", "care", "report", "sweep",
         "adp_noise")
FIGURE = re.compile(r"<!-- figure:([\w.-]+) -->(.*?)<!-- /figure -->", re.S)


def _minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} minutes"


def _per_sample(row: dict, side: str) -> float:
    """Seconds a sample of a sweep row ("..., 40 samples, ...")."""
    return row[side]["median"] / int(re.search(r"(\d+) samples", row["what"]).group(1))


#: inline figure name -> (benchmark, row index, its text from the row)
FIGURES = {
    "line1": ("newcomer", 0, lambda r: _minutes(r["ricl"]["median"])),
    "line1-warm": ("newcomer", 0, lambda r: _minutes(r["floor"]["median"])),
    "line2": ("newcomer", 2, lambda r: _minutes(r["ricl"]["median"])),
    "tests": ("newcomer", 2, lambda r: _minutes(r["floor"]["median"])),
    "falsify": ("newcomer", 3, lambda r: _minutes(r["ricl"]["median"])),
    "sweep-sample": ("sweep", 0, lambda r: f"{_per_sample(r, 'ricl'):.2f} s"),
    "sweep-sample-serial": ("sweep", 0, lambda r: f"{_per_sample(r, 'floor'):.2f} s"),
    "sweep-1000": ("sweep", 0, lambda r: _minutes(1000 * _per_sample(r, "ricl"))),
    "date-newcomer": ("newcomer", 0, None),
}


def figures(readme: str, results: Path = HERE / "results") -> str:
    """``readme`` with every inline figure's text from the stored results."""
    docs = {p.stem: json.loads(p.read_text()) for p in sorted(results.glob("*.json"))}

    def text(m: re.Match) -> str:
        bench, k, fn = FIGURES[m.group(1)]
        doc = docs[bench]
        value = doc["machine"]["date"] if fn is None else fn(doc["rows"][k])
        return f"<!-- figure:{m.group(1)} -->{value}<!-- /figure -->"

    return FIGURE.sub(text, readme)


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
    new = figures(render(text, table()))
    if "--check" in argv:
        return 0 if new == text else 1
    tmp = README.with_suffix(".md.tmp")
    tmp.write_text(new)
    os.replace(tmp, README)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
