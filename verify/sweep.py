"""Robustness sweeps and counterexample search over a scenario's parameters (``ricl sweep``).

A sweep samples the parameters named by ``vary`` (keys as ``--set`` takes them, element paths
such as ``initial_pose.0`` included) from distributions ``uniform(a, b)``, ``normal(m, s)``,
``choice(v1, v2, ...)`` or ``grid(a, b, n)``, runs the scenario and its claims for each sample, and
aggregates per claim: how often it holds, the worst margin, and the worst samples, each with the
``ricl verify`` command that reproduces it.

Sample i draws from its own generator, seeded by (seed, i): the samples, and so the aggregate, do
not depend on how the work is split.  Grid keys are enumerated jointly (mixed radix of i).

Execution: each sample is a task on Dask (``dask.distributed``: an in-process ``LocalCluster`` of
``workers`` processes by default, or the scheduler at ``scheduler``), or runs in this process when
``workers`` is 1 or Dask is missing; both paths consume the same stream of finished samples.  Each
finished sample is appended to a JSON-lines file and flushed at once, so an interrupted sweep
resumes from that file, loses no finished sample and repeats none (a record cut mid-line by the
interruption is dropped and its sample run again).

Falsification (``falsify=CLAIM``) searches the box of the uniform keys with scipy's differential
evolution for the sample that minimises that claim's margin, stops at the first negative margin
(a counterexample), and evaluates every claim there.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ricl.ocp.errors import InputError
from ricl.verify.config import MAX_NUMBER, decode, set_key
from ricl.verify.jsonout import plain
from ricl.verify.progress import Progress

#: the most samples one sweep (or one grid) may ask for: past it the index list alone fills memory
MAX_SAMPLES = 1_000_000

_DIST = re.compile(r"^\s*(uniform|normal|choice|grid)\s*\((.*)\)\s*$", re.S)


@dataclass(frozen=True)
class Dist:
    """A parameter distribution: kind in uniform | normal | choice | grid, and its arguments."""

    kind: str
    args: tuple

    @staticmethod
    def parse(key: str, text: str) -> Dist:
        m = _DIST.match(text)
        if not m:
            raise InputError(f"--vary {key}", f"expected uniform(a,b), normal(m,s), choice(v1,...) or grid(a,b,n); "
                             f"got {text!r}")
        kind = m.group(1)
        try:   # decode: a 5000-digit integer or 3000 brackets are refused by the key, not a traceback
            args = tuple(decode(f"[{m.group(2)}]", "json", f"--vary {key}"))
        except json.JSONDecodeError:
            example = {"choice": 'choice("kanayama", "social") or choice(0.5, 1, 2)', "uniform": "uniform(-0.5, 0.5)",
                       "normal": "normal(0, 0.1)", "grid": "grid(0.5, 2, 4)"}[kind]
            raise InputError(f"--vary {key}", f"arguments of {kind}(...) must be numbers or JSON values (text in "
                             f"double quotes), e.g. {example}; got {m.group(2)!r}") from None
        need = {"uniform": 2, "normal": 2, "grid": 3}
        if kind in need and (len(args) != need[kind] or not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                                                                 for a in args)):
            raise InputError(f"--vary {key}", f"{kind} takes {need[kind]} numbers; got {args}")
        if kind in need and not all(math.isfinite(a) and abs(a) <= MAX_NUMBER for a in args):
            raise InputError(f"--vary {key}", f"{kind}(...) takes finite numbers of magnitude <= {MAX_NUMBER:g}; "
                             f"got {args}")
        if kind == "uniform" and not args[0] < args[1]:
            raise InputError(f"--vary {key}", f"uniform(a, b) needs a < b; got {args}")
        if kind == "normal" and args[1] <= 0:
            raise InputError(f"--vary {key}", f"normal(m, s) needs s > 0; got {args}")
        if kind == "grid" and (int(args[2]) != args[2] or not 1 <= args[2] <= MAX_SAMPLES):
            raise InputError(f"--vary {key}", f"grid(a, b, n) needs an integer 1 <= n <= {MAX_SAMPLES}; got {args}")
        if kind == "choice" and not args:
            raise InputError(f"--vary {key}", "choice(...) needs at least one value")
        return Dist(kind, args)

    def text(self) -> str:
        return f"{self.kind}({', '.join(json.dumps(a) for a in self.args)})"

    def levels(self) -> list | None:
        if self.kind == "grid":
            return np.linspace(self.args[0], self.args[1], int(self.args[2])).tolist()
        return None

    def draw(self, rng: np.random.Generator):
        if self.kind == "uniform":
            return float(rng.uniform(*self.args))
        if self.kind == "normal":
            return float(rng.normal(*self.args))
        return self.args[int(rng.integers(len(self.args)))]


@dataclass
class SweepSpec:
    """What a sweep runs: scenario, base overrides, varied keys, sample count and seed."""

    name: str
    vary: dict                      # key -> distribution text
    samples: int
    seed: int = 0
    sets: list = field(default_factory=list)

    def dists(self) -> dict[str, Dist]:
        return {k: Dist.parse(k, v) for k, v in sorted(self.vary.items())}

    def params(self, i: int) -> dict:
        """The varied parameters of sample ``i`` (deterministic in (seed, i))."""
        d = self.dists()
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, i]))
        out, radix = {}, i
        for k, dist in d.items():
            lv = dist.levels()
            if lv is not None:
                out[k] = lv[radix % len(lv)]
                radix //= len(lv)
            else:
                out[k] = dist.draw(rng)
        return out

    def check_keys(self) -> None:
        """Each varied key must name a parameter of the scenario, and each value it can take must be
        of that parameter's kind (every choice value; the centre of a uniform, normal or grid): checked
        by resolving the scenario before any sample runs, so a misspelt key is refused, not recorded as
        every sample's error.  Whether a value is admissible for the run stays a per-sample result."""
        from ricl.verify import scenarios

        sc = scenarios.get(self.name)
        given = {set_key(x) for x in self.sets}
        for key, d in self.dists().items():
            if key in given:
                raise InputError(f"--vary {key}", f"is also given by --set ({key}=...): a key is set or varied, "
                                                  "not both")
            if d.kind == "choice":
                values = d.args
            else:   # normal(m, s): m; uniform(a, b) and grid(a, b, n): their centre
                values = [d.args[0] if d.kind == "normal" else (d.args[0] + d.args[1]) / 2]
            for v in values:
                try:
                    sc.resolve(list(self.sets) + [f"{key}={json.dumps(v)}"])
                except InputError as exc:
                    raise InputError(f"--vary {key}", f"{exc.field}: {exc.message}") from None

    def command(self, params: dict) -> str:
        """The ``ricl verify`` line that reproduces a sample."""
        sets = list(self.sets) + [f"{k}={json.dumps(v)}" for k, v in params.items()]
        return shlex.join(["ricl", "verify", self.name, *[a for s in sets for a in ("--set", s)]])


def _set_lines(spec: SweepSpec, params: dict) -> list[str]:
    return list(spec.sets) + [f"{k}={json.dumps(v)}" for k, v in params.items()]


def evaluate(spec_dict: dict, params: dict, only: str | None = None) -> dict:
    """Run the scenario at ``params`` and evaluate its claims (``only``: that one):
    {claims: {id: [verdict, margin]}, error}."""
    from ricl.verify import scenarios

    spec = SweepSpec(**spec_dict)
    t0 = time.perf_counter()
    sc = scenarios.get(spec.name)
    try:
        result = sc.run(sc.resolve(_set_lines(spec, params)))
        claims = {v.id: [v.verdict, v.margin] for v in sc.claims(result, only)}
        error = None
    except (InputError, ValueError, ArithmeticError, RuntimeError) as exc:   # refused or failed: recorded
        claims, error = {}, f"{type(exc).__name__}: {exc}"
    return {"params": params, "claims": claims, "error": error, "wall_s": time.perf_counter() - t0}


def evaluate_batch(spec_dict: dict, indices: list[int]) -> list[dict]:
    """One task: the samples ``indices`` of the sweep (module level, so Dask workers import it)."""
    spec = SweepSpec(**spec_dict)
    return [{"index": i, **evaluate(spec_dict, spec.params(i))} for i in indices]


# -- execution -----------------------------------------------------------------------------------
class _Serial:
    """The executor of the serial path: runs each task when its result is asked for."""

    workers = 1

    def map_unordered(self, fn: Callable, args: list) -> Iterator:
        for a in args:
            yield fn(*a)

    def close(self, timeout: float | None = None) -> None:
        pass


def _spawned() -> list:
    """This process's children that multiprocessing spawned (``spawn_main``): a local cluster's worker processes,
    not multiprocessing's own helpers (its resource tracker)."""
    import psutil

    out = []
    for child in psutil.Process().children():
        try:
            if "spawn_main" in " ".join(child.cmdline()):
                out.append(child)
        except psutil.Error:   # exited, or not readable yet
            pass
    return out


def _stop_children() -> None:
    """SIGKILL the local cluster's worker processes (:func:`_spawned`) and what they started."""
    import psutil

    for child in _spawned():
        try:
            for p in [*child.children(recursive=True), child]:
                p.kill()
        except psutil.Error:   # already gone
            pass


class _Dask:
    """The executor of the Dask path: tasks on a cluster, results as they finish."""

    def __init__(self, workers: int, scheduler: str | None):
        import dask
        from distributed import Client, LocalCluster

        if scheduler:
            check_scheduler(scheduler)
            try:
                self.cluster, self.client = None, Client(scheduler, timeout=10)
            except MemoryError:   # the reply announced an absurd message length: not a Dask scheduler
                raise InputError("--scheduler", f"{scheduler} answers, but not as a Dask scheduler") from None
            except (OSError, ValueError, TypeError) as exc:   # refused, unreachable, malformed
                raise InputError("--scheduler", f"cannot connect to {scheduler}: {type(exc).__name__}: "
                                 f"{str(exc).splitlines()[0] if str(exc) else 'no detail'}") from None
        else:
            # the workers start with Ctrl-C ignored (inherited, and then Python installs no KeyboardInterrupt
            # handler of its own): a terminal's SIGINT reaches the whole process group, and only this process
            # answers it, closing the cluster, with one line instead of a traceback from every worker
            before = signal.signal(signal.SIGINT, signal.SIG_IGN) if threading.current_thread() is \
                threading.main_thread() else None
            try:
                with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
                    self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                dashboard_address=None, silence_logs=50,
                                                preload=["ricl.verify.workers"])
            finally:
                if before is not None:
                    signal.signal(signal.SIGINT, before)
            self.client = Client(self.cluster)
        self.workers = max(len(self.client.scheduler_info().get("workers", {})), 1)

    def map_unordered(self, fn: Callable, args: list) -> Iterator:
        from distributed import as_completed

        futures = [self.client.submit(fn, *a, pure=False) for a in args]
        for fut in as_completed(futures):
            yield fut.result()

    def close(self, timeout: float | None = None) -> None:
        """Close the client and the local cluster; with ``timeout`` [s], each close waits at most that long (after an
        interruption, when the workers are already stopped)."""
        try:
            self.client.close(**({} if timeout is None else {"timeout": timeout}))
            if self.cluster is not None:
                self.cluster.close(**({} if timeout is None else {"timeout": timeout}))
        except Exception:
            if timeout is None:
                raise


class _LocalStart:
    """A LocalCluster of ``workers`` processes started in a thread, so that this process runs samples itself while
    the workers start (their imports take about a second, a sample of ch5-kobuki less).

    Ctrl-C is ignored only until the workers' processes exist: they inherit the ignored SIGINT at their fork (and
    then Python installs no KeyboardInterrupt handler of their own, see :class:`_Dask`), and this process answers
    it from then on, while it runs samples and while the cluster is still coming up."""

    def __init__(self, workers: int):
        self._box: dict = {}
        self._thread = threading.Thread(target=self._start, args=(workers,), daemon=True, name="ricl-dask-start")
        main = threading.current_thread() is threading.main_thread()
        before = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            self._thread.start()
            self._forked(workers)
        finally:
            if before is not None:
                signal.signal(signal.SIGINT, before)

    def _start(self, workers: int) -> None:
        try:
            self._box["executor"] = _Dask(workers, None)
        except BaseException as exc:   # handed to result(), in the caller's thread
            self._box["error"] = exc

    def _forked(self, workers: int, timeout: float = 60.0) -> None:
        """Wait until ``workers`` worker processes (multiprocessing's spawn_main) are children of this process."""
        deadline = time.monotonic() + timeout
        while self._thread.is_alive() and time.monotonic() < deadline:
            if len(_spawned()) >= workers:
                return
            time.sleep(0.005)

    def done(self) -> bool:
        return not self._thread.is_alive()

    def result(self, timeout: float | None = None) -> _Dask | _Serial:
        """The started executor (waiting for it); the start's own exception if it failed.  With ``timeout`` [s]
        (after an interruption), a start that has not ended by then, or that failed, gives a serial executor."""
        self._thread.join(timeout)
        if timeout is not None and (self._thread.is_alive() or "executor" not in self._box):
            return _Serial()
        if "error" in self._box:
            raise self._box["error"]
        return self._box["executor"]


def worker_environ() -> dict:
    """The environment Dask's nanny sets before it starts a local worker, without MALLOC_TRIM_THRESHOLD_.

    Dask sets that variable (65536) so that workers hand freed memory back to the system; setting it also
    turns off glibc's dynamic mmap threshold, so every array over 128 KiB is mapped and unmapped afresh, and a
    scenario allocates such arrays at every chunk of its run (benchmarks/bench_sweep.py compares a worker's
    samples with the serial path's).  The single-thread BLAS settings stay."""
    import dask
    import distributed  # noqa: F401  (its import loads the nanny's defaults into dask.config)

    env = dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {}
    return {k: v for k, v in env.items() if k != "MALLOC_TRIM_THRESHOLD_"}


_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://([^\s/:]+|\[[0-9a-fA-F:]+\]):(\d{1,5})/?$")


def check_scheduler(address: str) -> bool:
    """``address`` must read PROTOCOL://HOST:PORT; returns whether HOST is this machine (loopback)."""
    m = _ADDRESS.match(address.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise InputError("--scheduler", f"expected PROTOCOL://HOST:PORT, e.g. tcp://127.0.0.1:8786 or "
                         f"tls://scheduler.example:8786; got {address!r}")
    return m.group(2) in ("localhost", "127.0.0.1", "[::1]") or m.group(2).startswith("127.")


#: what a sweep says when Dask is asked for but missing
NO_DASK = ("dask.distributed is not installed (pip install 'dask[distributed]>=2024.1'; from a clone of ricl: pip "
           "install '.[dist]'): running serially")


def executor(workers: int = 1, scheduler: str | None = None, notes: list | None = None, *,
             overlap: bool = False):
    """Dask when asked for (workers > 1 or a scheduler) and installed; else the serial path.  With ``overlap`` a
    local cluster is returned while it starts (:class:`_LocalStart`)."""
    if workers > 1 or scheduler:
        try:
            if overlap and not scheduler:
                import distributed  # noqa: F401  (missing: the serial path, said at once)

                return _LocalStart(workers)
            return _Dask(workers, scheduler)
        except ImportError:
            if notes is not None:
                notes.append(NO_DASK)
    return _Serial()


def _read(path: Path, spec: SweepSpec) -> dict[int, dict]:
    """Finished samples of an earlier run of the same sweep (first record per index wins).

    The file must be a sweep file of this sweep: a header line ``{"sweep": ...}`` then one record per
    line.  A last line cut mid-record (an interrupted write) is removed, so that its sample runs again
    and the next record starts on a line of its own; anything else that is not a record is refused."""
    done: dict[int, dict] = {}
    if not path.exists() or path.stat().st_size == 0:
        return done
    if not path.is_file():
        raise InputError("--out", f"{path} is not a file")
    raw = path.read_bytes()

    def refuse(what: str):
        raise InputError("--out", f"{path} is not a ricl sweep file ({what}); give a new file, or the file of "
                         "an earlier run of this sweep to resume it")
    keep = raw.rfind(b"\n") + 1
    cut = raw[keep:]
    if cut:   # the last line was cut mid-write: ours only if it begins as a header or a record begins
        start = b'{"sweep"' if keep == 0 else b'{"index"'
        if not (cut.startswith(start) or start.startswith(cut)):
            refuse(f"its last line is neither complete nor a cut ricl record: {cut[:40]!r}")
    lines = raw[:keep].decode("utf-8", errors="replace").splitlines()
    if not lines:   # only a cut header: nothing finished yet
        os.truncate(path, 0)
        return done
    try:
        head = decode(lines[0], "json", "line 1")
    except json.JSONDecodeError:
        refuse(f"line 1 is not JSON: {lines[0][:40]!r}")
    except InputError as exc:
        refuse(f"line 1 {exc.message}")
    if not isinstance(head, dict) or not isinstance(head.get("sweep"), dict):
        refuse("line 1 is not a sweep header")
    mine = {k: v for k, v in asdict(spec).items() if k != "samples"}
    if head["sweep"] != mine:
        raise InputError("--out", f"{path} holds another sweep ({head['sweep']}); use another file")
    for n, line in enumerate(lines[1:], start=2):
        try:
            rec = decode(line, "json", f"line {n}")
        except json.JSONDecodeError:
            refuse(f"line {n} is not JSON")
        except InputError as exc:   # an integer too long, nesting too deep, a key twice
            refuse(f"line {n} {exc.message}")
        why = _record_problem(rec, spec)
        if why:
            refuse(f"line {n} is not a sample record of this sweep: {why}")
        done.setdefault(rec["index"], rec)
    if cut:   # drop the cut line, so that its sample runs again and the next record starts a line
        os.truncate(path, keep)
    return done


_VERDICTS = ("holds", "violated", "precondition-failed")


def _record_problem(rec, spec: SweepSpec) -> str | None:
    """What is wrong with a sample record read back (None: nothing): its index, its params (those the sweep's seed
    gives that index, so a record edited or from another sampler is caught), each claim's [verdict, margin], its
    error."""
    if not isinstance(rec, dict):
        return "not a table"
    index = rec.get("index")
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        return f"index {index!r} is not a sample number"
    params = rec.get("params")
    if not isinstance(params, dict):
        return "no params table"
    if index < spec.samples and json.loads(json.dumps(plain(spec.params(index)))) != params:
        return f"its params are not sample {index}'s of this sweep's seed"
    claims = rec.get("claims")
    if not isinstance(claims, dict):
        return "no claims table"
    for cid, v in claims.items():
        if not (isinstance(v, list) and len(v) == 2 and v[0] in _VERDICTS):
            return f"claim {cid!r} is not [verdict, margin]"
        try:
            _number(v[1])
        except (TypeError, ValueError):
            return f"claim {cid!r} has the margin {v[1]!r}"
    if not (rec.get("error") is None or isinstance(rec.get("error"), str)):
        return "its error is not text"
    if rec.get("digest") != _digest(rec):
        return "its digest does not match its index, params, verdicts and error (edited, or not written by ricl)"
    return None


def _digest(rec: dict) -> str:
    """SHA-256 of what a record says: its index, params, claims and error, as canonical JSON."""
    import hashlib

    said = {k: rec.get(k) for k in ("index", "params", "claims", "error")}
    return hashlib.sha256(json.dumps(plain(said), sort_keys=True).encode()).hexdigest()


def _locked(fh, path: Path) -> None:
    """Hold an exclusive lock on the open output ``fh`` while this sweep writes it: a second sweep on the same file is
    refused (two writers would interleave their records)."""
    try:
        import fcntl
    except ImportError:   # Windows: msvcrt locks a byte range
        import msvcrt

        try:
            msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)
        except OSError:
            raise InputError("--out", f"{path} is being written by another ricl sweep; wait for it, or give "
                             "another file") from None
        return
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        raise InputError("--out", f"{path} is being written by another ricl sweep; wait for it, or give another "
                         "file") from None


def run(spec: SweepSpec, *, workers: int = 1, scheduler: str | None = None, out: str | Path | None = None,
        batch: int | None = None, progress=None) -> dict:
    """Run (or resume) the sweep; returns the aggregate (see :func:`aggregate`)."""
    spec.check_keys()                     # validate before starting anything
    notes: list[str] = []
    path = Path(out) if out else None
    fh = None
    if path:   # locked before it is read: another sweep writing it is refused, not interleaved
        if path.exists() and not path.is_file():
            raise InputError("--out", f"{path} is not a file")
        fh = path.open("a")
        try:
            _locked(fh, path)
            done = _read(path, spec)
        except BaseException:
            fh.close()
            raise
    else:
        done = {}
    todo = [i for i in range(spec.samples) if i not in done]
    try:
        ex = executor(workers, scheduler, notes, overlap=len(todo) > 1)
    except BaseException:
        if fh:
            fh.close()
        raise
    t0 = time.perf_counter()
    interrupted = False
    try:
        size = batch or 1   # one sample per task: each finished sample is written and flushed at once
        batches = [todo[k:k + size] for k in range(0, len(todo), size)]
        if fh:
            new = path.stat().st_size == 0
            if new:
                fh.write(json.dumps({"sweep": {k: v for k, v in asdict(spec).items() if k != "samples"}}) + "\n")
        pace = Progress(spec.samples, "samples", progress if todo else None, done=spec.samples - len(todo))

        def keep(recs: list[dict]) -> None:
            for r in recs:
                done[r["index"]] = r
                if fh:
                    r = plain(r)
                    fh.write(json.dumps({**r, "digest": _digest(r)}) + "\n")
            if fh:
                fh.flush()
                os.fsync(fh.fileno())
            pace.update(len(recs))

        if isinstance(ex, _LocalStart):   # this process runs samples while the workers start
            while batches and not ex.done():
                keep(evaluate_batch(asdict(spec), batches.pop(0)))
            try:
                ex = ex.result()
            except ImportError:
                notes.append(NO_DASK)
                ex = _Serial()
        for recs in ex.map_unordered(evaluate_batch, [(asdict(spec), b) for b in batches]):
            keep(recs)
    except KeyboardInterrupt:
        # what had finished is written and flushed: the local workers are stopped at once, not asked to finish the
        # sample they run nor waited for while they start (on a loaded machine that wait outlasted a minute)
        interrupted = True
        _stop_children()
        raise
    finally:
        if fh:
            fh.close()
        wait = 10.0 if interrupted else None
        if isinstance(ex, _LocalStart):   # interrupted while the workers started: the cluster, once up, closed
            try:
                ex = ex.result(wait)
            except BaseException:
                ex = _Serial()
        ex.close(wait)
    agg = aggregate(spec, [done[i] for i in sorted(done) if i < spec.samples])
    agg.update({"workers": ex.workers, "path": "dask" if isinstance(ex, _Dask) else "serial",
                "resumed": spec.samples - len(todo), "wall_time_s": time.perf_counter() - t0, "notes": notes})
    return agg


def _number(margin) -> float | None:
    """A margin as recorded (a float, None, or "inf"/"-inf" once written to JSON); nan as None."""
    if isinstance(margin, str):
        margin = float(margin)
    return None if margin is None or math.isnan(margin) else float(margin)


def aggregate(spec: SweepSpec, records: list[dict], worst: int = 3) -> dict:
    """Per claim: counts by verdict, fraction holding (of holds + violated), worst margin and the
    ``worst`` lowest-margin samples with their reproducing command; errors listed by sample."""
    claims: dict[str, dict] = {}
    for r in records:
        for cid, (verdict, margin) in r["claims"].items():
            c = claims.setdefault(cid, {"holds": 0, "violated": 0, "precondition-failed": 0, "cases": []})
            c[verdict] += 1
            margin = _number(margin)
            if margin is not None:
                c["cases"].append((margin, r["index"], r["params"]))
    out = {}
    for cid, c in claims.items():
        n = c["holds"] + c["violated"]
        cases = sorted(c["cases"], key=lambda x: (x[0], x[1]))[:worst]
        out[cid] = {"holds": c["holds"], "violated": c["violated"], "precondition_failed": c["precondition-failed"],
                    "fraction_holds": c["holds"] / n if n else None,
                    "worst_margin": cases[0][0] if cases else None,
                    "worst": [{"index": i, "margin": m, "seed": spec.seed, "params": p, "command": spec.command(p)}
                              for m, i, p in cases]}
    errors = [{"index": r["index"], "error": r["error"], "command": spec.command(r["params"])}
              for r in records if r["error"]]
    return {"scenario": spec.name, "samples": len(records), "seed": spec.seed,
            "vary": {k: d.text() for k, d in spec.dists().items()}, "claims": out, "errors": errors}


# -- falsification ---------------------------------------------------------------------------
def falsify(spec: SweepSpec, claim: str, *, workers: int = 1, scheduler: str | None = None, maxiter: int = 20,
            popsize: int = 8, progress=None) -> dict:
    """Minimise ``claim``'s margin over the box of the uniform keys (differential evolution,
    seeded); stops at the first negative margin.  A sample where the claim is not asserted
    (precondition failed) or the run is refused counts as margin +1e6."""
    from scipy.optimize import differential_evolution

    from ricl.verify import scenarios

    ids = [c.id for c in scenarios.get(spec.name)._mod().CLAIMS]
    if claim not in ids:
        raise InputError("--falsify", f"{spec.name} has no claim {claim!r}; its claims: {', '.join(ids)}")
    dists = spec.dists()
    bad = [k for k, d in dists.items() if d.kind != "uniform"]
    if bad:
        raise InputError(f"--vary {bad[0]}", "falsification searches a box: give every varied key as uniform(a,b)")
    spec.check_keys()
    keys = list(dists)
    bounds = [tuple(dists[k].args) for k in keys]
    ex = executor(workers, scheduler)
    evals = {"n": 0}
    # differential evolution evaluates popsize * len(keys) points per generation, maxiter + 1 generations at most
    pace = Progress(popsize * len(keys) * (maxiter + 1), "evaluations", progress, bound=True)

    def margins(X) -> list[float]:
        X = np.atleast_2d(X)
        recs = list(ex.map_unordered(_margin_task, [(asdict(spec), claim, i, dict(zip(keys, map(float, x),
                                                                                     strict=True)))
                                                    for i, x in enumerate(X)]))
        recs.sort(key=lambda r: r[0])
        evals["n"] += len(recs)
        pace.update(len(recs), note=f"best margin so far {min(best['margin'], *(r[1] for r in recs)):.4g}")
        return [r[1] for r in recs]

    best = {"margin": np.inf, "x": None}

    def objective_map(fn, X):   # DE's `workers` hook: evaluate a whole population at once
        vals = margins(np.asarray(list(X)))
        for x, v in zip(X, vals, strict=True):
            if v < best["margin"]:
                best.update(margin=v, x=np.asarray(x, float))
        return vals

    t0 = time.perf_counter()
    try:
        differential_evolution(lambda x: 0.0, bounds, seed=spec.seed, maxiter=maxiter, popsize=popsize,
                               polish=False, updating="deferred", workers=objective_map,
                               callback=lambda *a, **k: best["margin"] < 0, tol=0.0)
    finally:
        ex.close()
    params = dict(zip(keys, map(float, best["x"]), strict=True))
    at = evaluate(asdict(spec), params)
    return {"scenario": spec.name, "claim": claim, "counterexample": bool(best["margin"] < 0),
            "margin": float(best["margin"]), "params": params, "seed": spec.seed, "command": spec.command(params),
            "evaluations": evals["n"], "claims_there": at["claims"], "error_there": at["error"],
            "wall_time_s": time.perf_counter() - t0}


def _margin_task(spec_dict: dict, claim: str, i: int, params: dict) -> tuple[int, float]:
    verdict, margin = evaluate(spec_dict, params, only=claim)["claims"].get(claim, [None, None])
    m = _number(margin)
    return i, (m if verdict in ("holds", "violated") and m is not None else 1e6)


def parse_vary(items: Iterable[str]) -> dict:
    """``KEY=DIST`` strings -> {key: dist text} (validated)."""
    out = {}
    for item in items:
        if "=" not in item:
            raise InputError("--vary", f"expected KEY=DIST, e.g. initial_pose.0=uniform(-0.5,0.5); got {item!r}")
        k, v = item.split("=", 1)
        if not k.strip():
            raise InputError("--vary", f"no key before '=' in {item!r}; expected KEY=DIST")
        Dist.parse(k.strip(), v)
        if k.strip() in out:
            raise InputError(f"--vary {k.strip()}", f"is varied twice ({out[k.strip()]!r}, then {v.strip()!r}); "
                             "give it once")
        out[k.strip()] = v.strip()
    return out

