"""Scrambled Sobol and Halton point sets: scipy's points, computed once and loaded from ricl's cache folder by a
later process without importing scipy.stats; a damaged stored file is computed again."""
import os
import subprocess
import sys

import numpy as np
import pytest

from ricl.ocp import sequences


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    monkeypatch.setenv("RICL_CACHE_DIR", str(folder))
    return folder


def _scipy(kind, d, n, seed):
    from scipy.stats import qmc

    return (qmc.Sobol(d, scramble=True, seed=seed) if kind == "sobol" else qmc.Halton(d=d, scramble=True,
                                                                                       seed=seed)).random(n)


@pytest.mark.parametrize("kind", sequences.KINDS)
def test_the_points_are_scipys_computed_and_stored(kind, cache):
    first = sequences.scrambled(kind, 3, 64, 5)
    assert np.array_equal(first, _scipy(kind, 3, 64, 5))
    assert len(list(cache.glob(f"{kind}-d3-n64-seed5-*.npy"))) == 1
    assert np.array_equal(sequences.scrambled(kind, 3, 64, 5), first)
    assert not np.array_equal(sequences.scrambled(kind, 3, 64, 6), first)     # the seed is part of the key


def test_a_later_process_loads_them_without_scipy_stats(cache):
    sequences.scrambled("sobol", 4, 256, 0)
    code = ("import sys; from ricl.ocp.sequences import scrambled; U = scrambled('sobol', 4, 256, 0); "
            "print(U.shape, 'scipy.stats' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ))
    assert r.returncode == 0 and r.stdout.strip() == "(256, 4) False", (r.stdout, r.stderr)


@pytest.mark.parametrize("damage", [b"not an npy file", "shape", "range"])
def test_a_damaged_file_is_computed_again(damage, cache):
    sequences.scrambled("sobol", 2, 32, 1)
    (path,) = cache.glob("sobol-d2-n32-seed1-*.npy")
    if damage == "shape":
        np.save(path, np.zeros((16, 2)))
    elif damage == "range":
        np.save(path, np.full((32, 2), 2.0))
    else:
        path.write_bytes(damage)
    assert np.array_equal(sequences.scrambled("sobol", 2, 32, 1), _scipy("sobol", 2, 32, 1))
    assert np.array_equal(np.load(path), _scipy("sobol", 2, 32, 1))          # and stored again


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError):
        sequences.scrambled("latin", 2, 8, 0)
