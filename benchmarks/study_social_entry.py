"""How often each law lets the robot into a zone: ``python benchmarks/study_social_entry.py [SAMPLES]``.

Sweeps the social scenarios over their ``SWEEP_VARY`` (four starts, |v_c| <= U(0.2, 0.35) m/s,
|omega_c| <= U(0.1, 0.3) rad/s) and counts, per law, the samples whose robot entered a zone and the
deepest entry: the thesis's least-squares (4.30) (claim ``ch4.robot-keepout``), Kanayama's law inside
the saturation (``ricl.social-saturated-keepout``) and Kanayama's law guarded by the CBF filter
(``ricl.social-guard-keepout``), all on the same social reference (4.17), which itself stays out
(``ch4.reference-keepout``). An accuracy study, not a speed figure; a few minutes on two workers.
"""

from __future__ import annotations

import sys

from ricl.verify import scenarios, sweep

SCENARIOS = ("ch4-keepout-a1", "ch4-keepout-a2", "ch4-follow")
LAWS = {"ch4.reference-keepout": "social reference (4.17)", "ch4.robot-keepout": "thesis: least-squares (4.30)",
        "ricl.social-saturated-keepout": "ricl: Kanayama inside the saturation",
        "ricl.social-guard-keepout": "ricl: Kanayama + CBF guard"}


def main(samples: int = 40, workers: int = 2) -> list[dict]:
    rows = []
    for name in SCENARIOS:
        spec = sweep.SweepSpec(name, dict(scenarios.get(name).sweep_vary()), samples, seed=0)
        agg = sweep.run(spec, workers=workers)
        for cid, law in LAWS.items():
            c = agg["claims"].get(cid)
            if c is None:
                continue
            rows.append({"scenario": name, "law": law, "entered": c["violated"], "of": c["holds"] + c["violated"],
                         "deepest": max(0.0, -c["worst_margin"]), "errors": len(agg["errors"])})
    return rows


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    print("| scenario | law | entered a zone | deepest [m] |\n|---|---|---|---|")
    for r in main(n):
        deepest = f"{r['deepest']:.3f}" if r["entered"] else "-"
        refused = f" ({r['errors']} samples refused)" if r["errors"] else ""
        print(f"| {r['scenario']} | {r['law']} | {r['entered']} of {r['of']}{refused} | {deepest} |")
