"""The CLI on random input: every answer is an exit code 0, 1 or 2, never an uncaught exception.

Seeded random ``--set`` values (numbers good and bad, strings, lists, tables, booleans) on the
real keys of ``ricl check`` (thesis gain files), ``ricl lqr``/``ricl adp`` and a short
``ricl simulate``, and random top-level TOML documents; keys that set a run's length (horizon,
dt, trials, ...) are left alone so that a valid draw stays a short run.
"""

import numpy as np
import pytest
from test_cli import MDS

from ricl.verify import config, scenarios
from ricl.verify.cli import main

GAINS = ["ch3-adaptive-impedance", "ch4-saturated-kinematic", "ch4-robust-dynamic", "ch5-blf-kinematic",
         "ch5-neural-dynamic", "broken-impedance"]
LENGTH = {"horizon", "dt", "every", "trials", "explore_time", "interval", "max_iter", "samples", "nodes", "duration",
          "grid", "alpha_values"}


def random_value(rng, depth=0):
    kind = rng.integers(0, 9 if depth < 2 else 6)
    if kind == 0:
        return str(rng.choice(["nan", "inf", "-inf", "0", "-1", "1e300", "-1e-300", "3"]))
    if kind == 1:
        return f"{rng.normal() * 10.0 ** rng.integers(-3, 4):.6g}"
    if kind == 2:
        return str(int(rng.integers(-5, 6)))
    if kind == 3:
        return str(rng.choice(['"text"', "true", "false", '""', "nonsense", "[]", "{}"]))
    if kind == 4:
        return f"{rng.uniform(0.01, 2.0):.4g}"
    if kind == 5:
        return str(rng.choice(["[1.0, -0.3]", "[[1, 0], [0, 1]]", "[[1, 2], [3, 4], [5, 6]]", "[0.0, 0.0, 0.0]"]))
    items = [random_value(rng, depth + 1) for _ in range(rng.integers(0, 4))]
    if kind in (6, 7):
        return "[" + ", ".join(items) + "]"
    return "{" + ", ".join(f"k{i} = {v}" for i, v in enumerate(items)) + "}"


def leaf_keys(tree, prefix=""):
    if isinstance(tree, dict):
        out = []
        for k, v in tree.items():
            out += leaf_keys(v, f"{prefix}{k}.") if isinstance(v, dict) and v else [f"{prefix}{k}"]
        return out
    return [prefix.rstrip(".")]


def sets(rng, keys, n):
    keys = [k for k in keys if not LENGTH & set(k.split("."))]
    keys += ["unknown_key", f"{rng.choice(keys)}.deeper"]
    return [arg for _ in range(n) for arg in ("--set", f"{rng.choice(keys)}={random_value(rng)}")]


def run(argv) -> int:
    code = main(argv)
    assert code in (0, 1, 2)
    return code


@pytest.mark.parametrize("seed", range(30))
def test_check_on_random_gains(seed, capsys):
    rng = np.random.default_rng(seed)
    name = GAINS[seed % len(GAINS)]
    path = f"examples/gains/{name}.toml"
    keys = leaf_keys(config.load(path))
    run(["check", path, *sets(rng, keys, int(rng.integers(1, 4)))])


@pytest.mark.parametrize("seed", range(30))
def test_lqr_and_adp_on_random_sets(seed, tmp_path, capsys):
    rng = np.random.default_rng(100 + seed)
    p = tmp_path / "env.toml"
    p.write_text(MDS)
    keys = ["environment.kind", "environment.M", "environment.C", "environment.G", "reference.U", "reference.V",
            "reference.z0", "weights.Q1", "weights.Q2", "weights.R", "adp.K0", "adp.exploration_scale",
            "adp.noise_std", "adp.tol", "adp.seed"]
    command = "lqr" if seed % 2 else "adp"
    run([command, str(p), "--json", *sets(rng, keys, int(rng.integers(1, 4)))])


@pytest.mark.parametrize("seed", range(20))
def test_random_toml_documents(seed, tmp_path, capsys):
    rng = np.random.default_rng(200 + seed)
    lines = [f"{rng.choice(['controller', 'environment', 'gains', 'x', 'reference'])} = {random_value(rng)}"
             for _ in range(rng.integers(0, 4))]
    p = tmp_path / "random.toml"
    p.write_text("\n".join(lines) + "\n")
    run([str(rng.choice(["check", "lqr", "adp"])), str(p)])


SHORT = ["ch4-tracking", "ch5-kobuki", "cbf-keepout", "ch4-keepout-a05", "cbf-crowd", "ch2-mds"]


@pytest.mark.parametrize("seed", range(18))
def test_short_simulations_on_random_sets(seed, capsys):
    rng = np.random.default_rng(300 + seed)
    name = SHORT[seed % len(SHORT)]
    keys = leaf_keys(scenarios.get(name).parameters())
    run(["simulate", name, "--set", "horizon=0.05", *sets(rng, keys, 1)])
