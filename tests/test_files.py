"""Files written for the user (``--out`` traces, JSON results, figures) appear whole, with the permissions of a
new file (0o666 less the umask) or of the file they replace, and a failed write leaves the old file as it was."""
import json
import os
import stat

import pytest

from ricl.ocp import files
from ricl.verify.cli import main


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    files._new_file_mode.cache_clear()
    yield
    os.umask(old)
    files._new_file_mode.cache_clear()


def _mode(p) -> int:
    return stat.S_IMODE(os.stat(p).st_mode)


def _write_trace(path):
    args = ["simulate", "ch4-tracking-kanayama", "--set", "horizon=0.2", "--out", str(path), "--force", "--json"]
    assert main(args) == 0


def _write_json(path):
    from ricl.verify.cli import _write_json

    _write_json(str(path), {"a": 1})


def _write_figure(path):
    from matplotlib.figure import Figure

    from ricl.verify.figures.plotting import save

    fig = Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    save(fig, path)


WRITERS = {"trace.csv": _write_trace, "trace.npz": _write_trace, "out.json": _write_json, "fig.png": _write_figure}


@pytest.mark.parametrize("name", list(WRITERS))
def test_a_new_file_gets_the_permissions_of_a_new_file(name, tmp_path, umask_022, capsys):
    WRITERS[name](tmp_path / name)
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written in ([name], [name, f"{name}.columns.json"])     # no temporary file left beside it
    assert all(_mode(tmp_path / p) == 0o644 for p in written)


@pytest.mark.parametrize("name", list(WRITERS))
def test_a_replaced_file_keeps_its_permissions(name, tmp_path, umask_022, capsys):
    path = tmp_path / name
    WRITERS[name](path)             # a file of ricl's own: the CLI refuses to replace any other
    os.chmod(path, 0o640)
    before = os.stat(path).st_ino
    WRITERS[name](path)
    assert _mode(path) == 0o640 and os.stat(path).st_ino != before      # a new file, renamed over the old


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "kept.json"
    path.write_text(json.dumps({"old": True}))
    with pytest.raises(RuntimeError), files.replaced(path) as fh:
        fh.write("{half")
        raise RuntimeError("interrupted")
    assert json.loads(path.read_text()) == {"old": True} and len(list(tmp_path.iterdir())) == 1


