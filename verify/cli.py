"""The ``ricl`` command (docs/design.md, "The ricl command").

Exit codes: 0 success, 1 a check it ran failed (a violated claim, ADP not converged,
a numerical failure), 2 bad input (one line on stderr naming the field; never a traceback).
Heavy modules are imported inside the sub-command that needs them.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
import warnings
from pathlib import Path

from ricl.ocp.errors import InputError, NumericalError


def _print(args, payload: dict, text: str) -> None:
    from ricl.verify.jsonout import dumps

    print(dumps(payload) if args.json else text)


def _fmt(a) -> str:
    import numpy as np

    return np.array2string(np.asarray(a), precision=6, suppress_small=True)


# -- lqr / adp -----------------------------------------------------------------------------
def _problem_cfg(args):
    from ricl.verify import interaction_input

    return interaction_input.resolve(args.file, args.set)


def cmd_lqr(args) -> int:
    from ricl.ocp.riccati import solve_problem

    cfg, pr = _problem_cfg(args)
    sol = solve_problem(pr, crosscheck=("kleinman",) + (("control",) if args.control else ()))
    if "system" in cfg:   # a user's LTI plant: no impedance to report
        out = {"K": sol.K, "P": sol.P, "residual": sol.residual, "eigenvalues": list(sol.eigenvalues),
               "crosscheck": sol.crosscheck, "solver": sol.solver, "state": pr.state_names,
               "A": pr.A, "B": pr.B, "Q": pr.Q, "R": pr.R}
        _print(args, out, f"state x = [{', '.join(pr.state_names)}], u = -K x\n" + _lqr_text(sol))
        return 0
    imp = pr.impedance(sol.K)
    damping = _fmt(imp.damping) if imp.damping is not None else "-"
    ff = _fmt(imp.feedforward) if imp.feedforward is not None else _fmt(imp.feedforward_z) + " (on z)"
    out = {"K": sol.K, "P": sol.P, "residual": sol.residual, "eigenvalues": list(sol.eigenvalues),
           "impedance": imp.as_dict(), "crosscheck": sol.crosscheck, "solver": sol.solver, "state": pr.state_names,
           "A": pr.A, "B": pr.B, "Q": pr.Q, "R": pr.R}
    text = (f"state xi = [{', '.join(pr.state_names)}], f = -K xi\n" + _lqr_text(sol) +
            f"\nimpedance (force on the environment): damping {damping}, stiffness {_fmt(imp.stiffness)}, "
            f"feed-forward {ff}")
    _print(args, out, text)
    return 0


def _lqr_text(sol) -> str:
    return (f"K =\n{_fmt(sol.K)}\nP =\n{_fmt(sol.P)}\nRiccati residual (relative) = {sol.residual:.3e} ({sol.solver}); "
            "cross-checks: "
            + ", ".join(f"{k} {v:.2e}" for k, v in sol.crosscheck.items())
            + f"\nclosed-loop eigenvalues: {_fmt(sol.eigenvalues)}")


def cmd_adp(args) -> int:
    import numpy as np

    from ricl.ocp.riccati import solve_problem
    from ricl.verify import adp_world, interaction_input

    t0 = time.perf_counter()
    cfg, pr = _problem_cfg(args)
    settings = interaction_input.adp_settings(cfg)
    sol = solve_problem(pr)
    data, res, _ = adp_world.adapt(pr, settings)
    nK = np.linalg.norm(sol.K)
    its = [{"k": it.k, "K": it.K, "P": it.P, "error": float(np.linalg.norm(it.K - sol.K) / nK)}
           for it in res.iterations]
    err = float(np.linalg.norm(res.K - sol.K) / nK)
    out = {"K": res.K, "K_lqr": sol.K, "error": err, "converged": res.converged, "warnings": res.warnings,
           "iterations": its, **({} if "system" in cfg else {"impedance": pr.impedance(res.K).as_dict(),
                                                           "impedance_lqr": pr.impedance(sol.K).as_dict()}),
           "rank": res.rank, "diagnostics": res.diagnostics,
           "dt": data.dt, "explore_time": adp_world.explore_time(pr, settings), "seed": settings.seed,
           "noise_std": settings.noise_std, "wall_time_s": time.perf_counter() - t0}
    lines = [f"{'k':>3} {'||K_k - K*||/||K*||':>22}"] + [f"{i['k']:>3} {i['error']:>22.3e}" for i in its]
    text = "\n".join(lines) + (f"\nK (learned) =\n{_fmt(res.K)}\nK* (LQR) =\n{_fmt(sol.K)}\n"
                               f"relative error {err:.3e}; converged: {res.converged}; "
                               f"cond(Theta) {res.diagnostics['cond']:.3g}")
    if res.warnings:
        text += "\nwarnings:\n" + "\n".join(f"  - {w}" for w in res.warnings)
    _print(args, out, text)
    return 0 if res.converged else 1


# -- scenarios -----------------------------------------------------------------------------
def _chapter(c) -> str:
    return f"ch{c}" if isinstance(c, int) else f"{c:<3}"


def cmd_scenarios(args) -> int:
    from ricl.verify import scenarios

    if args.name:
        sc = scenarios.get(args.name)
        fields = sc.describe()
        width = max(len(k) for k in fields)
        text = "\n".join(f"  {k:<{width}} = {f['default']}" + (f" [{f['unit']}]" if f["unit"] else "")
                         + f"  {f['description']}" for k, f in fields.items())
        _print(args, fields if args.describe else sc.parameters(),
               f"{sc.name} (chapter {sc.chapter}): {sc.description}\n{text}")
        return 0
    rows = [{"name": s.name, "chapter": s.chapter, "description": s.description}
            for s in scenarios.SCENARIOS.values()]
    _print(args, rows, "\n".join(f"{r['name']:<20} {_chapter(r['chapter'])}  {r['description']}" for r in rows))
    return 0


def aligned(rows: list[list[str]], indent: int = 0, width: int | None = None) -> list[str]:
    """Text lines of ``rows`` in columns: every column but the last padded to its widest cell, the last (the
    detail) wrapped to the terminal's ``width`` under its own start, so that no column runs into the next."""
    import shutil
    import textwrap

    if not rows:
        return []
    width = width or max(shutil.get_terminal_size((120, 24)).columns, 80)
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    lines = []
    for r in rows:
        head = " " * indent + "  ".join(f"{c:<{w}}" for c, w in zip(r, widths, strict=False)) + "  "
        room = max(width - len(head), 40)
        wrapped = textwrap.wrap(r[-1], room) or [""]
        lines += [head + wrapped[0], *(" " * len(head) + w for w in wrapped[1:])]
    return lines


def cmd_check(args) -> int:
    from ricl.verify import config, gain_check

    doc = config.load(args.file)
    if (args.region or (args.certify and doc.get("controller") in gain_check.REGIONS)) and "region" not in doc:
        doc["region"] = {}
    if args.certify and "certify" not in doc:
        doc["certify"] = {}
    config.apply_sets(doc, list(args.set))
    out = gain_check.check(doc)
    findings = [c for c in out["conditions"] if c["kind"] == "finding" and not c["holds"]]
    if not out["holds"]:
        headline = "a condition FAILS"
    elif out["not_checked"]:
        headline = "every condition checked holds"
    else:
        headline = "every condition the proofs need holds"
    headline += (f" ({len(findings)} finding{'s' * (len(findings) > 1)} about the thesis's printed form)"
                 if findings else "")
    lines = [f"{out['controller']}: " + (headline if out["conditions"] else "no condition to check")]
    rows = [[gain_check.label(c), c["id"], c["equations"],
             "margin " + ("-" if c["margin"] is None else f"{c['margin']:.4g}"), c["detail"]]
            for c in out["conditions"]]
    lines += aligned(rows, indent=2)
    for key in ("sigma_interval", "sigma_best", "rho", "note"):
        if out.get(key) is not None:
            lines.append(f"  {key} = {out[key]}")
    lines += [f"  not checked: {what}" for what in out["not_checked"]]
    certificates = out.pop("certificates", [])
    for i, c in enumerate(certificates):
        lines.append(f"  {c['status'].upper()}: {c['detail']}")
        cert = c.pop("certificate", None)
        if cert is not None and cert.settled and args.certificates:
            Path(args.certificates).mkdir(parents=True, exist_ok=True)
            path = Path(args.certificates) / f"{out['controller']}-{i + 1}.json"
            cert.save(path)
            c["file"] = str(path)
            lines.append(f"    certificate: {path} (recheck: ricl certify --recheck {path})")
    out["certificates"] = certificates
    _print(args, out, "\n".join(lines))
    return 0 if out["holds"] else 1


def cmd_tune(args) -> int:
    """``ricl tune FILE [--out NEW]``: the nearest gains that pass ``ricl check``; exit 0 when they pass, 1 when no
    gains near these do."""
    from ricl.verify import config, gain_check, tune

    doc = config.load(args.file)
    config.apply_sets(doc, list(args.set))
    within = None
    if args.within is not None:
        text = args.within.strip()
        try:
            within = float(text[:-1]) / 100 if text.endswith("%") else float(text)
        except ValueError:
            raise InputError("--within", f"a relative change such as 50% or 0.5; got {args.within!r}") from None
    if args.certify and not args.region:
        raise InputError("--certify", "certifies the region inequality the tuned gains reach: give --region too")
    if args.region:
        tuned = tune.tune_region(doc, keep=args.keep, within=within, certify=args.certify)
    else:
        tuned = tune.tune(doc, keep=args.keep, maximise=args.maximise, within=within)
    lines = [f"{doc.get('controller')}: {tuned.message}"]
    lines += [f"  {k}: {old} -> {new}" for k, old, new in tuned.changes]
    after = {c["id"]: c for c in tuned.after["conditions"] if c["kind"] == "required"}
    before = {c["id"]: c for c in tuned.before["conditions"] if c["kind"] == "required"}
    rows = [[gain_check.label(after[i]), i, "margin " + ("-" if before[i]["margin"] is None else
                                                          f"{before[i]['margin']:.4g}") + " -> " +
             ("-" if after[i]["margin"] is None else f"{after[i]['margin']:.4g}")] for i in after if i in before]
    lines += aligned(rows, indent=2)
    if args.out and tuned.changes:
        tune.write(args.file, args.out, tuned, force=args.force)
        lines.append(f"  written: {args.out} (check it: ricl check {args.out})")
    out = {"controller": doc.get("controller"), "passes": tuned.passes, "message": tuned.message,
           "changes": [{"gain": k, "from": old, "to": new} for k, old, new in tuned.changes],
           "conditions": tuned.after["conditions"], "out": args.out if args.out and tuned.changes else None}
    _print(args, out, "\n".join(lines))
    return 0 if tuned.passes else 1


def cmd_certify(args) -> int:
    """``ricl certify --recheck FILE``: exit 0 valid, 1 invalid (the first bad box named), 2 unreadable."""
    from ricl.verify import certify

    if not args.recheck:
        raise InputError("--recheck", "give the certificate to recheck: ricl certify --recheck FILE (certificates "
                                      "are written by ricl.certify(...).save(FILE) and ricl check --certify --out)")
    try:
        verdict = certify.recheck_file(args.recheck)
    except certify.Unreadable as exc:
        print(f"ricl: error: {args.recheck}: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    out = {"file": str(args.recheck), "valid": verdict.valid, "reason": verdict.reason, "box": verdict.box,
           "boxes": verdict.boxes}
    _print(args, out, f"{args.recheck}: {'valid' if verdict.valid else 'INVALID'}: {verdict.reason}")
    return 0 if verdict.valid else 1


def cmd_examples(args) -> int:
    from ricl.verify import examples

    if args.name:
        sys.stdout.write(examples.text(args.name))
        return 0
    rows = [{"name": n, "controller": c, "what": w} for n in examples.names() for c, w in [examples.summary(n)]]
    lines = aligned([[r["name"], r["controller"], r["what"]] for r in rows])
    _print(args, rows, "\n".join([*lines, "", "print one with: ricl examples NAME > gains.toml; then: ricl check "
                                           "gains.toml"]))
    return 0


def cmd_sweep(args) -> int:
    from ricl.verify import sweep

    spec = sweep.SweepSpec(args.name, sweep.parse_vary(args.vary), args.samples, args.seed, list(args.set))
    _cache_said()
    from ricl.verify import scenarios

    scenarios.get(args.name).resolve(spec.sets)   # bad base overrides fail before any work
    if args.out:
        _output_file(args.out)
    for flag, value, least, most in (("--workers", args.workers, 1, 512), ("--seed", args.seed, 0, 2**63 - 1),
                                     ("--maxiter", args.maxiter, 1, 10_000), ("--samples", args.samples, 1,
                                                                              sweep.MAX_SAMPLES)):
        if not least <= value <= most:
            raise InputError(flag, f"must be between {least} and {most}; got {value}")
    if not args.scheduler:
        args.workers = _machine_workers(args.workers)
    if args.scheduler and not sweep.check_scheduler(args.scheduler):
        print(f"ricl: note: {args.scheduler} is not this machine: Dask runs the pickled code the scheduler sends, "
              "so use only a scheduler you control, over TLS (tls://)", file=sys.stderr)
    progress = sys.stderr   # progress on stderr, also under --json (stdout holds only the JSON)
    if args.falsify:
        if not spec.vary:
            raise InputError("--vary", "--falsify searches the box of the varied keys: give each as --vary "
                             "KEY=uniform(a,b)")
        out = sweep.falsify(spec, args.falsify, workers=args.workers, scheduler=args.scheduler,
                            maxiter=args.maxiter, progress=progress)
        text = (f"{out['claim']} on {out['scenario']}: " + ("COUNTEREXAMPLE" if out["counterexample"] else
                "no counterexample found") + f", margin {out['margin']:.4g} after {out['evaluations']} runs\n"
                f"  at {out['params']}\n  reproduce: {out['command']}\n  every claim there: "
                + ", ".join(f"{k} {v[0]}" for k, v in out["claims_there"].items()))
        _print(args, out, text)
        return 1 if out["counterexample"] else 0
    out = sweep.run(spec, workers=args.workers, scheduler=args.scheduler, out=args.out, progress=progress)
    if out["samples"] and len(out["errors"]) == out["samples"]:
        raise InputError("--vary", f"no sample was evaluated: all {out['samples']} were refused or failed, e.g. "
                         f"{out['errors'][0]['error']}")
    how = "serial" if out["path"] == "serial" else f"{out['path']}, {out['workers']} worker" + (
        "s" if out["workers"] != 1 else "")
    lines = [f"{out['scenario']}: {out['samples']} samples (seed {out['seed']}, {how}, {out['wall_time_s']:.1f} s"
             + (f", {out['resumed']} from {args.out}" if out["resumed"] else "") + ")"]
    lines += [f"  note: {n}" for n in out["notes"]]
    for cid, c in out["claims"].items():
        frac = "-" if c["fraction_holds"] is None else f"{100 * c['fraction_holds']:.1f} %"
        worst = "" if c["worst_margin"] is None else f", worst margin {c['worst_margin']:.4g}"
        lines.append(f"  {cid:<28} holds in {frac:>7} of the samples ({c['holds']} holds, {c['violated']} violated, "
                     f"{c['precondition_failed']} precondition failed{worst})")
        if c["violated"]:
            lines.append(f"    worst: {c['worst'][0]['command']}")
    if out["errors"]:
        lines.append(f"  {len(out['errors'])} samples refused or failed, e.g. {out['errors'][0]['error']}")
    _print(args, out, "\n".join(lines))
    return 1 if any(c["violated"] for c in out["claims"].values()) else 0


def _flat_text(d: dict, prefix: str = "") -> str:
    lines = []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            lines.append(_flat_text(v, f"{prefix}{k}."))
        else:
            lines.append(f"  {prefix}{k} = {v}")
    return "\n".join(lines)


def _output_file(path: str) -> None:
    """``--out FILE``, checked before anything runs: not a folder, in a folder that exists and is writable."""
    parent = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError("--out", f"{path} is a folder; give a file name")
    if not os.path.isdir(parent):
        raise InputError("--out", f"{parent} {'is not a folder' if os.path.exists(parent) else 'does not exist'}")
    if not os.access(parent, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise InputError("--out", f"{path} is not writable")


def _output_folder(path: str, option: str = "--out") -> None:
    """``--out DIR`` (or ``option``), checked before anything runs: a folder, or a name one can be made under."""
    if not str(path).strip():
        raise InputError(option, "must name a folder (got an empty name)")
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(option, f"{path} exists and is not a folder")
    ancestor = os.path.abspath(path)
    while not os.path.exists(ancestor):
        ancestor = os.path.dirname(ancestor)
    if not os.path.isdir(ancestor) or not os.access(ancestor, os.W_OK):
        raise InputError(option, f"cannot write under {ancestor}")


def cmd_simulate(args) -> int:
    from ricl.verify import scenarios

    sc = scenarios.get(args.name)
    cfg = sc.resolve(args.set)
    if args.out and not str(args.out).endswith((".npz", ".csv")):
        raise InputError("--out", f"file suffix must be .npz or .csv, got {args.out!r}")
    if args.every < 1:
        raise InputError("--every", f"expected an integer >= 1 (keep every N-th sample), got {args.every}")
    if args.out:
        _output_file(args.out)
        for path in (args.out, args.out + ".columns.json"):
            if os.path.exists(path) and not args.force:
                raise InputError("--out", f"{path} exists; add --force to replace it")
    if args.plot:
        _output_folder(args.plot, "--plot")
        taken = [f"{n}.png" for n in sc.figures() if os.path.exists(os.path.join(args.plot, f"{n}.png"))]
        if taken and not args.force:
            raise InputError("--plot", f"{args.plot} already has {', '.join(taken)}; add --force to replace them")
    result = sc.run(cfg)
    summary = sc.summary(result)
    if args.out or args.columns:
        from ricl.verify.columns import columns

        trace = sc.trace(result)
        described = columns(trace.columns(), sc.module)
    if args.out:
        summary["trace"] = str(trace.save(args.out, every=args.every))
        summary["columns_file"] = _write_json(args.out + ".columns.json", described)
    if args.plot:
        from ricl.verify.figures.plotting import save

        os.makedirs(args.plot, exist_ok=True)
        drawn = []
        for name in sc.figures():
            fig = sc.draw(result, name)
            if fig is not None:      # a figure of a part this run does not have is skipped
                save(fig, os.path.join(args.plot, f"{name}.png"))
                drawn.append(f"{name}.png")
        summary["figures"] = drawn
    if args.columns:
        width = max(len(c["name"]) for c in described)
        _print(args, {"columns": described}, "\n".join(
            f"{c['name']:<{width}}  [{c['unit']}]  {c['description']}" for c in described))
        return 0
    _print(args, summary, _flat_text(summary))
    return 0


def _write_json(path: str, data) -> str:
    """``data`` as JSON at ``path``, written whole to a temporary file and renamed (never half a file)."""
    from ricl.ocp.files import replaced
    from ricl.verify.jsonout import dumps

    with replaced(os.path.abspath(path)) as fh:
        fh.write(dumps(data))
    return path


def cmd_verify(args) -> int:
    from ricl.verify import scenarios
    from ricl.verify.claims import failing

    sc = scenarios.get(args.name)
    cfg = sc.resolve(args.set)
    controller = None if args.controller is None else _user_controller(args.controller, cfg)
    try:
        result = sc.run(cfg, controller=controller)
    except InputError:
        raise
    except Exception as exc:
        if controller is None:
            raise
        raise InputError("--controller", f"{args.controller} raised {type(exc).__name__}: {exc}") from None
    verdicts = sc.claims(result)
    out = {"scenario": sc.name, "claims": [v.as_dict() for v in verdicts]}
    if controller is not None:
        out["controller"] = args.controller
    text = "\n".join(aligned([[v.verdict, v.kind, v.id, v.equations, v.detail] for v in verdicts]))
    _print(args, out, text)
    return 1 if any(failing(v.as_dict()) for v in verdicts) else 0


def _user_controller(ref: str, cfg):
    """The controller ``module:factory`` names: ``factory(parameters)`` with the scenario's resolved parameters (a
    plain dict), or ``factory()`` where it takes none; the module is looked up from the current folder first."""
    import importlib
    import inspect
    import os

    from ricl.verify import schema

    module, sep, name = ref.partition(":")
    if not sep or not module or not name:
        raise InputError("--controller", f"must be MODULE:FACTORY (e.g. my_controller:make), got {ref!r}")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        factory = getattr(importlib.import_module(module), name)
    except ImportError as exc:
        raise InputError("--controller", f"cannot import {module!r}: {exc}") from None
    except AttributeError:
        raise InputError("--controller", f"module {module!r} has no {name!r}") from None
    if not callable(factory):
        raise InputError("--controller", f"{ref} is not callable")
    takes = [p for p in inspect.signature(factory).parameters.values()
             if p.default is inspect.Parameter.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return factory(schema.plain(cfg)) if takes else factory()


def _seconds(text: str):
    """``--certify``'s value: a number of seconds, or the word "default" (the option given alone)."""
    return text if text == "default" else float(text)


_seconds.__name__ = "seconds"   # argparse names the type in its error: "invalid seconds value"


def _machine_workers(n: int) -> int:
    """``--workers n`` bounded by the machine's cores (a note on stderr when it is lowered)."""
    cores = os.cpu_count() or 1
    if n > cores:
        print(f"ricl: note: --workers {n} on a machine with {cores} cores: running {cores} worker processes",
              file=sys.stderr)
    return min(n, cores)


def _cache_said() -> None:
    """The compiled-code cache's folder checked in this process, so that a folder that cannot be used is said here,
    once, and not (unseen) in each worker."""
    from ricl.ocp import native

    with contextlib.suppress(native.CacheUnusable):   # cache_folder says it
        native.cache_folder()


def cmd_report(args) -> int:
    from ricl.verify import report, scenarios
    from ricl.verify.claims import failing

    if args.only is None:
        names = list(scenarios.SCENARIOS)
    else:
        names = list(dict.fromkeys(n.strip() for n in args.only.split(",") if n.strip()))   # in order, once each
        if not names:
            raise InputError("--only", f"no scenario names in {args.only!r}; give comma-separated names from "
                             "`ricl scenarios`")
    for n in names:
        scenarios.get(n)
    _cache_said()
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", f"must be >= 1, got {args.workers}")
    workers = None if args.workers is None else min(_machine_workers(args.workers), len(names))
    if not 0 <= args.sweep <= 10_000:
        raise InputError("--sweep", f"must be between 0 and 10000 samples per scenario, got {args.sweep}")
    certify = None
    if args.certify is not None:
        from ricl.verify.region import CERTIFY

        seconds = CERTIFY["time_limit"] if args.certify == "default" else args.certify
        if not 0 < seconds <= 86_400:
            raise InputError("--certify", f"the certifier's seconds per inequality: > 0 and at most 86400, got "
                                          f"{seconds:g}")
        certify = {**CERTIFY, "time_limit": seconds}
    _output_folder(args.out)
    index = report.write(names, args.out, progress=sys.stderr, sweep_samples=args.sweep,   # stdout: only JSON
                         workers=workers, certify=certify)
    c = index["statement_counts"]
    html = Path(index["path"]).with_name("index.html")
    text = (f"report written to {index['path']}: the thesis's statements, each counted once, {c['total']}: evidence "
            "about the thesis " + ", ".join(f"{n} {k}" for k, n in c["about_the_thesis"].items() if n)
            + "; checks of ricl's code " + ", ".join(f"{n} {k}" for k, n in c["not_evidence"].items() if n)
            + f"\nopen {html} (the page to read; index.md is for diffs)")
    if index.get("kept"):
        text += "\nnot written by ricl, so kept: " + "; ".join(index["kept"])
    if index["not_run"]:
        text += f"\n{len(index['not_run'])} scenarios could not run: " + "; ".join(
            f"{r['name']} ({r['commands'][0]})" for r in index["not_run"])
    _print(args, index, text)
    failed = any(failing(v) for e in index["scenarios"] for v in e["claims"]) or bool(index["not_run"])
    return 1 if args.strict and failed else 0


# -- entry point ---------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    from ricl import __version__

    p = argparse.ArgumentParser(prog="ricl", description="Optimal and adaptive control of robots "
                                "interacting with environments: ground truth, simulation, verification.")
    p.add_argument("--version", action="version", version=f"ricl {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def add(name, fn, help_, file=False, name_arg=None, sets=True):
        sp = sub.add_parser(name, help=help_, description=help_)
        if file:
            sp.add_argument("file", metavar="FILE", help="TOML (or .json) input file")
        if name_arg:
            sp.add_argument("name", metavar="NAME", nargs="?" if name_arg == "optional" else None,
                            help="scenario name (see `ricl scenarios`)")
        if sets:
            sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                            help="override a parameter, e.g. --set weights.Q1=10 (repeatable)")
        sp.add_argument("--json", action="store_true", help="machine-readable result on stdout")
        sp.set_defaults(func=fn)
        return sp

    lqr = add("lqr", cmd_lqr, "interaction LQR ground truth: P, K, impedance, residual, eigenvalues", file=True)
    lqr.add_argument("--control", action="store_true", help="also cross-check with python-control (slower)")
    add("adp", cmd_adp, "impedance adaptation on a simulated environment: K per iteration, error to LQR", file=True)
    chk = add("check", cmd_check, "closed-form gain conditions of a controller: pass/fail, margins, best sigma and "
              "rho", file=True)
    chk.add_argument("--region", action="store_true", help="also search the proof's inequality over a region "
                     "(Theorems 1-5 by controller; a [region] table sets it)")
    chk.add_argument("--certify", action="store_true", help="also try to prove the region inequality by interval "
                     "branch and bound: certified, counterexample or undecided (a [certify] table sets time_limit "
                     "and radius; implies --region)")
    chk.add_argument("--certificates", metavar="DIR", help="with --certify: write each certificate there")
    tun = add("tune", cmd_tune, "the nearest gains (in relative change per gain) that pass every condition ricl "
              "check evaluates", file=True)
    tun.add_argument("--out", metavar="NEW", help="write the tuned file there (the input's comments and other tables "
                     "kept; written whole, then renamed)")
    tun.add_argument("--keep", action="append", default=[], metavar="NAME", help="a gain not to change (repeatable; "
                     "limits and zones are never changed)")
    tun.add_argument("--force", action="store_true", help="replace an existing --out file")
    tun.add_argument("--maximise", choices=("rho", "margin"), help="instead of the nearest passing gains, those that "
                     "make rho (the decay rate of (4.33)/(5.20)) or the smallest relative margin largest")
    tun.add_argument("--within", metavar="CHANGE", help="with --maximise or --region: the largest change of any gain, "
                     "e.g. 50%% (default) or 0.2")
    tun.add_argument("--region", action="store_true", help="the gains within --within that make the region "
                     "inequality (ricl check --region) hold over the largest fraction of its error box")
    tun.add_argument("--certify", action="store_true", help="with --region: also put the tuned gains' inequality to "
                     "ricl check --certify (certified, counterexample or undecided)")
    cert = add("certify", cmd_certify, "recheck a certificate with an evaluator independent of its search (arb "
               "ball arithmetic): its boxes cover the region and each bound holds", sets=False)
    cert.add_argument("--recheck", metavar="FILE", help="the certificate (JSON) to recheck")
    ex = add("examples", cmd_examples, "list the gain files ricl ships, or print one (for ricl check)", sets=False)
    ex.add_argument("name", metavar="NAME", nargs="?", help="a shipped gain file (see `ricl examples`)")
    scn = add("scenarios", cmd_scenarios, "list the built-in scenarios, or one scenario's parameters",
              name_arg="optional", sets=False)
    scn.add_argument("--describe", action="store_true", help="with NAME and --json: every parameter as "
                     "{default, unit, description}, by its dotted key")
    sim = add("simulate", cmd_simulate, "run a scenario and print summary metrics", name_arg="required")
    sim.add_argument("--out", metavar="FILE", help="write the trace (.npz or .csv; written whole, then renamed), "
                     "and FILE.columns.json: each column's description and unit")
    sim.add_argument("--every", type=int, default=1, metavar="N", help="with --out: keep every N-th sample "
                     "(and the last; default 1: all)")
    sim.add_argument("--columns", action="store_true", help="print each column of the trace with its unit and "
                     "description (instead of the summary)")
    sim.add_argument("--plot", metavar="DIR", help="write the scenario's figures there (NAME.png each)")
    sim.add_argument("--force", action="store_true", help="replace an existing --out file or --plot figures")
    ver = add("verify", cmd_verify, "run a scenario and evaluate its claims", name_arg="required")
    ver.add_argument("--controller", metavar="MODULE:FACTORY", help="run your controller in the scenario instead of "
                     "its law: FACTORY(parameters) or FACTORY() returns an object with step(t, pose, p_r, z_r, dt) "
                     "(the chapter-5 kinematic scenarios); the claims about the thesis's law say they do not apply")
    sw = add("sweep", cmd_sweep, "sample a scenario's parameters, run its claims, aggregate per claim; or search "
             "for a counterexample", name_arg="required")
    sw.add_argument("--samples", type=int, default=100, help="number of samples (default 100)")
    sw.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    sw.add_argument("--vary", action="append", default=[], metavar="KEY=DIST",
                    help="e.g. initial_pose.0=uniform(-0.5,0.5), humans.0.radius=choice(0.3,0.4), dt=grid(1e-3,4e-3,3)")
    sw.add_argument("--workers", type=int, default=1, help="Dask LocalCluster worker processes (default 1: serial)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask scheduler, e.g. tcp://host:8786")
    sw.add_argument("--out", metavar="FILE", help="JSON-lines file of finished samples; an existing one is resumed")
    sw.add_argument("--falsify", metavar="CLAIM", help="search the box of the uniform keys for a sample violating "
                    "CLAIM (differential evolution)")
    sw.add_argument("--maxiter", type=int, default=20, help="generations of the falsification search (default 20)")
    rep = add("report", cmd_report, "run scenarios, verify, and write a report folder", sets=False)
    rep.add_argument("--only", metavar="NAMES", help="comma-separated scenario names")
    rep.add_argument("--out", metavar="DIR", default="report", help="output folder (default: report)")
    rep.add_argument("--sweep", type=int, default=0, metavar="N", nargs="?", const=20,
                     help="add a robustness section: N samples (default 20) of each scenario's default varied keys")
    rep.add_argument("--workers", type=int, default=None, metavar="N",
                     help="processes running scenarios side by side (default: 2 on a machine with 2+ cores)")
    rep.add_argument("--certify", type=_seconds, default=None, metavar="SECONDS", nargs="?",
                     const="default", help="also put each region claim's inequality to the certifier (interval "
                     "branch and bound, rechecked in arb), at most SECONDS each (default: ricl check's [certify] "
                     "time_limit); each certificate is written beside its scenario")
    rep.add_argument("--strict", action="store_true",
                     help="exit 1 when any claim is violated (default: 0 once the report is written)")
    return p


@contextlib.contextmanager
def _c_output_to_stderr(enabled: bool):
    """While a ``--json`` command runs, what C libraries print on file descriptor 1 (OSQP's polishing
    notes, IPOPT's banner) goes to stderr, so that stdout carries the JSON alone; Python's own
    stdout is kept.  Only where stdout is the process's descriptor 1 (not under a test's capture)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        fd = None
    if not enabled or fd != 1:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    py_stdout = sys.stdout
    sys.stdout = os.fdopen(os.dup(saved), "w", encoding=py_stdout.encoding)
    try:
        yield
        sys.stdout.flush()   # inside: a full disk or a closed reader is the command's error (main says it)
    finally:
        ours, sys.stdout = sys.stdout, py_stdout
        os.dup2(saved, 1)
        os.close(saved)
        with contextlib.suppress(OSError):   # what could not be written is said once, not again at exit
            ours.close()


def _one_line(message, category, filename, lineno, line=None) -> str:
    """A warning as the command prints it: ricl's own (they begin "ricl:") as their text, others with their kind."""
    text = str(message)
    return f"{text}\n" if text.startswith("ricl:") else f"ricl: warning: {category.__name__}: {text}\n"


def main(argv: list[str] | None = None) -> int:
    os.environ["MPLBACKEND"] = "Agg"   # the command only writes figures (its report workers inherit this)
    warnings.formatwarning = _one_line   # a user of the command reads sentences, not ricl's source lines
    args = parser().parse_args(argv)
    if sys.stdout is None:   # started with descriptor 1 closed: what the command prints would be lost unsaid
        if sys.stderr is not None:
            print("ricl: error: stdout: is closed; give the command somewhere to write (e.g. > FILE)", file=sys.stderr)
        return 2
    try:
        for name in ("out", "plot", "certificates", "recheck"):   # a path argument given as '' is not "no path"
            if getattr(args, name, None) == "":
                raise InputError(f"--{name}", "is empty; give a path")
        from ricl.verify import progress

        # a single run's long parts (chapter 3's ground truth) report on stderr; a report's or a sweep's runs do not
        with _c_output_to_stderr(getattr(args, "json", False)), progress.reporting(
                sys.stderr if args.command in ("simulate", "verify") else None):
            code = args.func(args)
        sys.stdout.flush()   # here, so that a full disk behind stdout is reported as the command's error
        return code
    except InputError as exc:
        print(f"ricl: error: {exc}", file=sys.stderr)
        return 2
    except NumericalError as exc:
        print(f"ricl: numerical failure: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:   # the reader (e.g. `| head`) closed stdout: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:   # what the checks above could not foresee: permissions, a full disk, a lost network
        out = getattr(args, "out", None)
        if out and (not exc.filename or str(exc.filename) == str(out)):
            where = f"--out: {out}: "
        elif exc.filename:
            where = f"{exc.filename}: "
        else:   # a write without a file of its own: the command's output
            where = "stdout: "
            with contextlib.suppress(OSError, ValueError):   # and not once more when Python flushes it at exit
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print(f"ricl: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        print(f"ricl: error: not enough memory ({exc}); shorten the run or coarsen it", file=sys.stderr)
        return 2
    except (ArithmeticError, _linalg_error()) as exc:   # extreme values the field checks let through
        from ricl.verify.config import set_key

        given = ", ".join(set_key(s) for s in getattr(args, "set", None) or []) or "the input"
        print(f"ricl: error: {given}: the computation failed with these values ({type(exc).__name__}: "
              f"{str(exc).splitlines()[0] if str(exc) else 'no detail'}); a number may be too large or too small "
              "for this run", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"ricl: interrupted; {exc.args[0] if exc.args else 'what had finished is kept'}", file=sys.stderr)
        return 130


def _linalg_error() -> type:
    import numpy as np

    return np.linalg.LinAlgError


if __name__ == "__main__":
    sys.exit(main())
