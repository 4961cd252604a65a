"""The API on the simulator: shapes, round trips, and figures that could be wrong."""

import math
import threading
import time

import numpy as np
import pytest

import odocab


def test_a_simulated_run_has_frames_and_truth_as_arrays(circles):
    f, t = circles.frames, circles.truth
    n = len(circles)
    assert n > 1000 and all(len(v) == n for v in f.values())
    assert {"time_s", "steer_rad", "gyro_v", "encoder_rl", "encoder_rr"} <= f.keys()
    # The frames are 500 Hz, time increasing; the truth is at every frame.
    assert np.allclose(np.diff(f["time_s"]), 0.002)
    assert np.array_equal(t["time_s"], f["time_s"])
    # The path length is the sum of the truth's steps.
    steps = np.hypot(np.diff(t["x_m"]), np.diff(t["y_m"]))
    assert t["path_length_m"][-1] == pytest.approx(steps.sum(), rel=1e-9)
    assert t["path_length_m"][-1] > 40.0


def test_every_estimator_estimates_every_frame(circles):
    truth = circles.truth
    end = np.array([truth["x_m"][-1], truth["y_m"][-1]])
    for name in odocab.ESTIMATORS:
        if name == "ekf-oracle":
            continue
        e = odocab.estimate(circles, name)
        assert e["pose"].shape == (len(circles), 3)
        assert np.array_equal(e["time_s"], circles.frames["time_s"])
        # Every estimator ends within a few metres of the truth after 50 m of circles.
        assert np.hypot(*(e["pose"][-1, :2] - end)) < 3.0, name
        if name == "odometry":
            assert e["covariance"] is None
        else:
            p = e["covariance"]
            assert p.shape == (len(circles), 3, 3)
            assert np.allclose(p, p.transpose(0, 2, 1))
            assert (np.linalg.eigvalsh(p[-1]) > 0).all(), name


def test_the_oracle_needs_a_simulators_truth(circles):
    with pytest.raises(ValueError, match="oracle"):
        odocab.estimate(circles, "ekf-oracle")


def test_a_run_written_and_read_back_has_the_same_frames(circles, tmp_path):
    path = tmp_path / "run.csv"
    circles.write_csv(path)
    assert (tmp_path / "run.truth.csv").exists()
    back = odocab.read_run(path)
    assert len(back) == len(circles)
    for k, v in circles.frames.items():
        assert np.allclose(back.frames[k], v, equal_nan=True), k
    a, b = odocab.estimate(circles), odocab.estimate(back)
    assert np.allclose(a["pose"], b["pose"], atol=1e-9)


def test_a_recording_replays_to_the_campaigns_figures(tmp_path):
    report = odocab.scenario("straight50", runs=1, seed=5, calibration="nominal",
                             record=tmp_path)
    (mcap,) = list(tmp_path.glob("*.mcap"))
    run = odocab.read_recording(mcap)
    assert len(run) > 1000 and run.vehicle == "cycab"
    assert run.frames.keys() == odocab.simulate("straight50").frames.keys()
    truth = run.truth
    e = odocab.estimate(run, "ekf")
    # The estimate at the truth's instants: the campaign's ATE, recomputed from arrays.
    at = np.searchsorted(e["time_s"], truth["time_s"])
    ours = odocab.ate(np.c_[truth["x_m"], truth["y_m"], truth["theta_rad"]],
                      e["pose"][at], align=False)
    theirs = report["estimators"]["ekf"]["ate_m"]["median"]
    assert ours == pytest.approx(theirs, rel=1e-9)


def test_the_vehicles_kinematics():
    cycab = odocab.Vehicle.load("cycab")
    assert cycab.name == "cycab" and cycab.wheelbase_m > 1.0
    k = cycab.kinematics(2.0, math.radians(10))
    assert k["yaw_rate_rad_s"] > 0.0
    assert cycab.kinematics(2.0, -math.radians(10))["yaw_rate_rad_s"] == pytest.approx(
        -k["yaw_rate_rad_s"])


def test_ate_rpe_nees_closed_forms():
    # Steps of 1/16 m, exact in binary: every 5 m stretch ends on a sample.
    s = np.arange(321) / 16.0
    truth = np.c_[s, np.zeros_like(s), np.zeros_like(s)]
    shifted = truth + [0.0, 0.5, 0.0]
    assert odocab.ate(truth, shifted, align=False) == pytest.approx(0.5)
    # A rigid motion is forgiven by the alignment.
    assert odocab.ate(truth, shifted) == pytest.approx(0.0, abs=1e-9)
    # Positions only are taken too, and lists are converted.
    assert odocab.ate(truth[:, :2].tolist(), shifted[:, :2]) == pytest.approx(0.0, abs=1e-9)
    # 2 % too long: the error is 2 % of each 5 m stretch, no rotation.
    stretched = truth * [1.02, 1.0, 1.0]
    r = odocab.rpe(truth, stretched)
    assert r["rpe_pct"] == pytest.approx(2.0, rel=1e-6) and r["rpe_deg"] == pytest.approx(0.0)
    # NEES: an error of one σ in x, two in θ: 1 + 4.
    p = np.tile(np.diag([0.01, 1.0, 0.04]), (len(s), 1, 1))
    est = truth + [0.1, 0.0, 0.4]
    assert np.allclose(odocab.nees(truth, est, p), 5.0)


@pytest.mark.parametrize("call, error, words", [
    (lambda: odocab.simulate("nowhere"), ValueError, "nowhere"),
    (lambda: odocab.read_run("/nonexistent/run.csv"), OSError, "/nonexistent/run.csv"),
    (lambda: odocab.read_recording("/nonexistent/run.mcap"), OSError, "run.mcap"),
    (lambda: odocab.Vehicle.load("hovercraft"), ValueError, "hovercraft"),
    (lambda: odocab.ate(np.zeros((3, 3)), np.zeros((4, 3))), ValueError, "length"),
    (lambda: odocab.ate(np.zeros((3, 5)), np.zeros((3, 5))), ValueError, "columns"),
    (lambda: odocab.nees(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 2, 2))),
     ValueError, "covariance"),
    (lambda: odocab.scenario("straight50", runs=0), ValueError, "runs"),
    (lambda: odocab.scenario("straight50", shard=(0, 2)), ValueError, "shard"),
    (lambda: odocab.merge([]), ValueError, "shard"),
    (lambda: odocab.calibrate_odometry(["/nonexistent/a.csv"]), OSError, "a.csv"),
    (lambda: odocab.calibrate_odometry([], loss="square"), ValueError, "huber"),
    (lambda: odocab.allan("/nonexistent/static.csv"), OSError, "static.csv"),
    (lambda: odocab.calibrate_gyro(["/nonexistent/table.csv"]), OSError, "table.csv"),
])
def test_bad_input_raises_one_exception_with_one_line(call, error, words):
    with pytest.raises(error) as e:
        call()
    message = str(e.value)
    assert words in message and "\n" not in message, message


def test_a_bad_estimator_name_is_refused(circles):
    with pytest.raises(ValueError, match="kalman.*known"):
        odocab.estimate(circles, "kalman")


def test_a_long_estimate_lets_other_threads_run():
    run = odocab.simulate("mixed", seed=1)
    state = {"running": False, "ticks": 0}

    def work():
        state["running"] = True
        odocab.estimate(run, "ekf-smoother")
        state["running"] = False

    worker = threading.Thread(target=work)
    worker.start()
    while worker.is_alive():
        if state["running"]:
            state["ticks"] += 1
        time.sleep(0.001)
    worker.join()
    # Holding the GIL, the call would leave this thread a tick or two at most.
    assert state["ticks"] > 20, state


def test_runs_in_memory_calibrate_as_their_files(tmp_path):
    fit, held = odocab.simulate("circles50", seed=1), odocab.simulate("figure8", seed=2)
    fit.write_csv(tmp_path / "fit.csv")
    held.write_csv(tmp_path / "held.csv")
    from_files = odocab.calibrate_odometry([tmp_path / "fit.csv"],
                                           hold_out=[tmp_path / "held.csv"])
    in_memory = odocab.calibrate_odometry([fit], hold_out=[held])
    assert in_memory["files"] == [fit.source]
    assert in_memory["runs"][0]["source"] == fit.source
    names = {str(tmp_path / "fit.csv"): fit.source, str(tmp_path / "held.csv"): held.source}
    assert in_memory["hold_out"] is not None
    assert in_memory == odocab.runs._renamed(from_files, names)


def test_a_run_in_memory_is_refused_with_a_mapping_or_another_vehicle(circles, tmp_path):
    with pytest.raises(ValueError, match="mapping"):
        odocab.calibrate_odometry([circles], mapping=tmp_path / "m.toml")
    with pytest.raises(ValueError, match="'cycab' fitted as 'car'"):
        odocab.calibrate_odometry([circles], config="car")
