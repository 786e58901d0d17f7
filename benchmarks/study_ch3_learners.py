"""Chapter-3 learners on force fields nobody tuned for: ``python benchmarks/study_ch3_learners.py``.

An accuracy study (not a speed figure, not a test): the five 3.4 scenarios, 56 variants of
ch3-ke110 that change one parameter (16 centres, 10 radii, 10 K_E, 10 Q, 10 R; ``--no-variants``
skips them) and ``--fields`` random fields for each of ``--seeds`` (centre in [-0.3, 0.25] x
[0, 0.5] m, radius 0.15-0.35 m, K_E 5-500 N/m and Q, R 0.3-30, log-uniform), each run exactly
as ``ricl simulate`` runs it (every learner on the same trial, the ground truth theta* seeded
with their results).  ``--round-numbers`` runs instead the 42 variants with round numbers of
docs/deviations.md, as ``ricl simulate NAME --set ...`` strings.  Prints one JSON line per field
with every learner's gap (V_final - V*)/V* and, at the end, how many are within 1 %.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ricl.ocp.errors import NumericalError
from ricl.verify import config, scenarios
from ricl.verify.scenarios import ch3

SCENARIOS = {"ch3-ke110": {}, "ch3-ke300": {"field": {"stiffness": 300.0}},
             "ch3-ke10": {"field": {"stiffness": 10.0}}, "ch3-q100": {"weights": {"Q": 100.0}},
             "ch3-r100": {"weights": {"R": 100.0}}}


def one_at_a_time() -> dict:
    """Variants of ch3-ke110 that change one of field.center (16 shifts of up to 0.15 m),
    field.radius (10, 0.12-0.40 m), field.stiffness (10, 5-2000 N/m), Q and R (10 each, 0.05-100)."""
    out = {}
    c0 = np.array([-0.1, 0.25])
    shifts = [[s, 0.0] for s in (0.05, -0.05, 0.1, -0.1, 0.15, -0.15)] + \
             [[0.0, s] for s in (0.05, -0.05, 0.1, -0.1, 0.15, -0.15)] + \
             [[0.07, 0.07], [-0.07, 0.07], [0.07, -0.07], [-0.07, -0.07]]
    for d in shifts:
        c = (c0 + d).round(3).tolist()
        out[f"center={c}"] = {"field": {"center": c}}
    for r in np.round(np.linspace(0.12, 0.40, 10), 3):
        out[f"radius={r}"] = {"field": {"radius": float(r)}}
    for k in np.round(np.geomspace(5, 2000, 10), 1):
        out[f"stiffness={k}"] = {"field": {"stiffness": float(k)}}
    for w in ("Q", "R"):
        for v in np.round(np.geomspace(0.05, 100, 10), 3):
            out[f"{w}={v}"] = {"weights": {w: float(v)}}
    return out


def random_fields(seed: int, n: int) -> dict:
    rng = np.random.default_rng(seed)
    out = {}
    for i in range(n):
        def log_uniform(lo, hi):
            return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        out[f"field-{seed}-{i}"] = {
            "field": {"center": [float(rng.uniform(-0.3, 0.25)), float(rng.uniform(0.0, 0.5))],
                      "radius": float(rng.uniform(0.15, 0.35)), "stiffness": log_uniform(5, 500)},
            "weights": {"Q": log_uniform(0.3, 30), "R": log_uniform(0.3, 30)}}
    return out


def round_numbers() -> list[tuple[str, list[str]]]:
    """Variants a user would try, as (scenario, --set strings)."""
    ke110 = [["field.center=[0.0, 0.3]"], ["field.center=[-0.2, 0.2]"], ["field.center=[-0.05, 0.2]"],
             ["field.center=[-0.1, 0.3]"], ["field.center=[0.0, 0.25]"], ["field.radius=0.2"], ["field.radius=0.25"],
             ["field.radius=0.3"], ["field.stiffness=50"], ["field.stiffness=200"], ["field.stiffness=500"],
             ["field.stiffness=1000"], ["weights.Q=10"], ["weights.Q=50"], ["weights.R=10"], ["weights.R=50"],
             ["weights.Q=0.1"], ["weights.R=0.1"], ["field.center=[0.0, 0.3]", "field.radius=0.2"],
             ["field.stiffness=300", "weights.Q=10"],
             ["field.center=[-0.15, 0.3]", "field.stiffness=200", "weights.R=3"], ["field.radius=0.3", "weights.Q=5"],
             ["field.center=[0.1, 0.1]"], ["field.center=[-0.3, 0.4]"], ["field.radius=0.15"], ["field.radius=0.35"],
             ["field.stiffness=0"], ["field.stiffness=2000"], ["weights.Q=100"], ["weights.R=5"], ["weights.Q=3"],
             ["trials=15"], ["field.center=[-0.1, 0.2]", "weights.R=2"], ["field.stiffness=150", "field.radius=0.22"]]
    others = [("ch3-ke300", ["field.center=[-0.05, 0.25]"]), ("ch3-ke10", ["field.radius=0.3"]),
              ("ch3-q100", ["field.stiffness=200"]), ("ch3-r100", ["field.stiffness=50"]),
              ("ch3-ke300", ["field.radius=0.2"]), ("ch3-ke10", ["field.center=[0.0, 0.2]"]),
              ("ch3-q100", ["field.center=[-0.2, 0.3]"]), ("ch3-r100", ["weights.R=20"])]
    return [("ch3-ke110", sets) for sets in ke110] + others


def _simulate(name: str, sets: list[str]) -> dict:
    """``ricl simulate NAME --set ...``'s summary."""
    sc = scenarios.get(name)
    return sc.summary(sc.run(sc.resolve(sets)))


def _cases(args) -> dict:
    """case name -> (its parameters, a function returning its ``ricl simulate`` summary)."""
    if args.round_numbers:
        return {f"{name} {' '.join(sets)}": ({"scenario": name, "set": sets},
                                             lambda name=name, sets=sets: _simulate(name, sets))
                for name, sets in round_numbers()}
    cases = {**({} if args.no_scenarios else SCENARIOS), **({} if args.no_variants else one_at_a_time())}
    for seed in args.seeds:
        cases.update(random_fields(seed, args.fields))
    return {name: (over, lambda over=over: ch3.summary(ch3.run(config.merge(ch3.SCHEMA, over))))
            for name, over in cases.items()}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[7])
    ap.add_argument("--fields", type=int, default=15)
    ap.add_argument("--no-scenarios", action="store_true")
    ap.add_argument("--no-variants", action="store_true")
    ap.add_argument("--round-numbers", action="store_true")
    args = ap.parse_args(argv)
    within: dict[str, int] = {}
    counted = 0
    for name, (params, case) in _cases(args).items():
        try:
            s = case()
        except NumericalError as exc:   # e.g. the closed loop diverges for every theta
            print(json.dumps({"case": name, "skipped": str(exc)}), flush=True)
            continue
        counted += 1
        gaps = {k: v["gap"] for k, v in s["learners"].items()}
        for k, g in gaps.items():
            within[k] = within.get(k, 0) + int(g <= 0.01)
        print(json.dumps({"case": name, **params, "V_star": s["V_star"], "theta_star": s["theta_star"],
                          "gaps": gaps, "runs": {k: v["runs"] for k, v in s["learners"].items()}}), flush=True)
    result = {"cases": counted, "within_1_percent": within}
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
