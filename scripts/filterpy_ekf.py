"""The `ekf` filter model of odocab (crates/filter/src/ekf) written with FilterPy's
ExtendedKalmanFilter, on what ekf's front end derives from each frame.

As a script: runs on the frames that `filterpy_input` wrote and prints steps per second
and the final state (scripts/filterpy-compare.sh). As a module: `Model`, which
python/tests/test_filterpy.py runs on `odocab.ekf_inputs(run)` against
`odocab.estimate(run, "ekf")`. Not part of the product."""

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


def wrap_angle(a):
    """odocab_model::wrap_angle: into [-pi, pi)."""
    w = (a + math.pi) % math.tau - math.pi
    return w - math.tau if w >= math.pi else w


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


MAX_SCALE = 16.0


class NoiseScale:
    """ekf's NoiseScale (adaptive_noise.rs): the compass's learnt variance over its
    nominal one, from its spread at rest and its absorbed innovations on the move."""

    def __init__(self, enabled, prior, window, truncation, dof):
        self.scale, self.weight, self.window = 1.0, max(prior, 0.0), max(window, 1.0)
        self.enabled, self.truncation, self.dof = enabled, truncation, float(dof)
        self.rest = None  # (first reading, n, mean) of the current stop

    def innovation(self, y_squared, hph, nominal):
        sample = (y_squared / self.truncation - hph) / (self.dof * nominal)
        own = self.scale * nominal
        self.absorb(sample, (own / (own + max(hph, 0.0) / self.dof)) ** 2)

    def at_rest(self, reading, nominal):
        if self.rest is None:
            self.rest = (reading, 1.0, 0.0)
            return
        first, n, mean = self.rest
        z = wrap_angle(reading - first)
        n += 1.0
        d = z - mean
        mean += d / n
        self.rest = (first, n, mean)
        self.absorb(d * (z - mean) * n / (n - 1.0) / nominal, 1.0)

    def moved(self):
        self.rest = None

    def absorb(self, sample, weight):
        if not (self.enabled and math.isfinite(sample) and math.isfinite(weight) and weight > 0.0):
            return
        self.weight = min(self.weight + weight, self.window)
        self.scale += (sample - self.scale) * weight / self.weight
        self.scale = min(max(self.scale, 1.0 / MAX_SCALE), MAX_SCALE)


class ShapeWatch:
    """ekf's ShapeWatch (shape.rs): the change of the gyro's block-mean rate."""

    def __init__(self):
        self.sum, self.duration, self.last = 0.0, 0.0, None

    def add(self, rate, dt, block):
        self.sum += rate * dt
        self.duration += dt
        if self.duration < block:
            return None
        mean = self.sum / self.duration
        self.sum, self.duration = 0.0, 0.0
        change = None if self.last is None else abs(mean - self.last)
        self.last = mean
        return change


FRAME_MAX = 3.0


def coherent_growth(p, delta):
    """blind.rs: the variance to add so that the standard deviation grows by delta."""
    delta = abs(delta)
    return 2.0 * math.sqrt(max(p, 0.0)) * delta + delta * delta


class Model:
    """ekf's filter (crates/filter/src/ekf: steps.rs, blind.rs, shape.rs,
    adaptive_noise.rs) on what its front end derives from each frame
    (Ekf::model_input), with its constants (Ekf::model_constants). No position fixes:
    the runs it is given have none."""

    def __init__(self, k):
        self.k = k
        self.wheels = [(k[f"x{i}"], k[f"y{i}"]) for i in range(6) if f"x{i}" in k]
        self.ekf = ExtendedKalmanFilter(dim_x=N, dim_z=1)
        x0 = np.zeros(N)
        x0[X], x0[Y], x0[TH], x0[B] = k["start_x"], k["start_y"], k["start_theta"], k["start_bias"]
        self.ekf.x = x0.reshape(N, 1)
        names = ["p_x", "p_y", "p_theta", "p_speed", "p_bias", "p_scale", "p_curv",
                 "p_compass_bias", "p_gyro_scale"]
        self.ekf.P = np.diag([k[n] for n in names])
        self.ekf.predict_x = lambda u=0: None  # the mean is set by `predict`
        self.last_rate = None
        # The gyro's white noise in use: the settings' until the stops have measured it.
        self.gyro_sigma = k["gyro_sigma"]
        self.still_noise = StillNoise()
        self.compass_noise = NoiseScale(k["learn"] > 0, k["compass_prior"],
                                        k["compass_window"], k["compass_truncation"], 1)
        self.shape = ShapeWatch()
        self.shape_pending = 0.0
        self.slide_d = 0.0
        self.quantum = 1.0
        self.new_window()

    def new_window(self):
        # Σ gyro·dt, Σ Δθ_odo, Σ Δs_odo, T, frames, max |β|, Σ σ_ω·dt
        self.window = [0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0]

    def quantization(self):
        q = self.quantum**2
        return self.k["var_s"] * q, self.k["var_theta"] * q

    def slide_sigma(self):
        k = self.k
        return k["slide_gain"] * max(abs(self.slide_d) - k["slide_floor"], 0.0)

    def scalar(self, z, h_row, predicted, var, gate, angular=False):
        """A scalar measurement behind its gate (NIS = y²/S); whether it was absorbed."""
        e = self.ekf
        H = np.zeros((1, N))
        for i, v in h_row:
            H[0, i] = v
        S = (H @ e.P @ H.T)[0, 0] + var
        y = wrap_angle(z - predicted) if angular else z - predicted
        if not y * y / S <= gate:
            return False
        e.update(
            np.array([[z]]),
            lambda x: H,
            lambda x: np.array([[predicted]]),
            R=np.array([[var]]),
            residual=(lambda a, b: np.array([[wrap_angle(a[0, 0] - b[0, 0])]])) if angular else np.subtract,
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
            qth = self.quantization()[1] + k["q_yaw_per_m"] * abs(ds_o) + k["fallback_q"] * abs(dth)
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
        if moving:
            Q += self.blind_noise(x[TH] + beta, heading[0] != "gyro", dt)
        Q[B, B] += self.shape_pending
        self.shape_pending = 0.0
        x_new = x.copy()
        x_new[X], x_new[Y], x_new[TH] = pose
        e.x = x_new.reshape(N, 1)
        e.F, e.Q = F, Q
        e.predict()

    def blind_noise(self, travel, fallback, dt):
        """blind.rs: across the travel R slides at σ_ω·l_w; odometry's heading, when it
        stands in for the gyro, drifts at σ_ω; both grow the spread coherently."""
        Q = np.zeros((N, N))
        sigma = self.slide_sigma()
        if sigma == 0.0:
            return Q
        P = self.ekf.P
        s, c = math.sin(travel), math.cos(travel)
        across = s * s * P[X, X] - 2.0 * s * c * P[X, Y] + c * c * P[Y, Y]
        grow = coherent_growth(across, sigma * self.k["wheelbase"] * dt)
        Q[X, X], Q[Y, Y] = grow * s * s, grow * c * c
        Q[X, Y] = Q[Y, X] = -grow * s * c
        if fallback:
            Q[TH, TH] = coherent_growth(P[TH, TH], sigma * dt)
        return Q

    def frame(self, dt, odo, beta, curvature, rate, compass, quiet, quantum, trig):
        """One frame: odo (Δs, Δθ, Δθ from the wheels) or None; rate, compass None when
        unusable or absent; quantum the encoders' before this frame."""
        self.quantum = quantum
        if dt > 0.0:
            self.step(odo, beta, curvature, rate, compass, quiet, trig, dt)
        self.last_rate = rate

    def step(self, odo, beta, curvature, rate, compass, quiet, trig, dt):
        k = self.k
        still = quiet >= k["still_frames"]
        if rate is not None and self.last_rate is not None:
            mean = (rate + self.last_rate) / 2.0
        else:
            mean = rate
        # The gyro's unmodelled shape: each change of its block-mean rate, for this Q.
        if rate is not None and k["shape_eta"] > 0.0:
            change = self.shape.add(rate, dt, k["shape_block"])
            if change is not None:
                self.shape_pending += k["shape_eta"] ** 2 * k["linear"] * change
        # The slide detector: odometry's yaw rate less the model's, low-passed.
        d = 0.0
        if odo is not None and odo[2] and math.isfinite(curvature):
            d = min(max(odo[1] / dt - odo[0] * curvature / dt, -FRAME_MAX), FRAME_MAX)
        self.slide_d += (d - self.slide_d) * min(dt / k["slide_tau"], 1.0)
        if still:
            heading = ("still",)
        elif mean is not None:
            heading = ("gyro", mean)
        elif odo is not None:
            heading = ("odo", odo[1], odo[0])
        else:
            heading = ("blind",)
        self.predict(heading, beta, trig, dt)
        sliding = not still and self.slide_sigma() > 0.0
        if not still:
            self.still_noise.moved()
            self.compass_noise.moved()
        if still:
            self.new_window()
            self.zero_velocity(rate)
        elif odo is not None:
            ds, dth, _ = odo
            ok = self.speed_update(ds, dt)
            if heading[0] == "gyro" and ok:
                self.accumulate_yaw(heading[1], dth, ds, beta, dt)
            else:
                self.new_window()
        else:
            self.new_window()
        learn = not sliding and heading[0] in ("still", "gyro")
        if k["use_compass"] > 0 and compass is not None:
            self.compass_update(compass, still, learn)

    def zero_velocity(self, rate):
        k = self.k
        x = self.ekf.x[:, 0]
        self.scalar(0.0, [(V, 1.0)], x[V], k["zupt_sigma"] ** 2, math.inf)
        if rate is not None:
            # The spread of the samples at standstill replaces the configured noise
            # once enough of them are in, never below a quarter of it (a flat output
            # is not a quieter gyro).
            self.still_noise.add(rate)
            sigma = self.still_noise.sigma(k["noise_samples"])
            if sigma is not None and k["noise_samples"] > 0:
                self.gyro_sigma = max(sigma, 0.25 * k["gyro_sigma"])
            x = self.ekf.x[:, 0]
            self.scalar(rate, [(B, 1.0)], x[B], self.gyro_sigma**2, k["odo_gate"])

    def speed_update(self, ds, dt):
        k = self.k
        x = self.ekf.x[:, 0]
        slide_speed = (self.slide_sigma() * k["wheelbase"]) ** 2
        var = self.quantization()[0] / (dt * dt) + (k["slip_rel"] * x[V]) ** 2 + slide_speed
        return self.scalar(ds / dt, [(V, 1.0)], x[V], var, k["odo_gate"])

    def accumulate_yaw(self, rate, dth, ds, beta, dt):
        k = self.k
        w = self.window
        w[5] = max(w[5], abs(beta))
        w[0] += rate * dt
        w[1] += dth
        w[2] += ds
        w[3] += dt
        w[4] += 1
        w[6] += self.slide_sigma() * dt
        if w[3] < k["yaw_window"]:
            return
        g, o, s, T, n, beta_max, slide_rad = w
        self.new_window()
        x = self.ekf.x[:, 0]
        # Odometry's yaw scrubs more towards full lock: 1 + (β/β_s)⁴.
        lock = 1.0 + (beta_max / k["scrub_beta"]) ** 4
        var = (
            self.quantization()[1]
            + k["q_yaw_per_m"] * abs(s)
            + (k["scrub_rel"] * o * lock) ** 2
            + self.gyro_sigma**2 * (T / n) * T
            + slide_rad**2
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

    def compass_update(self, heading, still, learn):
        """The compass measures θ + b_c, its noise learnt (at rest, and from absorbed
        innovations on the move when `learn`)."""
        k = self.k
        nominal = k["compass_sigma"] ** 2
        if still:
            self.compass_noise.at_rest(heading, nominal)
        x, P = self.ekf.x[:, 0], self.ekf.P
        predicted = x[TH] + x[BC]
        hph = P[TH, TH] + 2.0 * P[TH, BC] + P[BC, BC]
        var = nominal * self.compass_noise.scale
        if self.scalar(heading, [(TH, 1.0), (BC, 1.0)], predicted, var, k["compass_gate"], True):
            if learn and not still:
                y = wrap_angle(heading - predicted)
                self.compass_noise.innovation(y * y, hph, nominal)


def optional(v):
    return v if math.isfinite(v) else None


def main():
    path = sys.argv[1]
    with open(path) as f:
        header = f.readline()[2:].split()
        consts = {kv.split("=")[0]: float(kv.split("=")[1]) for kv in header}
        f.readline()
        rows = [line.split(",") for line in f]
    # t, dt, has_odo, ds, dtheta, yaw_from_wheels, beta, curvature, rate, compass, quiet,
    # quantum, trig... (filterpy_input.rs)
    frames = [
        (
            float(r[1]),
            (float(r[3]), float(r[4]), r[5] == "1") if r[2] == "1" else None,
            float(r[6]),
            float(r[7]),
            optional(float(r[8])),
            optional(float(r[9])),
            int(r[10]),
            float(r[11]),
            [(float(r[i]), float(r[i + 1])) for i in range(12, len(r), 2)],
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
