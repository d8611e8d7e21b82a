"""Run every benchmark module in one process; print one table; write results.json.

Usage: python -m bench [name ...]   (names filter the modules, e.g. ``eval``)
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import platform
import sys
from pathlib import Path

from .timing import Row

HERE = Path(__file__).parent


def _modules(filters: list[str]) -> list[str]:
    names = sorted(m.name for m in pkgutil.iter_modules([str(HERE)]) if m.name.startswith("bench_"))
    if filters:
        names = [n for n in names if any(f in n for f in filters)]
    return names


def _over(row: Row, other: str | None, by_key: dict) -> float | None:
    """row's time over that of the row named ``other`` in its section (None if absent)."""
    if other is None or (row.section, other) not in by_key:
        return None
    base = by_key[(row.section, other)].seconds
    return row.seconds / base if base > 0 else None


_COLUMNS = {"section", "name", "seconds", "baseline", "ratio", "floor", "x_floor", "runs", "scaled_from_subset"}


def _ratios(rows: list[Row]) -> list[dict]:
    out = []
    by_key = {(r.section, r.name): r for r in rows}
    for r in rows:
        out.append(
            {"section": r.section, "name": r.name, "seconds": r.seconds, "baseline": r.baseline,
             "ratio": _over(r, r.baseline, by_key), "floor": r.floor, "x_floor": _over(r, r.floor, by_key),
             "runs": r.runs, "scaled_from_subset": r.scale != 1.0, **r.extra}
        )
    return out


def main(argv: list[str]) -> int:
    rows: list[Row] = []
    for name in _modules(argv):
        mod = importlib.import_module(f"bench.{name}")
        print(f"running {name} ...", file=sys.stderr, flush=True)
        rows.extend(mod.run())
    results = _ratios(rows)
    section = None
    print(f"{'section':<24} {'case':<52} {'time':>11} {'x baseline':>12} {'x floor':>8} {'runs':>4}  figures")
    for r in results:
        if r["section"] != section:
            section = r["section"]
            print("-" * 120)
        ratio = "" if r["ratio"] is None else f"{r['ratio']:.3g} x {r['baseline']}"
        floor = "" if r["x_floor"] is None else f"{r['x_floor']:.3g}"
        runs = f"{r['runs']}" if r["runs"] else ""
        figs = ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()
                         if k not in _COLUMNS)
        star = "*" if r["scaled_from_subset"] else " "
        print(f"{r['section']:<24} {r['name']:<52} {r['seconds'] * 1e3:>9.3f}ms{star} {ratio:>12} {floor:>8} "
              f"{runs:>4}  "
              f"{figs}")
    print("* timed on a subset and scaled to the full task")
    print("time: the best of `runs` runs in this process (candidates of a section run in turn each round); "
          "x floor: over the section's floor row, the least work the job needs; "
          "eval and arclength time this thread's CPU time, the others wall time")
    meta = {"python": platform.python_version(), "machine": platform.machine(), "processor": platform.processor()}
    (HERE / "results.json").write_text(json.dumps({"meta": meta, "rows": results}, indent=1) + "\n")
    print(f"wrote {HERE / 'results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
