"""FilterPy's ExtendedKalmanFilter running ekf's filter model (``Model`` of
scripts/filterpy_ekf.py, the one scripts/filterpy-compare.sh times) against
``odocab.estimate(run, "ekf")`` on the same simulated frames, in process: every frame's
pose and its covariance.

What is compared is the filter's equations: predict (the arc, its Jacobian, Q with the
turn's scrub and the tyres' slide), the odometry speed and yaw-window updates behind
their gates, the zero-velocity update of speed and gyro bias, the compass with its
learnt noise, the gyro's shape noise. What is handed over, not re-implemented: ekf's
front end (the encoder unwrapping, the least-squares odometry over every wheel, the
linkage at the step's φ, the gyro's characteristic), which ``odocab.ekf_inputs`` runs on
the frames (per frame: Δs, Δθ, β, the wheels' steer angles, the usable gyro rate, the
standstill count...), and ekf's constants as it holds them: so a wrong setting is not
caught here, a wrong equation is. The front end has its own tests in Rust (crates/model,
crates/filter). Not reached in these frames: the odometry fallback and the blind heading
(the gyro never saturates), the gyro noise measured at standstill (it needs 500 samples
at rest; the run stands still for fewer before it starts), the slide detector beyond its
floor (the wheels roll), position fixes (the model has none; the test checks that the
run has none).
"""

import importlib.util
import math
import pathlib

import numpy as np
import pytest

import odocab

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "filterpy_ekf.py"


def load_model():
    # The script is not a package; import it by path so that the test and
    # filterpy-compare.sh run one model.
    spec = importlib.util.spec_from_file_location("filterpy_ekf", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def optional(v):
    return v if math.isfinite(v) else None


def run_filterpy(inputs, n):
    """The FilterPy model on ekf_inputs' first n frames: each frame's (x, y, θ) and their
    3×3 covariance after it, as estimate gives them."""
    model = load_model().Model(inputs["constants"])
    # Python floats and lists: numpy scalars would slow the per-frame arithmetic.
    c = {k: v[:n].tolist() for k, v in inputs.items() if k != "constants"}
    pose, cov = np.empty((n, 3)), np.empty((n, 3, 3))
    for i in range(n):
        odo = (c["ds_m"][i], c["dtheta_rad"][i], c["yaw_from_wheels"][i]) \
            if c["has_odometry"][i] else None
        model.frame(
            c["dt_s"][i],
            odo,
            c["beta_rad"][i],
            c["curvature_per_m"][i],
            optional(c["rate_rad_s"][i]),
            optional(c["compass_rad"][i]),
            int(c["quiet_frames"][i]),
            c["quantum_counts"][i],
            c["trig"][i],
        )
        pose[i] = model.ekf.x[:3, 0]
        cov[i] = model.ekf.P[:3, :3]
    return pose, cov


# Tolerances: one model, two implementations in double precision that order the same
# sums differently (nalgebra's rank-structured predict and Joseph update, symmetrized,
# against FilterPy's full products), so they part by rounding only, which the filter
# does not amplify: measured at most 4e-15 m or rad and 3e-15 of the covariance's scale
# over these frames (4e-14 and 1e-13 over the whole 47 s run). The tolerances leave a
# thousand times that for another numpy or BLAS; a modelling error is far above them:
# made on purpose in ekf and rebuilt, 1 % more on q_cross in Q moved the covariance by
# 4e-6 of its scale, 1 % more on the odometry speed's slip noise moved the pose by
# 1.2 µm, and each failed this test.
POSE_ATOL = 1e-10  # m and rad
COV_RTOL = 1e-10


# The first 6 s of circles50 (3000 frames): FilterPy takes 0.5-0.8 ms a frame on this
# shared machine, 1.5-2.5 s for these against 15 s for the whole run. ekf is a filter (each frame's
# estimate depends on the frames up to it alone), so the run's first frames are compared
# exactly as a run that ends there would be.
FRAMES = 3000


@pytest.fixture(scope="module")
def compared(circles):
    inputs = odocab.ekf_inputs(circles)
    est = odocab.estimate(circles, "ekf")
    pose, cov = run_filterpy(inputs, FRAMES)
    est = {k: est[k][:FRAMES] for k in ("time_s", "pose", "covariance")}
    inputs = {k: (v if k == "constants" else v[:FRAMES]) for k, v in inputs.items()}
    return inputs, est, pose, cov


def test_the_inputs_cover_the_run_and_the_paths_compared(circles, compared):
    whole = odocab.ekf_inputs(circles)
    assert np.array_equal(whole["time_s"], circles.frames["time_s"])
    assert whole["trig"].shape == (len(circles), 4, 2)
    inputs, est, _, _ = compared
    n = FRAMES
    assert np.array_equal(inputs["time_s"], est["time_s"])
    # The model has no fix update: a run with fixes would not be compared on them.
    assert not inputs["has_fix"].any()
    k = inputs["constants"]
    # The frames exercise what is compared: standstill (before the start), the gyro
    # heading on the move, the compass, turns (β away from 0), the gyro's shape noise.
    still = inputs["quiet_frames"] >= k["still_frames"]
    assert 200 < still.sum() < n / 2
    assert np.isfinite(inputs["rate_rad_s"]).all()
    assert np.isfinite(inputs["compass_rad"]).sum() >= 50
    assert np.abs(inputs["beta_rad"]).max() > 0.1
    assert k["shape_eta"] > 0.0


def test_filterpys_ekf_gives_ekfs_poses_and_covariances(compared):
    _, est, pose, cov = compared
    # Every frame's pose; θ unwrapped in both (neither wraps its state).
    err = np.abs(pose - est["pose"])
    assert err.max() <= POSE_ATOL, (err.max(), np.unravel_index(err.argmax(), err.shape))
    # The covariance, relative to each frame's own scale (its largest entry).
    scale = np.abs(est["covariance"]).max(axis=(1, 2))[:, None, None]
    rel = np.abs(cov - est["covariance"]) / scale
    assert rel.max() <= COV_RTOL, (rel.max(), np.unravel_index(rel.argmax(), rel.shape))
    # Not a comparison of two filters that did nothing: R drove 4 m and turned 100°.
    assert np.hypot(*est["pose"][-1, :2]) > 3.0
    assert np.ptp(est["pose"][:, 2]) > 1.5


def test_ekf_inputs_refuses_a_calibration_it_cannot_read(circles):
    with pytest.raises(OSError) as e:
        odocab.ekf_inputs(circles, calibration="/nonexistent/cal.toml")
    assert "cal.toml" in str(e.value) and "\n" not in str(e.value)
