"""Evaluation speed of the canonical form against scipy (compiled), the peers, and the
floor: the least work the job needs in numpy.

The floor of an evaluation (``_floor_horner``): with the segment of every parameter
and its local u already known (the lookup is left out, so this bounds from below), per
monomial coefficient and coordinate one spread of the segment's value over the points
(a gather; for sorted parameters a repeat over each segment's run, which is cheaper),
one multiply and one add (numpy has no fused multiply-add ufunc), in cache-sized
blocks, into the (n, d) result. Anything in
numpy that evaluates a piecewise polynomial does at least that. For one parameter the
floor is the same work in Python floats plus the one numpy array of the result.

Curves: a uniform Catmull-Rom of 1,000 cubic segments through a 3-D random walk, at
1e6 parameters in random order and sorted, and at one number; a rational NURBS of
degree 3 on 100 random points, random knots and weights, at 1e5 random parameters.

Every time is the best of several rounds in this process; in each round every
candidate of a section runs once, in turn (``best_of``). The clock is this thread's
CPU time (every candidate is single-threaded), so the time other jobs hold the shared
cores is left out; wall time on a loaded machine moved the ratios by 2x between runs.
"""

from __future__ import annotations

import time
from bisect import bisect_right

import numpy as np

from addon.core import NURBS, CatmullRom

from .timing import Row, best_of, best_time

RUNS = 9
CLOCK = time.thread_time  # CPU time of this thread: every candidate here is single-threaded
BLOCK = 8192


def _soa_horner(coef: list[np.ndarray], breaks: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Plain numpy, structure of arrays, one coefficient array (m, d) per power: the
    bench's older baseline."""
    seg = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, len(breaks) - 2)
    u = ((t - breaks[seg]) / (breaks[seg + 1] - breaks[seg]))[:, None]
    out = coef[0][seg]
    for c in coef[1:]:
        out = out * u + c[seg]
    return out


def _block_picks(seg: np.ndarray, sorted_runs: bool) -> list:
    """Per block of ``BLOCK`` parameters, the cheapest numpy way to spread a per-segment
    row (m,) over the block's points, given their segments: a gather (``row[seg]``) for
    any order, or, for sorted parameters, the row's slice repeated over each run."""
    picks = []
    for i in range(0, seg.size, BLOCK):
        s = seg[i : i + BLOCK]
        if sorted_runs:
            lo = int(s[0])
            runs = np.bincount(s - lo)
            picks.append(lambda row, lo=lo, runs=runs: np.repeat(row[lo : lo + runs.size], runs))
        else:
            picks.append(lambda row, s=s: row[s])
    return picks


def _floor_horner(table: np.ndarray, picks: list, u: np.ndarray, weighted: bool = False) -> np.ndarray:
    """The floor: table (p+1, D, m) monomial rows, u (n,) and the per-block picks
    (``_block_picks``) given; per coefficient one pick, one multiply and one add, in
    blocks of ``BLOCK``; rational: D - 1 divisions."""
    n, dim = u.size, table.shape[1] - weighted
    out = np.empty((n, dim))
    for k, i in enumerate(range(0, n, BLOCK)):
        pick, uu, o = picks[k], u[i : i + BLOCK], out[i : i + BLOCK]
        cols = []
        for j in range(table.shape[1]):
            acc = pick(table[0, j])
            for row in table[1:, j]:
                acc *= uu
                acc += pick(row)
            cols.append(acc)
        for j in range(dim):
            if weighted:
                np.divide(cols[j], cols[-1], out=o[:, j])
            else:
                o[:, j] = cols[j]
    return out


def _monomial_table(ctrl: np.ndarray) -> np.ndarray:
    """(4, D, m) monomial coefficients (highest power first) of cubic Bezier segments."""
    p0, p1, p2, p3 = (ctrl[:, i] for i in range(4))
    coef = np.stack([-p0 + 3 * p1 - 3 * p2 + p3, 3 * p0 - 6 * p1 + 3 * p2, -3 * p0 + 3 * p1, p0])
    return np.ascontiguousarray(coef.transpose(0, 2, 1))


def _cubic_rows() -> list[Row]:
    from scipy.interpolate import PPoly

    rng = np.random.default_rng(1)
    pts = np.cumsum(rng.normal(size=(1001, 3)), axis=0)
    curve = CatmullRom(pts, alpha=0.0)  # 1,000 cubic segments, unit spacing
    t = rng.uniform(*curve.domain, 1_000_000)
    t_sorted = np.sort(t)
    ctrl = curve.control_points
    table = _monomial_table(ctrl)
    breaks = curve.breakpoints
    h = np.diff(breaks)
    # scipy's compiled piecewise polynomial of the same curve: coefficients in (t - t_i)
    ppoly = PPoly(table.transpose(0, 2, 1) / (h[None, :, None] ** np.arange(3, -1, -1)[:, None, None]), breaks)
    rows: list[Row] = []
    for order, tt in (("random", t), ("sorted", t_sorted)):
        sec = f"eval cubic {order} 1e6"
        seg = np.clip(np.searchsorted(breaks, tt, side="right") - 1, 0, curve.n_segments - 1)
        u = (tt - breaks[seg]) / h[seg]
        picks = _block_picks(seg, order == "sorted")
        floor_name = f"numpy floor: {'repeat' if order == 'sorted' else 'gather'}+mul+add per coef (lookup given)"
        best = best_of({
            "ppoly": lambda tt=tt: ppoly(tt),
            "ours": lambda tt=tt: curve(tt),
            "floor": lambda p=picks, u=u: _floor_horner(table, p, u),
            "soa": lambda tt=tt: _soa_horner(list(table.transpose(0, 2, 1)), breaks, tt),
        }, RUNS, clock=CLOCK)
        goal = "<= 1.5x" if order == "random" else "<= 2x"
        base = "scipy PPoly (baseline)"
        rows += [
            Row(sec, base, best["ppoly"], floor=floor_name, runs=RUNS),
            Row(sec, "spline_motion curve(t)", best["ours"], base, floor=floor_name, runs=RUNS,
                extra={"max_diff_ppoly": float(np.abs(curve(tt) - ppoly(tt)).max()), "goal": goal}),
            Row(sec, floor_name, best["floor"], base, runs=RUNS,
                extra={"max_diff_ours": float(np.abs(curve(tt) - _floor_horner(table, picks, u)).max())}),
            Row(sec, "numpy SoA Horner, (n, d) layout (older baseline)", best["soa"], base, floor=floor_name,
                runs=RUNS),
        ]
        if order == "random":
            rows += _peer_rows(curve, pts, ctrl, t, sec)
    return rows + _scalar_rows(curve, ppoly)


def _scalar_rows(curve, ppoly) -> list[Row]:
    """One parameter, one call: ``curve(0.3)``."""
    breaks = curve.breakpoints.tolist()
    inv_h = (1.0 / np.diff(curve.breakpoints)).tolist()
    coef = np.stack(_monomial_table(curve.control_points).transpose(2, 0, 1))  # (m, 4, D)

    def floor(t=0.3):
        seg = min(bisect_right(breaks, t) - 1, len(inv_h) - 1)
        u = (t - breaks[seg]) * inv_h[seg]
        c = coef[seg].tolist()
        acc = c[0]
        for row in c[1:]:
            acc = [x * u + y for x, y in zip(acc, row)]
        return np.array(acc)

    sec = "eval cubic one t"
    floor_name = "floor: bisect + Horner in floats + np.array"
    base = "scipy PPoly(0.3) (baseline)"
    number = 2000
    best = best_of({"ppoly": lambda: ppoly(0.3), "ours": lambda: curve(0.3), "floor": floor}, RUNS, number, clock=CLOCK)
    assert np.abs(floor() - curve(0.3)).max() < 1e-12
    return [
        Row(sec, base, best["ppoly"], floor=floor_name, runs=RUNS),
        Row(sec, "spline_motion curve(0.3)", best["ours"], base, floor=floor_name, runs=RUNS,
            extra={"max_diff_ppoly": float(np.abs(curve(0.3) - ppoly(0.3)).max()), "goal": "<= 2x",
                   "calls_per_run": number}),
        Row(sec, floor_name, best["floor"], base, runs=RUNS),
    ]


def _peer_rows(curve, pts, ctrl, t, sec: str) -> list[Row]:
    """The pure-Python peers, timed on 2,000 parameters and scaled."""
    import splines
    from geomdl import BSpline as GB

    peer = splines.CatmullRom(pts)
    sub = t[:2000]
    scale = t.size / sub.size
    rows = [Row(sec, "splines.CatmullRom.evaluate", best_time(lambda: peer.evaluate(sub), 2) * scale,
                "spline_motion curve(t)", scale,
                {"max_diff": float(np.abs(peer.evaluate(sub) - curve(sub)).max())}, runs=2)]
    # geomdl has no Catmull-Rom: the same 1,000 Bezier segments as a degree-3 B-spline with triple knots
    g = GB.Curve()
    g.degree = 3
    g.ctrlpts = np.concatenate([ctrl[:, :3].reshape(-1, 3), ctrl[-1:, 3]]).tolist()
    g.knotvector = np.concatenate([[0.0], np.repeat(np.arange(1001.0), 3), [1000.0]]).tolist()
    gsub = (sub / 1000.0).tolist()
    rows.append(Row(sec, "geomdl evaluate_list", best_time(lambda: g.evaluate_list(gsub), 1) * scale,
                    "spline_motion curve(t)", scale,
                    {"max_diff": float(np.abs(np.array(g.evaluate_list(gsub)) - curve(sub)).max())}, runs=1))
    return rows


def _nurbs_rows() -> list[Row]:
    from scipy.interpolate import BSpline as SB

    rng = np.random.default_rng(2)
    n, p = 100, 3
    pts = rng.normal(size=(n, 3))
    w = rng.uniform(0.3, 3.0, n)
    knots = np.concatenate([np.zeros(p + 1), np.sort(rng.uniform(0, 1, n - p - 1)), np.ones(p + 1)])
    curve = NURBS(pts, p, knots, w)
    t = rng.uniform(0, 1, 100_000)
    hom = SB(knots, np.concatenate([pts * w[:, None], w[:, None]], axis=1), p)

    def scipy_eval():
        h = hom(t)
        return h[:, :3] / h[:, 3:]

    # the floor on the same rational Bezier segments (homogeneous monomial rows)
    ctrl, wts, breaks = curve.control_points, curve.weights, curve.breakpoints
    table = _monomial_table(np.concatenate([ctrl * wts[..., None], wts[..., None]], axis=-1))
    seg = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, curve.n_segments - 1)
    u = (t - breaks[seg]) / np.diff(breaks)[seg]

    sec = "eval NURBS deg3 1e5"
    base = "scipy BSpline homog. (baseline)"
    floor_name = "numpy floor: gather+mul+add per coef, 3 divisions"
    picks = _block_picks(seg, False)
    best = best_of({"scipy": scipy_eval, "ours": lambda: curve(t),
                    "floor": lambda: _floor_horner(table, picks, u, weighted=True)}, RUNS, clock=CLOCK)
    rows = [
        Row(sec, base, best["scipy"], floor=floor_name, runs=RUNS),
        Row(sec, "spline_motion curve(t)", best["ours"], base, floor=floor_name, runs=RUNS,
            extra={"max_diff": float(np.abs(curve(t) - scipy_eval()).max()), "goal": "<= 1.2x"}),
        Row(sec, floor_name, best["floor"], base, runs=RUNS,
            extra={"max_diff_ours": float(np.abs(curve(t) - _floor_horner(table, picks, u, True)).max())}),
        Row(sec, "spline_motion construction", best_time(lambda: NURBS(pts, p, knots, w), 5), runs=5),
    ]
    from geomdl import NURBS as GN

    g = GN.Curve()
    g.degree = p
    g.ctrlpts = pts.tolist()
    g.weights = w.tolist()
    g.knotvector = knots.tolist()
    sub = t[:2000]
    scale = t.size / sub.size
    rows.append(Row(sec, "geomdl NURBS evaluate_list", best_time(lambda: g.evaluate_list(sub.tolist()), 1) * scale,
                    "spline_motion curve(t)", scale,
                    {"max_diff": float(np.abs(np.array(g.evaluate_list(sub.tolist())) - curve(sub)).max())}, runs=1))
    return rows


def run() -> list[Row]:
    return _cubic_rows() + _nurbs_rows()
