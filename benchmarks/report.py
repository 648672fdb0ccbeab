"""What every benchmark shares: statistics of timings, results as dicts, a text table."""

from __future__ import annotations

import gc
import json
import os
import platform
import subprocess
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


def statistics_us(nanoseconds: np.ndarray) -> dict[str, float]:
    """Median, p90, p99, mean and min [us] of per-call times [ns]."""
    values = np.asarray(nanoseconds, dtype=float) / 1e3
    return {
        "median_us": float(np.median(values)),
        "p90_us": float(np.percentile(values, 90)),
        "p99_us": float(np.percentile(values, 99)),
        "mean_us": float(values.mean()),
        "min_us": float(values.min()),
        "count": int(values.size),
    }


def median_call_us(function: Callable[[], object], count: int = 2000) -> float:
    """Median time [us] of one call of function(), timed alone `count` times after count/10 warm-up calls."""
    clock = time.perf_counter_ns
    for _ in range(count // 10):
        function()
    times = np.empty(count, dtype=np.int64)
    for index in range(count):
        start = clock()
        function()
        times[index] = clock() - start
    return float(np.median(times)) / 1e3


def statistics_ms(nanoseconds: np.ndarray) -> dict[str, Any]:
    """Count, median, p99 and max [ms] of intervals or latencies [ns] (count only when empty)."""
    values = np.asarray(nanoseconds, dtype=float) / 1e6
    if values.size == 0:
        return {"count": 0}
    return {
        "count": int(values.size),
        "median_ms": float(np.median(values)),
        "p99_ms": float(np.percentile(values, 99)),
        "max_ms": float(values.max()),
    }


@contextmanager
def collector_off() -> Iterator[None]:
    """Collect once, freeze the survivors and keep the collector off while timing."""
    gc.collect()
    gc.freeze()
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
        gc.unfreeze()


def target(what: str, value: float, limit: float, unit: str, at_most: bool) -> dict[str, Any]:
    """A target line: `what` = value, met if value <= limit (at_most) or >= limit."""
    met = value <= limit if at_most else value >= limit
    return {
        "what": what,
        "value": value,
        "limit": limit,
        "unit": unit,
        "comparison": "<=" if at_most else ">=",
        "met": bool(met),
    }


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        if value == 0.0 or 0.01 <= abs(value) < 1e5:
            return f"{value:.2f}" if abs(value) < 100 else f"{value:.1f}"
        return f"{value:.3g}"
    return str(value)


def table(rows: list[dict[str, Any]], columns: list[tuple[str, str]]) -> str:
    """rows as a text table; columns are (key, heading)."""
    cells = [[heading for _, heading in columns]]
    cells += [[_cell(row.get(key, "")) for key, _ in columns] for row in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(columns))]
    lines = []
    for index, line in enumerate(cells):
        first = line[0].ljust(widths[0])
        lines.append("  ".join([first] + [cell.rjust(width) for cell, width in zip(line[1:], widths[1:], strict=True)]))
        if index == 0:
            lines.append("  ".join("-" * width for width in widths))
    return "\n".join(lines)


def format_targets(targets: list[dict[str, Any]]) -> str:
    return "\n".join(
        f"  target {t['what']}: {_cell(t['value'])} {t['unit']} {t['comparison']} {_cell(t['limit'])} {t['unit']}"
        f" -> {'MET' if t['met'] else 'NOT MET'}"
        + (f" (floor {_cell(t['floor'])} {t['unit']}, ours/floor {_cell(t.get('ratio'))})" if "floor" in t else "")
        for t in targets
    )


def machine() -> dict[str, Any]:
    """Where and when the figures were taken."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).parent,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = ""
    return {
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "git_commit": commit,
    }


def write_json(path: Path, results: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")


def render(section: dict[str, Any]) -> str:
    """A benchmark's result as text: title, table, further tables (each a title, columns and rows), targets, notes."""
    parts = [f"== {section['title']} ==", table(section["rows"], [tuple(c) for c in section["columns"]])]
    for extra in section.get("tables", []):
        parts += [f"-- {extra['title']} --", table(extra["rows"], [tuple(c) for c in extra["columns"]])]
    if section.get("targets"):
        parts.append(format_targets(section["targets"]))
    parts += [f"  {note}" for note in section.get("notes", [])]
    return "\n".join(parts)
