"""Branch and bound over a box: prove g(x) < 0 (or <= 0) everywhere outside an excluded ball, find a state where it
fails, or say how much is left.

Each round bounds a batch of boxes at once (:class:`ricl.verify.certify.intervals.MeanValue`: the tighter of the
natural interval extension and the mean-value form); a box whose upper bound proves the inequality is kept for the
certificate, a box inside the ball is dropped, and the others are bisected across their widest side (measured in
the region's own widths).  The centre of every box bounded is also evaluated: where g(centre) breaks the
inequality, the point is confirmed with the rechecking evaluator's arb arithmetic and returned as a
counterexample.  Nothing is called ``certified`` before :func:`ricl.verify.certify.recheck.check_document` has accepted
the boxes, bounds and cover: the search's float intervals make it fast, the recheck makes it sound.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ricl.ocp import validate
from ricl.ocp.errors import InputError
from ricl.verify.certify import recheck as recheck_module
from ricl.verify.certify.intervals import MeanValue, scalar_sx

FORMS = ("natural", "mean-value")


@dataclass
class Certificate:
    """What :func:`certify` found.

    ``status``: "certified" (g < 0, or <= 0, on the region minus the ball, rechecked), "counterexample"
    (``counterexample``: a state outside the ball where g >= 0, or > 0, verified; ``value`` its enclosure of g) or
    "undecided" (``fraction`` of the region's volume outside dropped boxes certified; ``undecided`` the largest
    boxes left, as (lower, upper)).  ``boxes`` the certified boxes (lower, upper, bound, form); ``rechecked`` the
    recheck's verdict; ``seconds`` the time taken.
    """

    status: str
    g: ca.Function
    lower: np.ndarray
    upper: np.ndarray
    exclude: tuple | None
    strict: bool
    boxes: list = field(default_factory=list)
    counterexample: np.ndarray | None = None
    value: tuple | None = None
    fraction: float = 0.0
    undecided: list = field(default_factory=list)
    rechecked: str = ""
    seconds: float = 0.0
    bounded: int = 0

    @property
    def settled(self) -> bool:
        """Whether there is a file to recheck: the inequality certified, or a counterexample proved (an undecided
        search's boxes do not cover the region)."""
        return self.status in ("certified", "counterexample")

    def document(self) -> dict:
        """The certificate as the JSON document ``ricl certify --recheck`` reads."""
        import ricl

        return {
            "format": recheck_module.FORMAT, "version": 1, "ricl": ricl.__version__,
            "claim": f"g(x) {'<' if self.strict else '<='} 0 for every x in the region"
                     f"{' outside the closed ball exclude' if self.exclude else ''}",
            "status": self.status, "strict": self.strict,
            "region": {"lower": self.lower.tolist(), "upper": self.upper.tolist()},
            "exclude": None if self.exclude is None else {
                "center": [None if np.isnan(c) else float(c) for c in self.exclude[0]],
                "radius": float(self.exclude[1])},
            "function": {"name": self.g.name(), "inputs": int(self.g.numel_in(0)), "serialized": self.g.serialize()},
            "arithmetic": {"search": "float64 intervals, outward-rounded (numpy nextafter): natural extension and "
                                     "mean-value form",
                           "recheck": "float intervals whose endpoints are computed with arb ball arithmetic "
                                      "(python-flint, 80 bits) and rounded outward; the cover checked exactly"},
            "boxes": [{"lower": lo.tolist(), "upper": hi.tolist(), "bound": float(b), "form": FORMS[f]}
                      for lo, hi, b, f in self.boxes],
            "counterexample": None if self.counterexample is None else self.counterexample.tolist(),
            "fraction_certified": self.fraction, "seconds": self.seconds,
        }

    def save(self, path) -> None:
        """Write the certificate to ``path`` (a temporary file renamed over it: never half-written)."""
        from ricl.ocp.files import replaced

        with replaced(path) as fh:
            fh.write(json.dumps(self.document(), indent=1) + "\n")

    def summary(self) -> str:
        ball = "" if self.exclude is None else f" outside the ball of radius {self.exclude[1]:g} around the centre"
        if self.status == "certified":
            return (f"certified: g {'<' if self.strict else '<='} 0 on the box{ball} ({len(self.boxes)} boxes, "
                    f"rechecked with arb, {self.seconds:.2f} s)")
        if self.status == "counterexample":
            return (f"counterexample: g = [{self.value[0]:.6g}, {self.value[1]:.6g}] at x = "
                    f"{np.round(self.counterexample, 6).tolist()} ({self.seconds:.2f} s)")
        share = f"{100 * self.fraction:.3g}" if self.fraction < 0.999 else f"{min(100 * self.fraction, 99.9999):.6g}"
        return (f"undecided: {share} % of the region{ball} certified after {self.bounded} boxes "
                f"({self.seconds:.2f} s); largest undecided box {self._largest()}")

    def _largest(self) -> str:
        if not self.undecided:
            return "none"
        lo, hi = self.undecided[0]
        return f"[{np.round(lo, 6).tolist()}, {np.round(hi, 6).tolist()}]"


def _exclusion(exclude, n: int):
    """(centre with NaN for the free coordinates, radius): a centre entry None leaves that coordinate out of the
    distance, so the ball is a cylinder along it (an equilibrium set such as e = eta = 0 for every reference)."""
    if exclude is None:
        return None
    try:
        center, radius = exclude
        center = [np.nan if c is None else c for c in center]
    except (TypeError, ValueError):
        raise InputError("exclude", "must be (center, radius): the ball left out around an equilibrium (a centre "
                                    "entry None: any value of that coordinate)") from None
    c = np.asarray(center, float)
    if c.shape != (n,) or np.any(np.isinf(c)):
        raise InputError("exclude.center", f"must have {n} finite entries (or None); got {center!r}")
    return c, validate.positive("exclude.radius", radius)


def _distance2(lo, hi, ball, far: bool):
    """Squared distance from the ball's centre to each box's farthest (``far``) or centre point, free coordinates
    left out."""
    c = ball[0]
    used = ~np.isnan(c)
    cc = np.where(used, c, 0.0)
    if far:
        d = np.maximum((lo - cc) ** 2, (hi - cc) ** 2)
    else:
        d = (0.5 * (lo + hi) - cc) ** 2
    return np.sum(d[:, used], axis=1)


def certify(g, lower, upper, *, exclude=None, strict: bool = True, max_boxes: int = 200_000,
            time_limit: float = 60.0, min_width: float = 1e-9, batch: int = 2048, candidates=None) -> Certificate:
    """Prove g(x) < 0 (``strict``; else g(x) <= 0) for every x in the box [``lower``, ``upper``] outside the closed
    ball ``exclude`` = (center, radius), by branch and bound with interval arithmetic over g's expression graph.

    Parameters
    ----------
    g : casadi.Function
        One dense vector input (the state, everything else fixed) and one scalar output; an MX Function is
        expanded to SX.  Operations outside :data:`ricl.verify.certify.intervals.SUPPORTED` are refused by name.
    lower, upper : array_like
        The region's corners, finite, lower <= upper.
    exclude : (array_like, float), optional
        The ball left out (an equilibrium where g = 0, which no interval bound can prove negative).
    strict : bool, optional
        Prove g < 0 (default) or g <= 0.
    max_boxes : int, optional
        The most boxes bounded before the search stops undecided.
    time_limit : float, optional
        The most seconds before the search stops undecided.
    min_width : float, optional
        A box is not split below this fraction of the region's width in every dimension.
    batch : int, optional
        Boxes bounded per round.
    candidates : array_like, optional
        States to try first as counterexamples (a falsifier's worst states), each verified in arb arithmetic
        before it is returned; those outside the region or inside the ball are ignored.
    """
    g = scalar_sx(g)
    n = g.numel_in(0)
    lo0, hi0 = validate.vector("lower", lower, n), validate.vector("upper", upper, n)
    if np.any(lo0 > hi0):
        raise InputError("upper", f"must be >= lower in every entry; got lower {lo0.tolist()}, upper {hi0.tolist()}")
    ball = _exclusion(exclude, n)
    if not isinstance(strict, bool):
        raise InputError("strict", f"must be true or false, got {strict!r}")
    max_boxes = validate.integer("max_boxes", max_boxes, 1)
    time_limit = validate.positive("time_limit", time_limit)
    bound = MeanValue(g)
    t0 = time.perf_counter()
    for x0 in np.atleast_2d(np.asarray([] if candidates is None else candidates, float)).reshape(-1, n):
        inside = bool(np.all((lo0 <= x0) & (x0 <= hi0)))
        if ball is not None and inside:
            inside = float(_distance2(x0[None], x0[None], ball, far=False)[0]) > ball[1] ** 2
        v = recheck_module.point_value(g, x0) if inside else None
        if v is not None and (v[0] >= 0 if strict else v[0] > 0):
            return Certificate("counterexample", g, lo0, hi0, ball, strict, [], x0.copy(), v,
                               seconds=time.perf_counter() - t0, bounded=0)
    scale = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    volume = float(np.prod(scale))
    queue_lo, queue_hi = lo0[None].copy(), hi0[None].copy()
    kept, dropped_volume, bounded, stuck = [], 0.0, 0, []
    x = ca.SX.sym("x", n)
    point = ca.Function("g_point", [x], [g(x)])
    while queue_lo.shape[0]:
        if bounded >= max_boxes or time.perf_counter() - t0 > time_limit:
            break
        lo, hi = queue_lo[:batch], queue_hi[:batch]
        queue_lo, queue_hi = queue_lo[batch:], queue_hi[batch:]
        bounded += lo.shape[0]
        if ball is not None:
            inside = _distance2(lo, hi, ball, far=True) <= ball[1] ** 2 * (1 - 1e-12)
            dropped_volume += float(np.sum(np.prod((hi - lo)[inside] / scale, axis=1))) * volume
            lo, hi = lo[~inside], hi[~inside]
            if not lo.shape[0]:
                continue
        glo, ghi, form = bound.bounds(lo, hi)
        proved = ghi < 0 if strict else ghi <= 0
        for i in np.flatnonzero(proved):
            kept.append((lo[i].copy(), hi[i].copy(), _loosen(ghi[i]), form[i]))
        centres = 0.5 * (lo + hi)
        values = np.asarray(point.map(centres.shape[0])(centres.T)).ravel()
        bad = (values >= 0 if strict else values > 0) | (glo >= 0 if strict else glo > 0)
        if ball is not None:
            bad &= _distance2(lo, hi, ball, far=False) > ball[1] ** 2
        for i in np.flatnonzero(bad & ~proved):
            v = recheck_module.point_value(g, centres[i])
            if v[0] >= 0 if strict else v[0] > 0:   # verified: g's enclosure at the point is on the wrong side
                return Certificate("counterexample", g, lo0, hi0, ball, strict, kept, centres[i], v,
                                   seconds=time.perf_counter() - t0, bounded=bounded)
        rest = ~proved
        lo, hi = lo[rest], hi[rest]
        widths = (hi - lo) / scale
        d = np.argmax(widths, axis=1)
        small = widths[np.arange(d.size), d] < min_width
        stuck.extend(zip(lo[small], hi[small], strict=True))
        lo, hi, d = lo[~small], hi[~small], d[~small]
        mid = 0.5 * (lo[np.arange(d.size), d] + hi[np.arange(d.size), d])
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[np.arange(d.size), d] = mid
        right_lo[np.arange(d.size), d] = mid
        queue_lo = np.concatenate([queue_lo, lo, right_lo])
        queue_hi = np.concatenate([queue_hi, left_hi, hi])
    seconds = time.perf_counter() - t0
    certified_volume = sum(float(np.prod((b[1] - b[0]) / scale)) for b in kept) * volume
    fraction = certified_volume / max(volume - dropped_volume, 1e-300) if volume > 0 else 0.0
    open_boxes = [*stuck, *zip(queue_lo, queue_hi, strict=True)]
    if open_boxes:
        open_boxes.sort(key=lambda b: -float(np.prod((b[1] - b[0]) / scale)))
        return Certificate("undecided", g, lo0, hi0, ball, strict, kept, fraction=min(fraction, 1.0),
                           undecided=open_boxes[:10], seconds=seconds, bounded=bounded)
    cert = Certificate("certified", g, lo0, hi0, ball, strict, kept, fraction=1.0, seconds=seconds, bounded=bounded)
    verdict = recheck_module.check_document(cert.document())
    cert.seconds = time.perf_counter() - t0
    if not verdict.valid:   # the float search's bound did not survive the rigorous evaluator
        cert.status, cert.rechecked = "undecided", verdict.reason
        cert.undecided = [] if verdict.box is None else [(kept[verdict.box][0], kept[verdict.box][1])]
        cert.fraction = 0.0
        return cert
    cert.rechecked = verdict.reason
    return cert


def _loosen(u: float) -> float:
    """The bound written for a box: the search's upper bound loosened by a millionth of itself, so that the
    recheck's own (independently rounded) bound, a few ulps away, still lies below it."""
    return float(u + abs(u) * 1e-6)
