"""The first thing to run: calibrate a simulated Cycab's odometry from files, replay a
held-out run with the nominal and the calibrated vehicle, and plot the trajectories.

    python examples/calibrate_and_replay.py [OUT_DIR]

Writes the runs (native CSV, as a lab's logger would), the calibration file and, when
matplotlib is installed, OUT_DIR/trajectories.png.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import odocab


def aligned(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`a` moved by the rotation and translation that bring it closest to `b` (Kabsch)."""
    ma, mb = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((a - ma).T @ (b - mb))
    d = np.sign(np.linalg.det(u @ vt))
    r = (u @ np.diag([1.0, d]) @ vt).T
    return (a - ma) @ r.T + mb


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    # 1. Recorded runs: the simulator drives them; a total station tracks a prism
    #    0.5 m ahead of R at 10 Hz to 5 mm, positions only.
    tracker = dict(tracker_offset=(0.5, 0.0), tracker_hz=10.0, tracker_sigma=0.005,
                   truth_heading=False)
    files = {}
    for seed, name in enumerate(["circles50", "figure8", "slalom"]):
        path = out / f"{name}.csv"
        odocab.simulate(name, seed=seed, **tracker).write_csv(path)
        files[name] = path
    # 2. Fit the odometry on two runs, hold the third out; write the calibration file.
    calibration = out / "calibration.toml"
    report = odocab.calibrate_odometry(
        [files["circles50"], files["figure8"]], hold_out=[files["slalom"]],
        tracker=(0.5, 0.0), write_calibration=calibration)
    held = report["hold_out"]
    print(f"calibrated: {calibration}; held-out run's odometry ATE "
          f"{held['ate_before_m']:.3f} m before, {held['ate_after_m']:.3f} m after")
    # 3. Replay the held-out run with the nominal vehicle and the calibrated one. The
    #    truth is the prism's positions: the estimates are moved to the prism, and as
    #    the start heading is unknown (taken as +x), compared after the best rigid
    #    motion (the aligned ATE, evo's `--align`).
    run = odocab.read_run(files["slalom"], tracker=(0.5, 0.0))
    truth = run.truth
    prism_true = np.c_[truth["x_m"], truth["y_m"]]
    at = np.searchsorted(run.frames["time_s"], truth["time_s"])
    tracks = {}
    for label, cal in (("nominal", None), ("calibrated", str(calibration))):
        pose = odocab.estimate(run, "ekf", calibration=cal)["pose"][at]
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        prism = np.c_[pose[:, 0] + 0.5 * c, pose[:, 1] + 0.5 * s]
        tracks[label] = aligned(prism, prism_true)
        print(f"ekf, {label:10}: aligned ATE {odocab.ate(prism_true, prism):.3f} m")
    # 4. Plot, when matplotlib is there.
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(prism_true[:, 0], prism_true[:, 1], "k.", ms=2, label="truth (prism)")
    for label, prism in tracks.items():
        ax.plot(prism[:, 0], prism[:, 1], label=f"ekf, {label} (aligned)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend()
    fig.savefig(out / "trajectories.png", dpi=120)
    print(f"wrote {out / 'trajectories.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="odocab-")))
