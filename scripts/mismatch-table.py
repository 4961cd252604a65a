#!/usr/bin/env python3
"""Markdown tables of a mismatch campaign (`odocab scenario all --mismatch default
--json`, on stdin): per estimator, the mean NEES of every cell and scenario with the 95 %
interval of the expected NEES (* overconfident, ~ conservative beyond the ×1.25
tolerance), and `ekf`'s median end position error."""
import json
import sys

MARKS = {"overconfident": "*", "conservative": "~"}


def nees(e):
    n = e.get("nees")
    if not n:
        return "-"
    return f"{n['mean']:.2f}{MARKS.get(n['verdict'], '')}"


def main():
    doc = json.load(sys.stdin)
    cells = doc["cells"]
    scenarios = [s["scenario"] for s in cells[0]["scenarios"]]
    print(f"{doc['runs']} runs a cell from seed {doc['first_seed']}.\n")
    for name in ["ekf", "ekf-smoother", "model-ekf", "ekf-oracle"]:
        print(f"Mean NEES of `{name}` (* overconfident, ~ conservative):\n")
        print("| cell | " + " | ".join(scenarios) + " |")
        print("|---|" + "---|" * len(scenarios))
        for c in cells:
            row = [nees(s["estimators"][name]) for s in c["scenarios"]]
            print(f"| {c['cell']} | " + " | ".join(row) + " |")
        print()
    print("Median end position error of `ekf`, m (the oracle's in brackets):\n")
    print("| cell | " + " | ".join(scenarios) + " |")
    print("|---|" + "---|" * len(scenarios))
    for c in cells:
        row = []
        for s in c["scenarios"]:
            e = s["estimators"]["ekf"]["end_position_error_m"]["median"]
            o = s["estimators"]["ekf-oracle"]["end_position_error_m"]["median"]
            row.append(f"{e:.3f} ({o:.3f})")
        print(f"| {c['cell']} | " + " | ".join(row) + " |")
    entries = len(cells) * len(scenarios)
    entries *= sum(1 for e in cells[0]["scenarios"][0]["estimators"].values() if e.get("nees"))
    print(f"\nOf {entries} cell × scenario × filter entries: "
          f"{len(doc['overconfident'])} overconfident, "
          f"{len(doc['conservative'])} conservative.")
    for name in ["ekf", "ekf-smoother", "model-ekf", "ekf-oracle", "seed-ekf"]:
        over = sum(1 for f in doc["overconfident"] if f.endswith(f" / {name}"))
        cons = sum(1 for f in doc["conservative"] if f.endswith(f" / {name}"))
        print(f"- `{name}`: {over} overconfident, {cons} conservative")


if __name__ == "__main__":
    main()
