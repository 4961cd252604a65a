//! A recorded run replayed through a parameterized odometry: its samples gathered into
//! short blocks once, R's trajectory integrated from them for any parameter values, the
//! windows of the truth, and the residuals of the relative motions over them.

use super::params::Model;
use super::time_index::TimeIndex;
use super::window::{in_chord_frame, rotate, Window};
use crate::error::{CalibError, Result};
use odocab_model::geometry::MAX_WHEELS;
use odocab_model::odometry::integrate;
use odocab_model::run::{wheel_index, RecordedRun, WheelSignal};
use odocab_model::{wrap_angle, Integration, Pose2, SteerGeometry, Vehicle, WheelOdometry};

/// A run's samples gathered into blocks of about `block_s`: the wheels' rotations and the
/// steering's mean reading over each. The odometry is linear in the rotations, so only
/// the linkage's geometry at the block's mean φ is an approximation (second order in
/// the change of φ over a block).
#[derive(Clone, Debug)]
pub(crate) struct Blocks {
    /// Block boundaries on the log's clock: `t[0]` the start, `t[i + 1]` the end of block i.
    pub t: Vec<f64>,
    /// Rotation of each of the vehicle's wheels over the block, rad (a speed wheel's
    /// distance over its nominal radius); NaN: no data.
    pub rot: Vec<[f64; MAX_WHEELS]>,
    /// Mean steering reading over the block; NaN: none.
    pub steer: Vec<f64>,
    /// Where a time falls among `t`.
    pub index: TimeIndex,
}

/// How a run's wheel enters the blocks.
#[derive(Clone, Copy)]
enum Source {
    None,
    Counts {
        run_index: usize,
        rad_per_count: f64,
    },
    Speed {
        run_index: usize,
        radius: f64,
    },
}

impl Blocks {
    pub(crate) fn new(run: &RecordedRun, vehicle: &Vehicle, block_s: f64) -> Result<Blocks> {
        if run.samples.len() < 2 {
            return Err(CalibError::NotEnoughData(format!(
                "{}: {} sample(s), at least 2 needed",
                run.source,
                run.samples.len()
            )));
        }
        let mut sources = [Source::None; MAX_WHEELS];
        for (slot, w) in sources.iter_mut().zip(vehicle.wheels()) {
            let i = wheel_index(w.id);
            *slot = match run.signals.wheels[i] {
                Some(WheelSignal::Counts { counts_per_rev }) => Source::Counts {
                    run_index: i,
                    rad_per_count: std::f64::consts::TAU / counts_per_rev,
                },
                Some(WheelSignal::SpeedMS) => Source::Speed {
                    run_index: i,
                    radius: w.radius_m,
                },
                None => Source::None,
            };
        }
        let n_est = (run.samples.len() / 4).max(2);
        let mut blocks = Blocks {
            t: Vec::with_capacity(n_est),
            rot: Vec::with_capacity(n_est),
            steer: Vec::with_capacity(n_est),
            index: TimeIndex::default(),
        };
        // Per wheel: the count at the last block's end, the last count seen, and the
        // distance of a speed wheel so far in the block.
        let mut reference = [f64::NAN; MAX_WHEELS];
        let mut last = [f64::NAN; MAX_WHEELS];
        let mut distance = [0.0; MAX_WHEELS];
        let mut seen = [false; MAX_WHEELS];
        let (mut steer_sum, mut steer_n) = (0.0, 0u32);
        let first = &run.samples[0];
        let mut block_start = first.time_s;
        blocks.t.push(block_start);
        let mut previous = *first;
        for (i, source) in sources.iter().enumerate() {
            if let Source::Counts { run_index, .. } = source {
                reference[i] = first.wheels[*run_index];
                last[i] = reference[i];
            }
        }
        if first.steer.is_finite() {
            steer_sum += first.steer;
            steer_n += 1;
        }
        for s in &run.samples[1..] {
            if !increasing(previous.time_s, s.time_s) {
                return Err(CalibError::NotEnoughData(format!(
                    "{}: sample times must increase ({} s after {} s)",
                    run.source, s.time_s, previous.time_s
                )));
            }
            let dt = s.time_s - previous.time_s;
            for (i, source) in sources.iter().enumerate() {
                match *source {
                    Source::None => {}
                    Source::Counts { run_index, .. } => {
                        let c = s.wheels[run_index];
                        if c.is_finite() {
                            if !reference[i].is_finite() {
                                reference[i] = c;
                            }
                            last[i] = c;
                            seen[i] = true;
                        }
                    }
                    Source::Speed { run_index, .. } => {
                        let (v0, v1) = (previous.wheels[run_index], s.wheels[run_index]);
                        let v = match (v0.is_finite(), v1.is_finite()) {
                            (true, true) => Some((v0 + v1) / 2.0),
                            (false, true) => Some(v1),
                            (true, false) => Some(v0),
                            (false, false) => None,
                        };
                        if let Some(v) = v {
                            distance[i] += v * dt;
                            seen[i] = true;
                        }
                    }
                }
            }
            if s.steer.is_finite() {
                steer_sum += s.steer;
                steer_n += 1;
            }
            previous = *s;
            if s.time_s - block_start >= block_s * (1.0 - 1e-9) {
                let mut rot = [f64::NAN; MAX_WHEELS];
                for (i, source) in sources.iter().enumerate() {
                    match *source {
                        Source::None => {}
                        Source::Counts { rad_per_count, .. } => {
                            if seen[i] {
                                rot[i] = (last[i] - reference[i]) * rad_per_count;
                                reference[i] = last[i];
                            }
                        }
                        Source::Speed { radius, .. } => {
                            if seen[i] {
                                rot[i] = distance[i] / radius;
                            }
                            distance[i] = 0.0;
                        }
                    }
                    seen[i] = false;
                }
                blocks.rot.push(rot);
                blocks.steer.push(if steer_n > 0 {
                    steer_sum / f64::from(steer_n)
                } else {
                    f64::NAN
                });
                steer_sum = 0.0;
                steer_n = 0;
                block_start = s.time_s;
                blocks.t.push(block_start);
            }
        }
        blocks.index = TimeIndex::new(&blocks.t);
        Ok(blocks)
    }

    /// The blocks that end by `end` (log clock), at least one boundary.
    pub(crate) fn head(&self, end: f64) -> Blocks {
        let k = self.t.partition_point(|&t| t <= end).max(1);
        Blocks {
            t: self.t[..k].to_vec(),
            rot: self.rot[..k - 1].to_vec(),
            steer: self.steer[..k - 1].to_vec(),
            index: TimeIndex::new(&self.t[..k]),
        }
    }
}

/// R's replayed trajectory at the block boundaries: pose, and the path length and the
/// absolute turn accumulated since the start.
#[derive(Clone, Debug, Default)]
pub(crate) struct Trajectory {
    pub pose: Vec<[f64; 3]>,
    pub cum: Vec<[f64; 2]>,
}

/// Replays `blocks` through `model`'s odometry from the origin into `out`.
pub(crate) fn replay(model: &Model, blocks: &Blocks, out: &mut Trajectory) {
    replay_with(model, blocks, None, out)
}

/// The linkage's geometry at each block's φ for `model`'s vehicle and steering, as
/// [`replay`] computes it (its trigonometry is most of a block's cost): kept for the
/// replays that change only the wheels' radii.
pub(crate) fn geometries(model: &Model, blocks: &Blocks) -> Vec<SteerGeometry> {
    let mut walk = GeometryWalk::new(model);
    blocks
        .steer
        .iter()
        .map(|&reading| walk.next(reading))
        .collect()
}

/// The geometry block after block: φ from each block's mean reading (the last one's
/// when a block has none).
struct GeometryWalk<'m> {
    model: &'m Model,
    phi: f64,
    geometry: SteerGeometry,
}

impl<'m> GeometryWalk<'m> {
    fn new(model: &'m Model) -> Self {
        GeometryWalk {
            model,
            phi: model.steer.angle(0.0),
            geometry: SteerGeometry::unset(),
        }
    }

    fn next(&mut self, reading: f64) -> SteerGeometry {
        if reading.is_finite() {
            self.phi = self.model.steer.angle(reading);
        }
        self.geometry = self.geometry.at(&self.model.vehicle, self.phi);
        self.geometry
    }
}

/// Replays `blocks` through `model`'s odometry from the origin into `out`, with the
/// blocks' geometries `known` ([`geometries`] of a model with this one's vehicle
/// geometry and steering) or computed here.
pub(crate) fn replay_with(
    model: &Model,
    blocks: &Blocks,
    known: Option<&[SteerGeometry]>,
    out: &mut Trajectory,
) {
    let vehicle = &model.vehicle;
    let odometry = WheelOdometry::new(vehicle);
    out.pose.clear();
    out.cum.clear();
    out.pose.reserve(blocks.t.len());
    out.cum.reserve(blocks.t.len());
    let mut pose = Pose2::default();
    let (mut path, mut turn) = (0.0, 0.0);
    out.pose.push([0.0; 3]);
    out.cum.push([0.0; 2]);
    let mut walk = GeometryWalk::new(model);
    let template = vehicle.per_wheel(|_| None::<f64>);
    for (k, (rot, &reading)) in blocks.rot.iter().zip(&blocks.steer).enumerate() {
        let geometry = match known {
            Some(g) => g[k],
            None => walk.next(reading),
        };
        let mut rotations = template;
        let mut any = false;
        for (w, &r) in vehicle.wheels().iter().zip(rot) {
            if r.is_finite() {
                rotations.set(w.id, Some(r));
                any = true;
            }
        }
        if any {
            if let Ok(step) = odometry.increment_with(&rotations, &geometry) {
                let inc = step.increment;
                pose = integrate(pose, inc, Integration::ExactArc);
                path += inc.ds.abs();
                turn += inc.dtheta.abs();
            }
        }
        out.pose.push([pose.x, pose.y, pose.theta]);
        out.cum.push([path, turn]);
    }
}

/// Linear interpolation of the trajectory at `time` (log clock); `None` outside it.
pub(crate) fn at(blocks: &Blocks, traj: &Trajectory, time: f64) -> Option<([f64; 3], [f64; 2])> {
    let t = &blocks.t;
    let n = t.len().min(traj.pose.len());
    if n == 0 || !(time >= t[0] && time <= t[n - 1]) {
        return None;
    }
    let j = blocks.index.upper(t, time).min(n);
    if j >= n {
        return Some((traj.pose[n - 1], traj.cum[n - 1]));
    }
    let i = j.saturating_sub(1);
    let span = t[j] - t[i];
    let f = if span > 0.0 {
        (time - t[i]) / span
    } else {
        0.0
    };
    let lerp = |a: f64, b: f64| a + f * (b - a);
    let (p, q) = (traj.pose[i], traj.pose[j]);
    let (c, d) = (traj.cum[i], traj.cum[j]);
    Some((
        [lerp(p[0], q[0]), lerp(p[1], q[1]), lerp(p[2], q[2])],
        [lerp(c[0], d[0]), lerp(c[1], d[1])],
    ))
}

/// The tracked pose of R's pose `p` for `tracker` (dx, dy in the body frame, m, and the
/// tracked pose's yaw relative to the body, rad).
pub(crate) fn tracked(p: [f64; 3], tracker: [f64; 3]) -> [f64; 3] {
    let (s, c) = p[2].sin_cos();
    tracked_at(p, s, c, tracker)
}

/// [`tracked`] with the heading's sine `s` and cosine `c` known.
fn tracked_at(p: [f64; 3], s: f64, c: f64, tracker: [f64; 3]) -> [f64; 3] {
    [
        p[0] + c * tracker[0] - s * tracker[1],
        p[1] + s * tracker[0] + c * tracker[1],
        p[2] + tracker[2],
    ]
}

/// The three residuals of one window, prediction minus truth: with the truth's heading,
/// the tracked point's displacement in the frame of the window's start (along, across)
/// and the heading change; without, the first half's chord length and the second half's
/// displacement in the frame of the first half's chord (along, across). `None` when an
/// end falls outside the replayed trajectory.
pub(crate) fn window_residuals(
    run: &RecordedRun,
    blocks: &Blocks,
    traj: &Trajectory,
    model: &Model,
    w: &Window,
) -> Option<[f64; 3]> {
    let tau = model.time_offsets.get(w.run).copied().unwrap_or(0.0);
    residuals_from(run.truth_has_heading, w, |i| {
        let q =
            at(blocks, traj, run.truth[i].time_s - tau).map(|(p, _)| tracked(p, model.tracker))?;
        let (s, c) = q[2].sin_cos();
        Some((q, s, c))
    })
}

/// [`window_residuals`] of `w` from `predicted`, the tracked pose predicted at a truth
/// sample with its heading's sine and cosine; `heading`: whether the truth has one.
fn residuals_from(
    heading: bool,
    w: &Window,
    mut predicted: impl FnMut(usize) -> Option<([f64; 3], f64, f64)>,
) -> Option<[f64; 3]> {
    let truth = w.truth;
    let ((qa, sa, ca), (qb, _, _)) = (predicted(w.a)?, predicted(w.b)?);
    if heading {
        // The displacement turned by −θ_a.
        let (dx, dy) = (qb[0] - qa[0], qb[1] - qa[1]);
        let d_pred = [ca * dx + sa * dy, ca * dy - sa * dx];
        let dtheta = wrap_angle((qb[2] - qa[2]) - truth[2]);
        Some([d_pred[0] - truth[0], d_pred[1] - truth[1], dtheta])
    } else {
        let (qm, _, _) = predicted(w.m)?;
        let chord = [qm[0] - qa[0], qm[1] - qa[1]];
        let e_pred = in_chord_frame(chord, [qb[0] - qm[0], qb[1] - qm[1]]);
        Some([
            chord[0].hypot(chord[1]) - truth[0],
            e_pred[0] - truth[1],
            e_pred[1] - truth[2],
        ])
    }
}

/// The windows' residuals of one run's replay, each truth sample looked up once: the
/// ladder's windows share their ends (a node ends a window at every level), and the
/// look-up and the heading's sine and cosine are most of a residual's cost. R's pose is
/// kept, not the tracked point's, so that the look-ups serve every tracker (the global
/// stage's tracked-pose steps). The same numbers as [`window_residuals`] (to rounding).
pub(crate) struct RunResiduals<'a> {
    run: &'a RecordedRun,
    blocks: &'a Blocks,
    traj: &'a Trajectory,
    /// The truth's clock offset the look-ups are for.
    tau: f64,
    /// Per truth sample: not yet looked up, or what the look-up found.
    cache: Vec<Option<LookedUp>>,
    /// The tracker's yaw last asked for, with its sine and cosine.
    yaw: (f64, f64, f64),
}

/// R's pose at a truth sample with its heading's sine and cosine; `None` outside the
/// replay.
type LookedUp = Option<([f64; 3], f64, f64)>;

impl<'a> RunResiduals<'a> {
    /// For `run` replayed as `traj` over `blocks`, its truth's clock `tau` ahead.
    pub(crate) fn new(
        run: &'a RecordedRun,
        blocks: &'a Blocks,
        traj: &'a Trajectory,
        tau: f64,
    ) -> Self {
        RunResiduals {
            run,
            blocks,
            traj,
            tau,
            cache: vec![None; run.truth.len()],
            yaw: (0.0, 0.0, 1.0),
        }
    }

    /// The look-ups made for the clock offset `tau` (forgotten if they were for another).
    pub(crate) fn retime(&mut self, tau: f64) {
        if tau.to_bits() != self.tau.to_bits() {
            self.tau = tau;
            self.cache.iter_mut().for_each(|c| *c = None);
        }
    }

    /// The three residuals of window `w` (of this run) for the tracked pose `tracker`, as
    /// [`window_residuals`].
    pub(crate) fn of(&mut self, w: &Window, tracker: [f64; 3]) -> Option<[f64; 3]> {
        if tracker[2].to_bits() != self.yaw.0.to_bits() {
            let (s, c) = tracker[2].sin_cos();
            self.yaw = (tracker[2], s, c);
        }
        let RunResiduals {
            run,
            blocks,
            traj,
            tau,
            cache,
            yaw: (_, sy, cy),
        } = self;
        residuals_from(run.truth_has_heading, w, |i| {
            let looked_up = *cache[i].get_or_insert_with(|| {
                at(blocks, traj, run.truth[i].time_s - *tau).map(|(p, _)| {
                    let (s, c) = p[2].sin_cos();
                    (p, s, c)
                })
            });
            // The tracked heading θ + yaw by the sum formulas.
            looked_up.map(|(p, s, c)| {
                (
                    tracked_at(p, s, c, tracker),
                    s * *cy + c * *sy,
                    c * *cy - s * *sy,
                )
            })
        })
    }
}

/// The odometry's path length and absolute turn over a window, and the length of the
/// truth's displacement over the part of it a heading residual covers.
pub(crate) fn window_extent(
    run: &RecordedRun,
    blocks: &Blocks,
    traj: &Trajectory,
    model: &Model,
    w: &Window,
) -> Option<[f64; 3]> {
    let tau = model.time_offsets.get(w.run).copied().unwrap_or(0.0);
    let cum = |i: usize| at(blocks, traj, run.truth[i].time_s - tau).map(|(_, c)| c);
    let (ca, cb) = (cum(w.a)?, cum(w.b)?);
    let (tm, tb) = (&run.truth[w.m], &run.truth[w.b]);
    Some([
        cb[0] - ca[0],
        cb[1] - ca[1],
        (tb.x_m - tm.x_m).hypot(tb.y_m - tm.y_m),
    ])
}

/// `b > a`, false for NaN.
fn increasing(a: f64, b: f64) -> bool {
    b > a
}

/// The predicted tracked point at every truth sample inside the replay, aligned to the
/// truth by the rigid motion that minimizes the squared position errors (Horn's closed
/// form in the plane), and what the alignment is.
#[derive(Clone, Debug, Default)]
pub(crate) struct Aligned {
    /// (truth index, predicted x, y, heading) after alignment.
    pub points: Vec<(usize, [f64; 3])>,
    /// R's start pose in the truth's frame, m and rad.
    pub start: [f64; 3],
    /// RMS of the position errors, m.
    pub ate_m: f64,
    /// Sum of the squared position errors, m², and their count.
    pub sq_sum: f64,
}

pub(crate) fn align(
    run: &RecordedRun,
    blocks: &Blocks,
    traj: &Trajectory,
    model: &Model,
    run_index: usize,
) -> Aligned {
    let tau = model.time_offsets.get(run_index).copied().unwrap_or(0.0);
    let mut raw: Vec<(usize, [f64; 3])> = Vec::with_capacity(run.truth.len());
    for (i, p) in run.truth.iter().enumerate() {
        if !(p.x_m.is_finite() && p.y_m.is_finite()) {
            continue;
        }
        if let Some((pose, _)) = at(blocks, traj, p.time_s - tau) {
            raw.push((i, tracked(pose, model.tracker)));
        }
    }
    if raw.is_empty() {
        return Aligned::default();
    }
    let pairs = raw
        .iter()
        .map(|(i, q)| ([q[0], q[1]], [run.truth[*i].x_m, run.truth[*i].y_m]));
    let Some(motion) = odocab_model::rigid_alignment(pairs) else {
        return Aligned::default();
    };
    let (phi, shift) = (motion.theta, [motion.x, motion.y]);
    let place = |q: [f64; 3]| {
        let r = rotate(phi, [q[0], q[1]]);
        [r[0] + shift[0], r[1] + shift[1], q[2] + phi]
    };
    let mut sq_sum = 0.0;
    let points: Vec<(usize, [f64; 3])> = raw
        .into_iter()
        .map(|(i, q)| {
            let p = place(q);
            sq_sum += (p[0] - run.truth[i].x_m).powi(2) + (p[1] - run.truth[i].y_m).powi(2);
            (i, p)
        })
        .collect();
    let start = place([0.0, 0.0, 0.0]);
    Aligned {
        ate_m: (sq_sum / points.len() as f64).sqrt(),
        points,
        start,
        sq_sum,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use odocab_model::run::{RunSample, RunSignals, TruthSample};

    /// A straight run at 1 m/s on the rear wheels' counts, 100 Hz, truth at 10 Hz with
    /// a gap of 2 s from 10 s.
    pub(crate) fn straight() -> (Vehicle, RecordedRun) {
        let v = Vehicle::cycab();
        let cpr = 4096.0;
        let mut signals = RunSignals::default();
        for i in [3, 4] {
            signals.wheels[i] = Some(WheelSignal::Counts {
                counts_per_rev: cpr,
            });
        }
        let samples = (0..=2000)
            .map(|k| {
                let t = f64::from(k) * 0.01;
                let mut s = RunSample::empty(t);
                let counts = (t / 0.2 / std::f64::consts::TAU * cpr).floor();
                s.wheels[3] = counts;
                s.wheels[4] = counts;
                s
            })
            .collect();
        let truth = (0..=200)
            .map(|k| f64::from(k) * 0.1)
            .filter(|t| !(10.0..12.0).contains(t))
            .map(|t| TruthSample {
                time_s: t,
                x_m: t,
                y_m: 0.0,
                theta_rad: 0.0,
            })
            .collect();
        let run = RecordedRun {
            source: "test".into(),
            signals,
            samples,
            truth,
            truth_has_heading: true,
        };
        (v, run)
    }

    pub(crate) fn model(v: &Vehicle) -> Model {
        Model {
            vehicle: v.clone(),
            steer: odocab_filter::SteerCalibration::IDENTITY,
            tracker: [0.0; 3],
            time_offsets: vec![0.0],
        }
    }

    #[test]
    fn a_straight_replay_follows_the_counts_and_interpolates() {
        let (v, run) = straight();
        let blocks = Blocks::new(&run, &v, 0.02).expect("blocks");
        assert_eq!(blocks.t.len(), 1001);
        let mut traj = Trajectory::default();
        replay(&model(&v), &blocks, &mut traj);
        let (p, c) = at(&blocks, &traj, 15.005).expect("inside");
        // Floored counts lag by less than one count (0.3 mm).
        assert!((p[0] - 15.005).abs() < 1e-3, "{p:?}");
        assert!(p[1].abs() < 1e-12 && p[2].abs() < 1e-12);
        assert!((c[0] - p[0]).abs() < 1e-12);
        assert!(at(&blocks, &traj, 20.5).is_none());
    }
}
