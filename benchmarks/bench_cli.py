"""Issue 26, item 4: ``ricl`` start-up, whole processes (``python benchmarks/bench_cli.py``).

Interleaved, 15 rounds: ``ricl check`` on the chapter-5 kinematic gains (the sigma search of (4.33))
and on the chapter-4 dynamic gains, ``ricl lqr`` on ch2-mds (with slycot when installed, and with
scipy's CARE, slycot hidden), each against a bare interpreter (``python -c pass``) and against the
imports alone that the command cannot avoid (numpy and casadi; numpy and scipy.linalg for lqr without
slycot).  Goal: <= 0.3 s for ``check`` and ``lqr``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import timing

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 15


def _ricl(*args: str, hide_slycot: bool = False) -> list[str]:
    pre = "import sys; sys.modules['slycot'] = None; " if hide_slycot else "import sys; "
    return [sys.executable, "-c", pre + f"from ricl.verify.cli import main; sys.exit(main({list(args)!r}))"]


def _run(cmd: list[str]):
    return lambda: subprocess.run(cmd, check=False, capture_output=True)


def main() -> dict:
    from ricl.verify import scenarios

    cfg = scenarios.get("ch2-mds").parameters()
    lines = []
    for table, values in cfg.items():
        if isinstance(values, dict):
            lines.append(f"[{table}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in values.items() if v is not None]
    with tempfile.TemporaryDirectory() as tmp:
        lqr = os.path.join(tmp, "ch2-mds.toml")
        Path(lqr).write_text("\n".join(lines) + "\n")
        gains = ROOT / "examples" / "gains"
        cmds = {
            "bare": [sys.executable, "-c", "pass"],
            "numpy+casadi": [sys.executable, "-c", "import numpy, casadi"],
            "numpy+scipy.linalg": [sys.executable, "-c", "import numpy, scipy.linalg"],
            "check ch5": _ricl("check", str(gains / "ch5-blf-kinematic.toml"), "--json"),
            "check ch4": _ricl("check", str(gains / "ch4-robust-dynamic.toml"), "--json"),
            "lqr": _ricl("lqr", lqr, "--json"),
            "lqr scipy": _ricl("lqr", lqr, "--json", hide_slycot=True),
        }
        s = timing.interleaved({k: _run(c) for k, c in cmds.items()}, REPEATS)
    goal = "<= 0.3 s"
    rows = [timing.row("4", "ricl check ch5-blf-kinematic", s["check ch5"], s["bare"], "bare interpreter", goal=goal),
            timing.row("4", "ricl check ch5-blf-kinematic", s["check ch5"], s["numpy+casadi"], "import numpy, casadi"),
            timing.row("4", "ricl check ch4-robust-dynamic", s["check ch4"], s["bare"], "bare interpreter", goal=goal),
            timing.row("4", "ricl lqr ch2-mds (slycot)", s["lqr"], s["bare"], "bare interpreter", goal=goal),
            timing.row("4", "ricl lqr ch2-mds (scipy)", s["lqr scipy"], s["numpy+scipy.linalg"],
                       "import numpy, scipy.linalg", goal=goal)]
    return timing.emit("cli", rows)


if __name__ == "__main__":
    main()
