"""Reading a run folder's metrics.jsonl, for the study, A/B and timing scripts.

A run in progress may have a torn last line (a write cut short by a stop): it is left out.
Any other line that does not parse is an error naming the file and line.
"""
import json
from pathlib import Path


def read_rows(path):
    """Every metrics row of PATH (a metrics.jsonl, or a run folder holding one), in order."""
    path = Path(path)
    if path.is_dir():
        path = path / "metrics.jsonl"
    lines = path.read_text().splitlines()
    rows = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as e:
            if n == len(lines):
                break  # the torn last line of a run in progress
            raise ValueError(f"{path}:{n}: not a JSON metrics row ({e})") from e
    return rows


def tests(rows):
    """The rows with a test phase and its normalized return."""
    return [r for r in rows if r.get("tested") and isinstance(r.get("normalized_return"), (int, float))]


def first_test_at_least(rows, nr):
    """The first test row whose normalized return is at least NR, or None."""
    return next((r for r in tests(rows) if r["normalized_return"] >= nr), None)


def untested_after_first(rows):
    """The rows of iterations after the first without a test phase (throughput figures)."""
    return [r for r in rows if r.get("iteration", 0) > 1 and not r.get("tested", False)]
