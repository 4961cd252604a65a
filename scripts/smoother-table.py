#!/usr/bin/env python3
"""ekf-smoother against ekf, run by run: a Markdown table of the medians over the runs
of each metric for both, and on how many runs the smoother did better.

Reads shard files of one campaign (`odocab scenario ... --shard 0/1 --out FILE`, or
several shards); stdout: the table (docs/estimation.md, "ekf-smoother").

    odocab scenario all --runs 50 --seed 101 --shard 0/1 --out runs.json
    scripts/smoother-table.py runs.json
"""
import json
import statistics
import sys

METRICS = [("ate_m", "ATE m", 4), ("ate_aligned_m", "aligned ATE m", 4),
           ("rpe_pct", "RPE %", 3), ("rpe_deg", "RPE °", 3)]


def cell_name(cells, index):
    """A mismatch cell's name when the campaign lists them, else its index."""
    try:
        entry = cells[index]
        return entry.get("name", str(index)) if isinstance(entry, dict) else str(entry)
    except (IndexError, TypeError, KeyError):
        return f"cell {index}"


def main(paths):
    if not paths:
        sys.exit("usage: smoother-table.py SHARD.json...")
    groups = {}
    scenarios, cells = None, None
    for path in paths:
        try:
            with open(path) as f:
                doc = json.load(f)
            scenarios = doc["campaign"]["scenarios"]
            cells = doc["campaign"].get("cells")
            runs = doc["runs"]
        except (OSError, ValueError, KeyError) as e:
            sys.exit(f"error: {path}: not a shard file ({e})")
        for r in runs:
            res = r["result"]
            names = [n for n, _ in res["end_errors"]]
            if "ekf" not in names or "ekf-smoother" not in names:
                sys.exit(f"error: {path}: no ekf and ekf-smoother to compare")
            by_name = dict(zip(names, res["metrics"]))
            key = (r.get("cell"), r["scenario"])
            groups.setdefault(key, []).append((by_name["ekf"], by_name["ekf-smoother"]))
    header = ["scenario"] + [f"{label}: ekf → smoother (better)" for _, label, _ in METRICS]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for (cell, index), pairs in sorted(groups.items(), key=lambda kv: (kv[0][0] or 0, kv[0][1])):
        row = [scenarios[index] + (f" ({cell_name(cells, cell)})" if cells else "")]
        for key, _, digits in METRICS:
            both = [(a[key], b[key]) for a, b in pairs if a[key] is not None and b[key] is not None]
            if not both:
                row.append("—")
                continue
            ekf = statistics.median(a for a, _ in both)
            smoothed = statistics.median(b for _, b in both)
            better = sum(1 for a, b in both if b < a)
            row.append(f"{ekf:.{digits}f} → {smoothed:.{digits}f} ({better}/{len(both)})")
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    try:
        main(sys.argv[1:])
    except BrokenPipeError:
        sys.exit(0)
