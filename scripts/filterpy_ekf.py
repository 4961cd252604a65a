"""The `ekf` filter model of odocab (crates/filter/src/ekf) written with FilterPy,
run on the frames that `filterpy_input` wrote. Prints steps per second and the final
state. Used by scripts/filterpy-compare.sh; not part of the product."""

import math
import sys
import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

X, Y, TH, V, B, K, C, BC, G = range(9)
N = 9


def sinc_and_derivative(u):
    if abs(u) < 1e-4:
        u2 = u * u
        return 1.0 - u2 / 6.0, -u / 3.0 + u * u2 / 30.0
    s, c = math.sin(u), math.cos(u)
    return s / u, (u * c - s) / (u * u)


def integrate_arc(x, y, th, ds, dth, beta):
    """odocab_model::odometry::{integrate, jacobians} with ExactArc."""
    f, df = sinc_and_derivative(dth / 2.0)
    df /= 2.0
    a = th + beta + dth / 2.0
    s, c = math.sin(a), math.cos(a)
    chord = ds * f
    pose = (x + chord * c, y + chord * s, th + dth)
    wrt_pose = np.array([[1, 0, -chord * s], [0, 1, chord * c], [0, 0, 1.0]])
    wrt_inc = np.array(
        [
            [f * c, ds * df * c - chord * s / 2, -chord * s],
            [f * s, ds * df * s + chord * c / 2, chord * c],
            [0, 1.0, 0],
        ]
    )
    return pose, wrt_pose, wrt_inc


CRAWL = 0.05


def slide(k, wheels, trig, beta, vx, omega):
    """odocab_model::slip::SlideModel::slide: R's slide off beta in a steady turn."""
    stiffness = k["cornering"]
    if abs(vx) < CRAWL or not stiffness > 0.0:
        return 0.0
    centripetal = k["mass"] * vx * omega / stiffness
    terms = [(s, c, vx - y * omega, x * omega) for (x, y), (s, c) in zip(wheels, trig)]
    vy = vx * math.tan(beta)
    for _ in range(2):
        balance, slope = centripetal, 0.0
        for s, c, u, xw in terms:
            v = vy + xw
            lon = c * u + s * v
            lat = -s * u + c * v
            if abs(lon) < CRAWL:
                continue
            balance += math.atan(lat / abs(lon)) * c
            slope += c * (c * abs(lon) - lat * math.copysign(1.0, lon) * s) / (lon * lon + lat * lat)
        if slope == 0.0:
            return 0.0
        vy -= balance / slope
    return math.atan(vy / vx) - beta


class StillNoise:
    """The gyro's samples at standstill, pooled over the stops (ekf's StillNoise):
    their variance about each stop's own mean is the gyro's white noise."""

    def __init__(self):
        self.pooled_m2, self.pooled_dof = 0.0, 0.0
        self.n, self.mean, self.m2 = 0.0, 0.0, 0.0

    def add(self, rate):
        # Welford, in Rust's order of operations so that the sums are the same bits.
        self.n += 1.0
        d = rate - self.mean
        self.mean += d / self.n
        self.m2 += d * (rate - self.mean)

    def moved(self):
        """Closes the current stop."""
        if self.n > 1.0:
            self.pooled_m2 += self.m2
            self.pooled_dof += self.n - 1.0
        self.n, self.mean, self.m2 = 0.0, 0.0, 0.0

    def sigma(self, min_dof):
        dof = self.pooled_dof + max(self.n - 1.0, 0.0)
        return math.sqrt((self.pooled_m2 + self.m2) / dof) if dof >= min_dof else None


class Model:
    def __init__(self, k):
        self.k = k
        self.wheels = [(k[f"x{i}"], k[f"y{i}"]) for i in range(4) if f"x{i}" in k]
        self.ekf = ExtendedKalmanFilter(dim_x=N, dim_z=1)
        self.ekf.x = np.zeros((N, 1))
        p = np.zeros(N)
        # The start pose is as uncertain as the calibration's `start` says.
        p[X] = p[Y] = k["start_position_sigma"] ** 2
        p[TH] = k["start_heading_sigma"] ** 2
        p[V] = 1e-4
        p[B] = k["bias_sigma"] ** 2
        p[K] = k["scale_sigma"] ** 2
        p[C] = k["curv_sigma"] ** 2
        p[BC] = k["compass_bias_sigma"] ** 2
        p[G] = k["gyro_scale_sigma"] ** 2
        self.ekf.P = np.diag(p)
        self.ekf.predict_x = lambda u=0: None  # the mean is set by `predict`
        self.last_rate = None
        # The gyro's white noise in use: the settings' until the stops have measured it.
        self.gyro_sigma = k["gyro_sigma"]
        self.still_noise = StillNoise()
        self.window = [0.0, 0.0, 0.0, 0.0, 0]
        self.t = None

    def scalar(self, z, h_row, predicted, var, gate):
        e = self.ekf
        H = np.zeros((1, N))
        for i, v in h_row:
            H[0, i] = v
        S = (H @ e.P @ H.T)[0, 0] + var
        y = z - predicted
        if y * y / S > gate:
            return False
        e.update(
            np.array([[z]]),
            lambda x: H,
            lambda x: np.array([[predicted]]),
            R=np.array([[var]]),
        )
        return True

    def predict(self, heading, beta, trig, dt):
        k, e = self.k, self.ekf
        x = e.x[:, 0]
        gyro_scale = 1.0 / (1.0 + x[G])
        # Δθ, its variance and its derivatives in b, c, g and k.
        dbias = dcurv = dgyro = dscale = 0.0
        if heading[0] == "still":
            dth, qth = 0.0, 0.0
        elif heading[0] == "gyro":
            # The gyro reads (1 + g)·ω + b.
            dth = (heading[1] - x[B]) * dt * gyro_scale
            qth = (self.gyro_sigma * dt * gyro_scale) ** 2
            dbias, dgyro = -dt * gyro_scale, -dth * gyro_scale
        elif heading[0] == "odo":
            # Odometry reads (1 + k)·Δθ + c·Δs_odo.
            _, dth_o, ds_o = heading
            dth = (dth_o - x[C] * ds_o) / (1.0 + x[K])
            qth = k["var_theta"] + k["q_yaw_per_m"] * abs(ds_o) + k["fallback_q"] * abs(dth)
            per_scale = 1.0 / (1.0 + x[K])
            dcurv, dscale = -ds_o * per_scale, -dth * per_scale
        else:
            dth, qth = 0.0, k["blind_var"] * dt * dt
        moving = heading[0] != "still"
        true_scale = 1.0 / (1.0 + x[K])
        ds = x[V] * dt * true_scale if moving else 0.0
        sl = slide(k, self.wheels, trig, beta, ds * math.cos(beta) / dt, dth / dt) if moving and dt > 0 else 0.0
        pose, wrt_pose, wrt_inc = integrate_arc(x[X], x[Y], x[TH], ds, dth, beta + sl)
        F = np.eye(N)
        F[0:3, 0:3] = wrt_pose
        turn = wrt_inc[:, 1]
        if moving:
            F[0:3, V] = wrt_inc[:, 0] * dt * true_scale
            F[0:3, K] = wrt_inc[:, 0] * (-ds * true_scale) + turn * dscale
        F[0:3, B] = turn * dbias
        F[0:3, C] = turn * dcurv
        F[0:3, G] = turn * dgyro
        Q = np.zeros((N, N))
        a = x[TH] + beta + dth / 2.0
        s, c = math.sin(a), math.cos(a)
        scrub = k["q_turn"] * abs(dth) * beta**8
        side = (k["slide_uncertainty"] * sl) ** 2 * k["slide_length"]
        qa, qc = k["q_along"] * abs(ds) + scrub, (k["q_cross"] + side) * abs(ds) + scrub
        Q[0, 0] = qa * c * c + qc * s * s
        Q[1, 1] = qa * s * s + qc * c * c
        Q[0, 1] = Q[1, 0] = (qa - qc) * s * c
        Q[0:3, 0:3] += np.outer(turn, turn) * qth
        Q[V, V] = k["q_speed"] * dt
        Q[B, B] = k["bias_walk"] ** 2 * dt
        Q[G, G] = k["gyro_scale_walk"] ** 2 * dt
        x_new = x.copy()
        x_new[X], x_new[Y], x_new[TH] = pose
        e.x = x_new.reshape(N, 1)
        e.F, e.Q = F, Q
        e.predict()

    def frame(self, t, has_odo, ds, dth, beta, volts, quiet, trig):
        k = self.k
        # As Rust computes it: whole nanoseconds times 1e-9.
        dt = 0.0 if self.t is None else round((t - self.t) * 1e9) * 1e-9
        rate = (volts - k["v0"]) / k["scale"]
        rate = rate if math.isfinite(rate) and abs(rate) <= k["linear"] - k["margin"] else None
        if dt > 0.0:
            self.step(has_odo, ds, dth, beta, rate, quiet, trig, dt)
        self.last_rate = rate
        self.t = t

    def step(self, has_odo, ds, dth, beta, rate, quiet, trig, dt):
        k = self.k
        still = quiet >= k["still_frames"]
        if rate is not None and self.last_rate is not None:
            mean = (rate + self.last_rate) / 2.0
        else:
            mean = rate
        if still:
            heading = ("still",)
        elif mean is not None:
            heading = ("gyro", mean)
        elif has_odo:
            heading = ("odo", dth, ds)
        else:
            heading = ("blind",)
        self.predict(heading, beta, trig, dt)
        if not still:
            self.still_noise.moved()
        x = self.ekf.x[:, 0]
        if still:
            self.window = [0.0, 0.0, 0.0, 0.0, 0]
            self.scalar(0.0, [(V, 1.0)], x[V], k["zupt_sigma"] ** 2, math.inf)
            if rate is not None:
                # The spread of the samples at standstill replaces the configured noise
                # once enough of them are in, never below a quarter of it (a flat output
                # is not a quieter gyro; these synthetic volts are exact).
                self.still_noise.add(rate)
                sigma = self.still_noise.sigma(k["noise_samples"])
                if sigma is not None and k["noise_samples"] > 0:
                    self.gyro_sigma = max(sigma, 0.25 * k["gyro_sigma"])
                x = self.ekf.x[:, 0]
                self.scalar(rate, [(B, 1.0)], x[B], self.gyro_sigma**2, k["odo_gate"])
        elif has_odo:
            var = k["var_s"] / (dt * dt) + (k["slip_rel"] * x[V]) ** 2
            ok = self.scalar(ds / dt, [(V, 1.0)], x[V], var, k["odo_gate"])
            if heading[0] == "gyro" and ok:
                w = self.window
                w[0] += heading[1] * dt
                w[1] += dth
                w[2] += ds
                w[3] += dt
                w[4] += 1
                if w[3] >= k["yaw_window"]:
                    g, o, s, T, n = w
                    self.window = [0.0, 0.0, 0.0, 0.0, 0]
                    x = self.ekf.x[:, 0]
                    var = (
                        k["var_theta"]
                        + k["q_yaw_per_m"] * abs(s)
                        + (k["scrub_rel"] * o) ** 2
                        + self.gyro_sigma**2 * (T / n) * T
                    )
                    # The true turn from the gyro, and odometry's reading of it with its
                    # scale: h = (1 + k)·(G − b·T)/(1 + g) + c·S.
                    gyro_scale, odo_scale = 1.0 / (1.0 + x[G]), 1.0 + x[K]
                    turn = (g - x[B] * T) * gyro_scale
                    h_row = [
                        (B, -odo_scale * T * gyro_scale),
                        (K, turn),
                        (C, s),
                        (G, -odo_scale * turn * gyro_scale),
                    ]
                    self.scalar(o, h_row, odo_scale * turn + x[C] * s, var, k["odo_gate"])
            else:
                self.window = [0.0, 0.0, 0.0, 0.0, 0]
        else:
            self.window = [0.0, 0.0, 0.0, 0.0, 0]


def main():
    path = sys.argv[1]
    with open(path) as f:
        header = f.readline()[2:].split()
        consts = {kv.split("=")[0]: float(kv.split("=")[1]) for kv in header}
        f.readline()
        rows = [line.split(",") for line in f]
    frames = [
        (
            float(r[0]), int(r[1]), float(r[2]), float(r[3]), float(r[4]), float(r[5]), int(r[6]),
            [(float(r[i]), float(r[i + 1])) for i in range(7, len(r), 2)],
        )
        for r in rows
    ]
    m = Model(consts)
    start = time.perf_counter()
    for fr in frames:
        m.frame(*fr)
    elapsed = time.perf_counter() - start
    x = m.ekf.x[:, 0]
    print(f"frames {len(frames)}")
    print(f"filterpy_steps_per_s {len(frames) / elapsed:.0f}")
    print(f"filterpy_final x={x[X]:.6f} y={x[Y]:.6f} theta={x[TH]:.6f} bias={x[B]:.6e}")


if __name__ == "__main__":
    main()
