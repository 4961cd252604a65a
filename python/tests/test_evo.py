"""odocab.ate against evo's APE (evo.core.metrics.APE, PyPI) on the same arrays, in
process: both are the RMS position error after the best rigid motion (Umeyama, no
scale), so they agree to rounding."""

import numpy as np
import pytest

import odocab

from evo.core import metrics as evo_metrics  # noqa: E402
from evo.core.trajectory import PoseTrajectory3D  # noqa: E402

# Two implementations of one least-squares fit in double precision differ by rounding.
RTOL = 1e-6


def trajectory(t, pose):
    th = pose[:, 2]
    quat = np.c_[np.cos(th / 2), np.zeros_like(th), np.zeros_like(th), np.sin(th / 2)]
    xyz = np.c_[pose[:, 0], pose[:, 1], np.zeros(len(t))]
    return PoseTrajectory3D(positions_xyz=xyz, orientations_quat_wxyz=quat, timestamps=t)


@pytest.mark.parametrize("estimator", ["odometry", "seed-ekf", "ekf", "ekf-smoother"])
def test_ate_agrees_with_evo_ape(circles, estimator):
    truth = circles.truth
    t = truth["time_s"]
    ref_pose = np.c_[truth["x_m"], truth["y_m"], truth["theta_rad"]]
    est = odocab.estimate(circles, estimator)
    # Sample every 50th frame (10 Hz), as a tracker would.
    at = np.searchsorted(est["time_s"], t)[::50]
    ref_pose, est_pose, t = ref_pose[::50], est["pose"][at], t[::50]
    ours = odocab.ate(ref_pose, est_pose)

    ref, traj = trajectory(t, ref_pose), trajectory(t, est_pose)
    traj.align(ref, correct_scale=False)
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((ref, traj))
    theirs = ape.get_statistic(evo_metrics.StatisticsType.rmse)
    assert ours > 0.0
    assert ours == pytest.approx(theirs, rel=RTOL)
    # Unaligned, evo's APE of the raw arrays is odocab's plain ATE.
    raw = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    raw.process_data((ref, trajectory(t, est_pose)))
    assert odocab.ate(ref_pose, est_pose, align=False) == pytest.approx(
        raw.get_statistic(evo_metrics.StatisticsType.rmse), rel=RTOL)
