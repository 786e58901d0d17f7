"""``ricl report``: run scenarios, evaluate their claims, write Markdown + PNG + JSON.

Layout of the output folder::

    index.md       front page: every thesis claim in words with its verdicts, the thesis's printed numbers
                   beside ricl's, every claim evaluation
    index.html     the same report as one self-contained page (figures embedded): the page a person reads
    deviations.md  docs/deviations.md and learners.md as shipped with ricl, and each as a page (.html) that
    learners.md    the front page's "explained in" links point into
    report.json    everything below, machine-readable
    <scenario>/    summary.json, claims.json, gains.json, one PNG per figure, README.md
    .ricl-report   the list of files ricl wrote (so that a later report may replace them, and only them)

The report is written into a temporary folder beside ``out`` and moved into place when complete, so
a report is either whole or absent; ``out`` must be new, empty, or a ricl report whose files are all
listed in its ``.ricl-report`` (a folder holding anything else is refused, nothing in it is touched).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

from ricl.ocp.errors import InputError, MissingDependency
from ricl.verify import gain_check, ledger, printed, tune
from ricl.verify.claims import counts
from ricl.verify.jsonout import dumps, plain
from ricl.verify.progress import Progress
from ricl.verify.report import front


def _versions() -> dict:
    import importlib.metadata as md

    import casadi
    import matplotlib
    import numpy
    import osqp
    import scipy

    from ricl import __version__

    def installed(name: str) -> str:
        try:
            return md.version(name)
        except md.PackageNotFoundError:
            return "not installed"

    return {"ricl": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "casadi": casadi.__version__, "osqp": getattr(osqp, "__version__", "?"),
            "control": installed("control"), "mujoco": installed("mujoco"), "matplotlib": matplotlib.__version__}


def _git_revision() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain"], capture_output=True, text=True,
                               cwd=Path(__file__).resolve().parent, timeout=5).stdout.strip()
        return (out.stdout.strip() or "unknown") + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _md_table(verdicts: list[dict], scenario: str | None = None) -> list[str]:
    head = "| " + ("scenario | " if scenario is None else "") + "claim | kind | equations | verdict | margin | detail |"
    cols = head.count("|") - 1
    lines = [head, "|" + "---|" * cols]
    for v in verdicts:
        margin = "-" if v["margin"] is None else f"{v['margin']:.3g}"
        files = [c["file"] if scenario is None else c["file"].split("/", 1)[1]
                 for c in v.get("certificates", ()) if "file" in c]
        links = (" " + " and ".join(f"[certificate]({f})" for f in files)) if files else ""
        row = ([v["scenario"]] if scenario is None else []) + [
            f"`{v['id']}`", v["kind"], v["equations"], f"**{v['verdict']}**", margin,
            v["detail"].replace("|", "\\|") + links]
        lines.append("| " + " | ".join(row) + " |")
    return lines


def _printed_table(rows: list[dict], scenario: str | None = None) -> list[str]:
    head = "| " + ("scenario | " if scenario is None else "") + "quantity | thesis (section) | ricl |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append("| " + (f"{r['scenario']} | " if scenario is None else "") +
                     f"{r['quantity']} | {r['thesis']} ({r['where']}) | {r['ricl']} |")
    return lines


def _gain_table(checks: list[dict]) -> list[str]:
    lines = ["| controller | condition | equations | pass | margin | detail |", "|---|---|---|---|---|---|"]
    for ch in checks:
        for c in ch["conditions"]:
            margin = "-" if c["margin"] is None else f"{c['margin']:.3g}"
            verdict = {"FAIL": "**FAIL**"}.get(gain_check.label(c), gain_check.label(c))
            detail = c["detail"].replace("|", "\\|")
            lines.append(f"| {ch['controller']} | `{c['id']}` | {c['equations']} | {verdict} | {margin} | {detail} |")
    for ch in checks:
        if "nearest_passing" in ch:
            lines += ["", tune.nearest_line(ch["controller"], ch["nearest_passing"])]
    return lines



def thesis_summary(claims: list[dict]) -> list[dict]:
    """One row per claim id: its statement, equations, how many scenarios gave each verdict, and the entries of
    deviations.md that explain it (``explained``: [(entry, href in the report)])."""
    from ricl.verify.report import deviations

    doc = deviations.text()
    rows: dict[str, dict] = {}
    for v in claims:
        r = rows.setdefault(v["id"], {"id": v["id"], "statement": v.get("statement", ""), "equations": v["equations"],
                                      "kind": v["kind"], "holds": 0, "violated": 0, "precondition-failed": 0,
                                      "scenarios_violated": [], "explained": deviations.links(v["id"], doc)})
        r[v["verdict"]] += 1
        if v["verdict"] == "violated":
            r["scenarios_violated"].append(v["scenario"])
    return list(rows.values())


def _robustness(sc, samples: int) -> dict | None:
    """``ricl sweep`` of the scenario's default varied keys (its ``SWEEP_VARY``), or None."""
    from ricl.verify import sweep

    vary = sc.sweep_vary()
    if not vary:
        return None
    return sweep.run(sweep.SweepSpec(sc.name, dict(vary), samples, seed=0))


def _robust_table(agg: dict) -> list[str]:
    lines = [f"{agg['samples']} samples (seed {agg['seed']}) of " + ", ".join(f"`{k}` ~ {v}" for k, v in
                                                                             agg["vary"].items()) + ":", "",
             "| claim | holds | violated | precondition failed | worst margin | reproduce the worst |",
             "|---|---|---|---|---|---|"]
    for cid, c in agg["claims"].items():
        w = f"`{c['worst'][0]['command']}`" if c["worst"] else "-"
        wm = "-" if c["worst_margin"] is None else f"{c['worst_margin']:.3g}"
        lines.append(f"| `{cid}` | {c['holds']} | {c['violated']} | {c['precondition_failed']} | {wm} | {w} |")
    if agg["errors"]:
        lines += ["", f"{len(agg['errors'])} samples were refused or failed, e.g. `{agg['errors'][0]['command']}`: "
                  f"{agg['errors'][0]['error']}"]
    return lines


def _caption_md(c: dict) -> str:
    return f"*{c['title']}* ({c['thesis']}). {c['look']}"


def _scenario(name: str, out: Path, sweep_samples: int, certify: dict | None = None) -> dict:
    """Run one scenario, verify it, write its folder (figures, JSON, README.md); its index entry.  With
    ``certify`` (the certifier's options) the region claims' inequalities are also put to the certifier and each
    certificate is written beside the scenario (``<claim id>-<k>.certificate.json``)."""
    from ricl.verify import scenarios
    from ricl.verify.figures.plotting import save

    sc = scenarios.get(name)
    t0 = time.perf_counter()
    cfg = sc.resolve()
    result = sc.run(cfg)
    summary = sc.summary(result)
    folder = out / name
    folder.mkdir(exist_ok=True)
    evaluated = sc.claims(result, certify=certify)
    for v in evaluated:
        for k, entry in enumerate(v.certificates):
            cert, path = entry.pop("certificate"), folder / f"{v.id}-{k + 1}.certificate.json"
            if cert.settled:
                cert.save(path)
                entry["file"] = f"{name}/{path.name}"
    verdicts = [dict(v.as_dict(), scenario=name) for v in evaluated]
    checks = []
    for doc in sc.gain_documents(cfg):
        ch = gain_check.check(doc)
        if any(not c["holds"] for c in ch["conditions"] if c["kind"] in ("required", "finding")):
            ch["nearest_passing"] = tune.nearest_passing(doc)   # what the gains would have needed (ricl tune)
        checks.append(ch)
    robust = _robustness(sc, sweep_samples) if sweep_samples > 0 else None
    numbers = printed.rows(name, result, summary)
    figs, captions = [], []
    for fig_name in sc.figures():
        fig = sc.draw(result, fig_name)
        if fig is None:            # a figure of a part this run does not have (e.g. a filter that is off)
            continue
        save(fig, folder / f"{fig_name}.png")
        figs.append(f"{fig_name}.png")
        captions.append(sc.caption(fig_name))
    wall = time.perf_counter() - t0
    (folder / "summary.json").write_text(dumps(summary))
    (folder / "claims.json").write_text(dumps(verdicts))
    (folder / "parameters.json").write_text(dumps(cfg))
    (folder / "gains.json").write_text(dumps(checks))
    md = [f"# {name}", "", sc.description, "", "## Claims", "", *_md_table(verdicts, name), "",
          "## Gain check (`ricl check` of this scenario's gains)", "",
          *(_gain_table(checks) if checks else ["(no closed-form gain conditions for this scenario)"]), "",
          *(["## The thesis's printed numbers beside ricl's", "", *_printed_table(numbers, name), ""]
            if numbers else []),
          "## Summary", "", "```json", dumps(summary), "```", "", "## Figures", ""]
    md += [line for f, c in zip(figs, captions, strict=True) for line in (f"![{f}]({f})", "", _caption_md(c), "")]
    if robust is not None:
        md += ["", "## Robustness (`ricl report --sweep`)", "", *_robust_table(robust)]
    md += ["", "## Parameters", "", "```json", dumps(cfg), "```", ""]
    (folder / "README.md").write_text("\n".join(md))
    return plain({"name": name, "chapter": sc.chapter, "description": sc.description, "claims": verdicts,
                  "summary": summary, "printed": numbers, "figures": [f"{name}/{f}" for f in figs],
                  "captions": captions,
                  "parameters": cfg,
                  "gain_checks": checks, "robustness": robust, "wall_time_s": wall})


def _attempt(name: str, out: Path, sweep_samples: int, certify: dict | None = None) -> dict:
    """:func:`_scenario`'s entry, or ``{"name", "not_run": {"reason", "commands"}}`` when a package it needs is
    not installed: the other scenarios' work is kept and the report still written."""
    try:
        return _scenario(name, out, sweep_samples, certify)
    except MissingDependency as e:
        shutil.rmtree(out / name, ignore_errors=True)
        return {"name": name, "not_run": {"package": e.package, "reason": str(e), "commands": e.commands}}


def write(names: list[str], out: str | Path, progress=None, sweep_samples: int = 0, workers: int | None = None,
          certify: dict | None = None) -> dict:
    """Run ``names`` and write the report to ``out``; returns the index (also report.json).
    ``sweep_samples`` > 0 adds a robustness section (:func:`_robustness`) per scenario; ``certify`` (the
    certifier's options, :data:`ricl.verify.region.CERTIFY`) puts each region claim's inequality to the
    certifier (:func:`_scenario`).
    ``workers`` processes run the scenarios side by side (default: 2 where the machine has two
    cores or more, 1 with a sweep, which brings its own workers); the report does not depend on it."""
    final = Path(out)
    check_destination(final)
    try:   # the report is written beside its destination, then moved into place
        final.parent.mkdir(parents=True, exist_ok=True)
        out = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".partial", dir=final.parent))
    except OSError as exc:
        raise InputError("--out", f"cannot write a folder in {final.parent}: {exc.strerror or exc}") from None
    try:
        (out / WRITER).write_text(_process_identity(os.getpid()))   # inside the try: a failure removes the folder
        for old in abandoned(final):
            warnings.warn(f"{old} holds the unfinished report of an earlier run that was stopped (interrupted or "
                          "killed); ricl does not use it: look inside for its finished scenarios, or remove it",
                          RuntimeWarning, stacklevel=2)
        index = _write(names, out, final, progress, sweep_samples, workers, certify)
        (out / WRITER).unlink()
        (out / MANIFEST).write_text(json.dumps({"ricl-report": 2, "files": {
            str(p.relative_to(out)): _digest(p) for p in sorted(out.rglob("*")) if p.is_file() and p.name != MANIFEST}},
            indent=1))
        index["kept"] = _install(out, final)
    except KeyboardInterrupt:
        kept = sorted(p.name for p in out.iterdir() if p.is_dir())
        raise KeyboardInterrupt(f"the report was not written; the {len(kept)} finished scenario folders are in "
                                f"{out}") from None
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        raise
    return index


#: the file listing what ricl wrote in a report folder
MANIFEST = ".ricl-report"
#: the file naming the process that writes a report's ``.partial`` folder (removed before the report is installed)
WRITER = ".ricl-writer"


def _process_identity(pid: int) -> str:
    """``pid`` and its start time (Linux's /proc; "-" elsewhere): a pid the system reuses for another process is not
    taken for the writer."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return f"{pid} {fh.read().rsplit(')', 1)[1].split()[19]}"   # field 22, after the command's name
    except (OSError, IndexError):
        return f"{pid} -"


def _alive(identity: str) -> bool:
    """The process of ``identity`` (:func:`_process_identity`) is still running."""
    pid, start = identity.split()
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # the pid is in use by another user's process: its start time says whose
        pass
    return start == "-" or _process_identity(int(pid)) == identity


def abandoned(final: Path) -> list[Path]:
    """The ``.partial`` folders of earlier reports to ``final`` whose writer is gone (a run killed before it could
    remove its folder); a folder without a readable writer record is not judged (an older ricl's, or one being
    made)."""
    import glob

    out = []
    for folder in sorted(final.parent.glob(f".{glob.escape(final.name)}.*.partial")):
        try:
            identity = (folder / WRITER).read_text(encoding="ascii").strip()
            gone = not _alive(identity)
        except (OSError, ValueError, OverflowError, UnicodeDecodeError):   # no record, or not one ricl wrote
            continue
        if gone:
            out.append(folder)
    return out


def check_destination(out: Path) -> None:
    """Refuse an ``out`` that is a file, or a non-empty folder holding anything but a ricl report's files (a file,
    folder, link or pipe its manifest does not account for)."""
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return
    listed = _listed(out)
    if listed is None:   # the manifest first: a folder that is no report is refused without walking it
        raise InputError("--out", f"{out} is not empty and not a ricl report (no {MANIFEST}); give a new or empty "
                         "folder")
    extra = foreign(out, listed)
    if extra:
        raise InputError("--out", f"{out} holds entries ricl did not write (e.g. {extra[0]}); move them, or give "
                         "another folder")


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _listed(folder: Path) -> dict | None:
    """{file: its SHA-256 as ricl wrote it} of the manifest of the report in ``folder`` (None: no readable manifest;
    a manifest of before the digests: each None)."""
    try:
        files = json.loads((folder / MANIFEST).read_text())["files"]
        if isinstance(files, dict):
            return {str(f): str(d) for f, d in files.items()}
        return dict.fromkeys((str(f) for f in files), None)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return None


def _ours(path: Path, digest: str | None) -> bool:
    """``path`` is a regular file as ricl wrote it (its digest unchanged, where the manifest has one)."""
    return path.is_file() and not path.is_symlink() and (digest is None or _digest(path) == digest)


def foreign(folder: Path, listed: dict) -> list[str]:
    """The entries of ``folder`` that ricl did not write, by relative path: a file the manifest ``listed`` does not
    name or whose content changed since, anything not a regular file (a link, a pipe), a folder that holds none of
    the listed files (not walked into: it is the user's whole)."""
    needed = {str(Path(f).parent) for f in listed}
    needed |= {str(p) for f in needed for p in Path(f).parents}
    out = []
    for root, dirs, files in os.walk(folder):   # links to folders are not followed: they are listed as entries
        rel = Path(root).relative_to(folder)
        for d in list(dirs):
            r = str(rel / d)
            if (Path(root) / d).is_symlink() or r not in needed:
                out.append(r)
                dirs.remove(d)
        for f in files:
            r, p = str(rel / f), Path(root) / f
            if r == MANIFEST and rel == Path("."):
                continue
            if r not in listed or not _ours(p, listed[r]):
                out.append(r)
    return sorted(out)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _install(new: Path, final: Path) -> list[str]:
    """Move the complete report ``new`` to ``final``, replacing an earlier report there; it gets the permissions
    of a new folder under the user's umask (the temporary folder was private while incomplete).  Of the earlier
    report only what its manifest lists is removed: an entry put there while this one ran (or one the start's
    check let pass) moves into the new folder, or, where the new report has that name, stays in a folder
    ``<out>.kept-N`` beside it.  Returns what was kept and where."""
    os.chmod(new, 0o777 & ~_umask())
    if not (final.exists() and any(final.iterdir())):
        if final.exists():
            os.rmdir(final)
        os.rename(new, final)
        return []
    old = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".old", dir=final.parent))
    os.rmdir(old)
    os.rename(final, old)
    os.rename(new, final)
    listed = _listed(old) or {}
    kept = foreign(old, listed)
    for f in sorted(set(listed) - set(kept)):      # ricl's own files, then its emptied folders
        if _ours(old / f, None):
            (old / f).unlink()
    (old / MANIFEST).unlink(missing_ok=True)
    said, clash = [], False
    for r in kept:
        src, dst = old / r, final / r
        if os.path.lexists(dst) or not dst.parent.is_dir():
            clash = True
            continue
        os.rename(src, dst)
        said.append(f"{r} (kept in {final})")
    ours = {p for f in listed for p in Path(f).parents if str(p) != "."}
    for d in sorted(ours, key=lambda p: -len(p.parts)):   # ricl's folders, deepest first, where now empty
        if (old / d).is_dir() and not (old / d).is_symlink() and not any((old / d).iterdir()):
            (old / d).rmdir()
    if clash or any(old.iterdir()):
        n = 1
        while os.path.lexists(final.with_name(f"{final.name}.kept-{n}")):
            n += 1
        to = final.with_name(f"{final.name}.kept-{n}")
        os.rename(old, to)
        said += [f"{r} (kept in {to}: the new report has that name)" for r in kept if os.path.lexists(to / r)]
    else:
        old.rmdir()
    return said


def _quoted(index: dict, entries: list[dict]) -> dict[str, str]:
    """The documents the report carries (deviations.md, learners.md) with the figures they quote from a report
    set from this run (:func:`ricl.verify.report.deviations.fill`); ``index["quoted"]`` records, per document,
    how many it quotes, those that differ from the shipped text and those this run does not hold."""
    from ricl.verify.report import deviations

    docs, index["quoted"] = {}, {}
    for doc in deviations.PAGES:
        shipped = deviations.text(f"{doc}.md")
        docs[doc], changed, missing = deviations.fill(shipped, {**index, "scenarios": entries})
        index["quoted"][f"{doc}.md"] = {"figures": len(deviations.MARK.findall(shipped)), "not_in_report": missing,
                                        "differ": [{"source": a, "shipped": b, "this_run": c} for a, b, c in changed]}
    return docs


def _write(names: list[str], out: Path, final: Path, progress, sweep_samples: int, workers: int | None,
           certify: dict | None) -> dict:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    t_start = time.perf_counter()
    if workers is None:
        workers = 1 if sweep_samples > 0 else min(2, os.cpu_count() or 1)
    done: dict[str, dict] = {}
    pace = Progress(len(names), "scenarios", None)

    def finished(entry: dict) -> None:
        done[entry["name"]] = entry
        pace.update()
        if progress:
            if "not_run" in entry:
                what = f"not run: {entry['not_run']['reason']}"
            else:
                bad = sum(v["verdict"] == "violated" for v in entry["claims"])
                what = f"{entry['wall_time_s']:.1f} s, {len(entry['claims'])} claims, {bad} violated"
            print(f"[{len(done)}/{len(names)}] {entry['name']}: {what} ({pace.pace()})", file=progress, flush=True)

    if workers <= 1 or len(names) <= 1:
        for name in names:
            finished(_attempt(name, out, sweep_samples, certify))
    else:
        from ricl.verify.workers import die_with_parent

        with ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
            for fut in as_completed([pool.submit(_attempt, name, out, sweep_samples, certify) for name in names]):
                finished(fut.result())
    entries = [done[name] for name in names if "not_run" not in done[name]]
    not_run = [{"name": name, **done[name]["not_run"]} for name in names if "not_run" in done[name]]
    all_claims = [v for e in entries for v in e["claims"]]
    by_kind = counts(all_claims)
    totals = by_kind["thesis"]
    repro = {"versions": _versions(), "git_revision": _git_revision(),
             "wall_time_s": time.perf_counter() - t_start,
             "scenarios": {e["name"]: {"seed": e["summary"].get("seed"), "dt": e["summary"].get("dt")}
                           for e in entries}}
    statements, causes = ledger.build(entries)
    index = {"path": str(final / "index.md"), "statements": statements, "statement_counts": ledger.counts(statements),
             "root_causes": causes, "totals": totals, "totals_by_kind": by_kind, "not_run": not_run}
    docs = _quoted(index, entries)
    md = ["# ricl verification report", "", *front.lines({**index, "scenarios": entries}), "",
          "Violated and precondition-failed claims are explained in [deviations.md](deviations.md) (a copy of "
          "ricl's `docs/deviations.md`, also as deviations.html).", "", "## The thesis's statements", "",
          "Each statement once, whatever the number of runs and claims that evaluate it (`report.json`: "
          "`statements`, `root_causes`).", "", "| " + " | ".join(front.STATEMENT_HEAD) + " |",
          "|" + "---|" * len(front.STATEMENT_HEAD),
          *("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in front.statement_rows(statements)),
          "", "## Root causes: the defects of the thesis's text", "",
          "| defect | equations | what the text says | what it breaks | statements it explains | findings that show "
          "it |",
          "|---|---|---|---|---|---|",
          *(f"| `{d['id']}` | {d['equations']} | {d['text']} | {d['breaks']} | {', '.join(d['explains']) or '-'} | "
            f"{', '.join(d['findings']) or '-'} |" for d in causes), "", "## The claims evaluated", "",
          "| claim | kind | what it asserts | equations | holds | violated | precondition failed | violated in | "
          "explained in |", "|---|---|---|---|---|---|---|---|---|"]
    summary_rows = thesis_summary(all_claims)
    md += [f"| `{r['id']}` | {r['kind']} | {r['statement']} | {r['equations']} | {r['holds']} | {r['violated']} | "
           f"{r['precondition-failed']} | {', '.join(r['scenarios_violated']) or '-'} | "
           f"{'; '.join(n for n, _ in r['explained']) or '-'} |" for r in summary_rows]
    numbers = [dict(row, scenario=e["name"]) for e in entries for row in e["printed"]]
    if numbers:
        md += ["", "## The thesis's printed numbers beside ricl's", "", "For comparison only: no claim tests "
               "against them.", "", *_printed_table(numbers)]
    md += ["", "## Every claim evaluation", "", *_md_table(all_claims), "", "## Scenarios", ""]
    for e in entries:
        md.append(f"- [{e['name']}]({e['name']}/README.md) (chapter {e['chapter']}): {e['description']} "
                  f"({e['wall_time_s']:.1f} s)")
    md += ["", "## Reproducibility", "", "```json", json.dumps(plain(repro), indent=2), "```", ""]
    (out / "index.md").write_text("\n".join(md))
    index.update({"thesis_claims": summary_rows, "scenarios": entries, "reproducibility": repro})
    from ricl.verify.report import deviations
    from ricl.verify.report.html import STYLE, page

    for doc, filled in docs.items():   # the documents the report links to, their figures from this run
        (out / f"{doc}.md").write_text(filled, encoding="utf-8")
        (out / f"{doc}.html").write_text(deviations.page(doc, STYLE, filled), encoding="utf-8")
    (out / "index.html").write_text(page(index, out))
    (out / "report.json").write_text(dumps(index))
    return index
