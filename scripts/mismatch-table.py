#!/usr/bin/env python3
"""Markdown tables of a mismatch campaign (`odocab scenario all --mismatch default
--json`, on stdin): per estimator, the mean NEES of every cell and scenario (* outside
its 95 % bounds), and `ekf`'s median end position error."""
import json
import sys


def nees(e):
    n = e.get("nees")
    if not n:
        return "-"
    mark = "" if n["lower"] <= n["mean"] <= n["upper"] else "*"
    return f"{n['mean']:.2f}{mark}"


def main():
    doc = json.load(sys.stdin)
    cells = doc["cells"]
    scenarios = [s["scenario"] for s in cells[0]["scenarios"]]
    print(f"{doc['runs']} runs a cell from seed {doc['first_seed']}.\n")
    for name in ["ekf", "model-ekf", "ekf-oracle"]:
        print(f"Mean NEES of `{name}` (* outside its 95 % bounds):\n")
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
    print(f"\nInconsistent: {len(doc['inconsistent'])} of "
          f"{len(cells) * len(scenarios) * len(cells[0]['scenarios'][0]['estimators'])} "
          "cell × scenario × estimator entries.")


if __name__ == "__main__":
    main()
