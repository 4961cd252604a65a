"""evo's APE against odocab's aligned ATE, estimator by estimator.

    compare.py EVO_APE TUM_DIR REPLAY_JSON

For every estimator in the JSON of `odocab replay --json` (`estimators.NAME.
ate_aligned_m`), runs `evo_ape tum TUM_DIR/truth.txt TUM_DIR/NAME.txt --align` (the
translation part, after SE(3) Umeyama alignment without scale) and compares its rmse
with odocab's figure: both are the RMS position error of the same samples after the
best rigid motion, so they must agree to RTOL. evo must also have paired every pose
(its association by timestamp drops none). One line per estimator; exit status 1 on
any mismatch.
"""

import io
import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

# Two implementations of the same least-squares fit in double precision: they differ
# by rounding only (1e-14 relative here), so a millionth is a real disagreement.
RTOL = 1e-6


def poses_in(path):
    with open(path) as f:
        return sum(1 for line in f if line.strip() and not line.startswith("#"))


def evo_ape(evo, truth, estimate, scratch):
    """(rmse, pairs) of `evo_ape tum truth estimate --align`, from its results zip."""
    results = Path(scratch) / f"{estimate.stem}.zip"
    subprocess.run(
        [evo, "tum", str(truth), str(estimate), "--align",
         "--save_results", str(results), "--no_warnings", "--silent"],
        check=True,
    )
    with zipfile.ZipFile(results) as z:
        stats = json.loads(z.read("stats.json"))
        errors = np.load(io.BytesIO(z.read("error_array.npy")))
    return float(stats["rmse"]), len(errors)


def odocab_figure(value):
    # One run's Spread (`{"median": x, "p95": x}`) or a bare number.
    return float(value["median"] if isinstance(value, dict) else value)


def main(evo, tum_dir, replay_json):
    tum = Path(tum_dir)
    with open(replay_json) as f:
        estimators = json.load(f)["estimators"]
    truth = tum / "truth.txt"
    if not estimators or not truth.is_file():
        print(f"evo: FAILED: no estimators in {replay_json} or no {truth}")
        return 1
    status = 0
    with tempfile.TemporaryDirectory() as scratch:
        for name, figures in estimators.items():
            estimate = tum / f"{name}.txt"
            ours = odocab_figure(figures["ate_aligned_m"])
            if not estimate.is_file():
                print(f"evo: {name}: FAILED: no {estimate}")
                status = 1
                continue
            try:
                theirs, pairs = evo_ape(evo, truth, estimate, scratch)
            except subprocess.CalledProcessError as e:
                print(f"evo: {name}: FAILED: evo_ape exited with status {e.returncode}")
                status = 1
                continue
            lines = poses_in(estimate)
            rel = abs(theirs - ours) / max(abs(ours), 1e-12)
            ok = rel <= RTOL and pairs == lines == poses_in(truth)
            print(f"evo: {name}: evo_ape rmse {theirs:.9f} m, odocab ate_aligned "
                  f"{ours:.9f} m, relative difference {rel:.1e}, {pairs}/{lines} poses "
                  f"paired: {'ok' if ok else 'FAILED'}")
            status |= not ok
    return status


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
