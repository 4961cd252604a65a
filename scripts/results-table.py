#!/usr/bin/env python3
"""The Markdown results table of docs/estimation.md from `odocab scenario all --json`.

    ./target/release/odocab scenario all --runs 50 --json | scripts/results-table.py
"""
import json
import sys

doc = json.load(sys.stdin)
print("| scenario | estimator | end pos m median | p95 | end θ ° median | p95 | ATE m | RPE % "
      "| mean NEES [95 % interval] |")
print("|---|---|---|---|---|---|---|---|---|")
for s in doc["scenarios"]:
    for name in sorted(s["estimators"]):
        e = s["estimators"][name]
        n = e["nees"]
        if n is None:
            nees = "—"
        else:
            mark = {"overconfident": " *", "conservative": " ~"}.get(n["verdict"], "")
            nees = f"{n['mean']:.2f} [{n['lower']:.2f}, {n['upper']:.2f}]{mark}"
        print(f"| {s['scenario']} | {name} | {e['end_position_error_m']['median']:.3f} "
              f"| {e['end_position_error_m']['p95']:.3f} | {e['end_heading_error_deg']['median']:.2f} "
              f"| {e['end_heading_error_deg']['p95']:.2f} | {e['ate_m']['median']:.3f} "
              f"| {e['rpe_pct']['median']:.2f} | {nees} |")
