"""10,000 points equally spaced in arc length on a centripetal Catmull-Rom through 200
random 3-D points: ours, plain evaluation, splines.UnitSpeedAdapter, the article's method.

Every row reports ``max_spacing_error``: max |step / (L / (n - 1)) - 1| over its steps
(and ``max_position_error``: max |s(t_i) - i L / (n - 1)| / L over some samples),
each step measured by an independent fine reference (Gauss-Legendre, 24 nodes, on every
piece between consecutive parameters and the curve's breakpoints; L the same reference
summed over 20,000 equal parameter steps). Peers too slow for 10,000 points are timed on
consecutive pairs of the same targets and scaled (marked * in the table).

The floor is the least work the job needs: the speed once at each Gauss node of the
final table (no adaptive refinement, no inversion), then the 10,000 points. Our rows
are the best of ``RUNS`` rounds in this process, run in turn in each round, in this
thread's CPU time (single-threaded work: the time other jobs hold the cores is left out).
"""

from __future__ import annotations

import time

import numpy as np
import splines

from addon.core import CatmullRom
from addon.core.arclength import ArcLengthTable, equal_arc_parameters

from . import article_baseline
from .timing import Row, best_of, best_time

SECTION = "arclength equal-arc"
N = 10_000
EVAL = "curve(t) at 10,000 parameters"
OURS = "ours: table + 10,000 equal-arc points"
FLOOR = "floor: speed at the table's Gauss nodes + the points"
RUNS = 15


def _fine_reference(curve, t: np.ndarray) -> np.ndarray:
    """Arc length of each step between consecutive parameters (independent of the table)."""
    x, w = np.polynomial.legendre.leggauss(24)
    x, w = 0.5 * (x + 1), 0.5 * w
    inner = curve.breakpoints[(curve.breakpoints > t.min()) & (curve.breakpoints < t.max())]
    cuts = np.unique(np.concatenate([t, inner]))
    pieces = np.diff(cuts)
    lengths = (curve.speed(cuts[:-1, None] + pieces[:, None] * x) @ w) * pieces
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    return np.diff(cum[np.searchsorted(cuts, t)])


def _position_error(curve, t: np.ndarray, index: np.ndarray, grid: np.ndarray, cum: np.ndarray) -> float:
    """Max |s_ref(t_i) - i L / (n - 1)| / L: how far each sample lies from where the i-th
    of n equally spaced points belongs (the reference from a fine grid of parameters)."""
    k = np.clip(np.searchsorted(grid, t, side="right") - 1, 0, grid.size - 2)
    s_ref = cum[k] + np.array([_fine_reference(curve, np.array([grid[j], ti]))[0] for j, ti in zip(k, t)])
    length = cum[-1]
    return float(np.abs(s_ref - index * length / (N - 1)).max() / length)


def _pair_errors(curve, t_pairs: np.ndarray, step: float) -> float:
    """Max spacing error over pairs of consecutive samples, t_pairs (k, 2)."""
    return max(abs(float(_fine_reference(curve, np.sort(p))[0]) / step - 1.0) for p in t_pairs)


def _time_once(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def run() -> list[Row]:
    rng = np.random.default_rng(7)
    points = rng.random((200, 3))
    curve = CatmullRom(points, alpha=0.5)
    a, b = curve.domain
    grid = np.linspace(a, b, 20_001)  # pieces of 1/20,000 of the curve
    cum = np.concatenate([[0.0], np.cumsum(_fine_reference(curve, grid))])
    length = float(cum[-1])
    step = length / (N - 1)
    rows: list[Row] = []

    # plain evaluation at 10,000 parameters: the yardstick (the goal is ~20x of it)
    t_uniform = np.linspace(a, b, N)

    # ours: build the table and sample (fresh table each call, so nothing cached)
    def ours():
        table = ArcLengthTable(curve)
        return curve(equal_arc_parameters(table, N))

    table = ArcLengthTable(curve)
    # the floor: the speed once at each Gauss node of the final table, and the N points
    gauss = 0.5 * (np.polynomial.legendre.leggauss(8)[0] + 1.0)  # the table's 8 nodes per panel, on [0, 1]
    nodes = (table.panel_t[:-1, None] + np.diff(table.panel_t)[:, None] * gauss).ravel()

    def floor():
        curve.speed(nodes)
        return curve(t_uniform)

    best = best_of({"eval": lambda: curve(t_uniform), "ours": ours,
                    "sample": lambda: curve(equal_arc_parameters(table, N)),
                    "build": lambda: ArcLengthTable(curve), "floor": floor}, RUNS, clock=time.thread_time)
    rows.append(Row(SECTION, EVAL, best["eval"], runs=RUNS))
    t_ours_param = equal_arc_parameters(table, N)
    err_ours = float(np.abs(_fine_reference(curve, t_ours_param) / step - 1.0).max())
    round_trip = float(np.abs(table.s(t_ours_param) - np.linspace(0, table.length, N)).max() / table.length)
    few = np.linspace(0, N - 1, 200).astype(int)
    pos_ours = _position_error(curve, t_ours_param[few], few, grid, cum)
    rows.append(Row(SECTION, OURS, best["ours"], baseline=EVAL, floor=FLOOR, runs=RUNS,
                    extra={"max_spacing_error": err_ours, "max_position_error": pos_ours, "round_trip": round_trip,
                           "panels": table.n_panels}))
    rows.append(Row(SECTION, "ours: 10,000 points from a built table", best["sample"], baseline=EVAL, runs=RUNS))
    rows.append(Row(SECTION, "ours: table build alone", best["build"], baseline=EVAL, runs=RUNS))
    rows.append(Row(SECTION, FLOOR, best["floor"], baseline=EVAL, runs=RUNS, extra={"nodes": nodes.size}))

    # ours through the bare speed protocol (how rotation curves use it)
    class SpeedOnly:
        domain, breakpoints, cyclic = curve.domain, curve.breakpoints, False
        speed = staticmethod(lambda t: curve.speed(t))  # a plain function: no Bezier-form mark

    def protocol():
        return equal_arc_parameters(ArcLengthTable(SpeedOnly()), N)

    t_proto = best_time(protocol, repeat=3, min_time=0.3)
    err_proto = float(np.abs(_fine_reference(curve, protocol()) / step - 1.0).max())
    rows.append(Row(SECTION, "ours via speed(t) only: table + 10,000 params", t_proto, baseline=EVAL,
                    extra={"max_spacing_error": err_proto}))

    # splines.UnitSpeedAdapter: build once, then 50 consecutive pairs of the same targets
    def build_peer():
        return splines.UnitSpeedAdapter(splines.CatmullRom(points, alpha=0.5, endconditions="natural"))

    t_peer_build = _time_once(build_peer)
    peer = build_peer()
    grid_end = peer.grid[-1]
    targets = np.linspace(0.0, grid_end, N)
    starts = np.linspace(0, N - 3, 50).astype(int)  # not the last target: the peer raises at s = L
    subset = np.concatenate([starts, starts + 1])
    try:
        peer.evaluate(float(grid_end))
        raises_at_end = 0
    except ValueError:
        raises_at_end = 1
    start = time.perf_counter()
    peer_eval = np.asarray(peer.evaluate(targets[subset]))
    t_peer_sub = time.perf_counter() - start
    t_peer = np.array([peer._s2t(float(targets[i])) for i in subset])  # the parameters evaluate() found
    assert np.allclose(peer_eval, curve(t_peer), atol=1e-9), "splines' curve differs from ours"
    scale = N / subset.size
    err_peer = _pair_errors(curve, np.stack([t_peer[: starts.size], t_peer[starts.size :]], axis=1), step)
    t_peer_total = t_peer_build + t_peer_sub * scale
    rows.append(Row(SECTION, "splines.UnitSpeedAdapter: build + 10,000 points", t_peer_total, baseline=OURS,
                    scale=scale, extra={"max_spacing_error": err_peer, "error_vs_ours": err_peer / err_ours,
                                        "max_position_error": _position_error(curve, t_peer, subset, grid, cum),
                                        "raises_at_L": raises_at_end}))

    # the article's method at its default tolerance: 2 consecutive pairs
    starts = np.array([N // 3, (2 * N) // 3])
    subset = np.concatenate([starts, starts + 1])
    start = time.perf_counter()
    t_art = article_baseline.equal_arc_parameters(curve, N, indices=subset)
    t_art_sub = time.perf_counter() - start
    scale = N / subset.size
    err_art = _pair_errors(curve, np.stack([t_art[:2], t_art[2:]], axis=1), step)
    art_length = article_baseline.chord_length(curve, a, b)
    rows.append(Row(SECTION, f"article: chords + bisection, tol {article_baseline.DEFAULT_TOL:g}", t_art_sub * scale,
                    baseline=OURS, scale=scale,
                    extra={"max_spacing_error": err_art, "error_vs_ours": err_art / err_ours,
                           "max_position_error": _position_error(curve, t_art, subset, grid, cum),
                           "length_error": abs(art_length / length - 1.0)}))
    return rows
