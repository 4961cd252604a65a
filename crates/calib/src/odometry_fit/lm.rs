//! Robust Levenberg–Marquardt over the windows' residuals.
//!
//! Written here rather than taken from the `levenberg-marquardt` crate (rust-cv): its
//! 0.15 is built on nalgebra 0.34, the workspace on 0.35, and two nalgebras would not
//! share a matrix type; the robust weights also change between iterations, which that
//! crate's fixed least-squares problem does not express. What is here is the textbook
//! algorithm with Marquardt's scaling of the damping by diag(JᵀWJ).

use super::params::{Layout, Model, Nominals};
use super::replay::{geometries, replay_with, Blocks, RunResiduals, Trajectory};
use super::window::Window;
use crate::error::Result;
use nalgebra::{DMatrix, DVector};
use odocab_model::run::RecordedRun;
use odocab_model::SteerGeometry;

/// The robust loss the residuals are weighted by (iteratively reweighted least squares).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum RobustLoss {
    /// Plain least squares.
    None,
    /// Huber: quadratic up to `k` scale units, linear beyond (weight k/|z|).
    Huber {
        /// Threshold, in units of the residuals' robust scale (1.345: 95 % efficiency
        /// on Gaussian residuals).
        k: f64,
    },
    /// Cauchy: weight 1/(1 + (z/c)²), which all but ignores gross outliers.
    Cauchy {
        /// Scale, in units of the residuals' robust scale (2.385: 95 % efficiency).
        c: f64,
    },
}

impl RobustLoss {
    /// The IRLS weight of a residual of `z` scale units.
    pub fn weight(self, z: f64) -> f64 {
        match self {
            RobustLoss::None => 1.0,
            RobustLoss::Huber { k } => {
                if z.abs() <= k {
                    1.0
                } else {
                    k / z.abs()
                }
            }
            RobustLoss::Cauchy { c } => 1.0 / (1.0 + (z / c).powi(2)),
        }
    }
}

/// Residual groups: three per window (along, across, heading or chord).
pub(crate) const GROUPS: usize = 3;

/// The least-squares problem over a set of runs.
pub(crate) struct Problem<'a> {
    pub layout: &'a Layout,
    pub nominals: &'a Nominals,
    pub runs: &'a [RecordedRun],
    pub blocks: Vec<Blocks>,
    pub windows: Vec<Window>,
    /// Whether the truth gives the heading (the residuals' components).
    pub heading: bool,
}

impl Problem<'_> {
    /// The same problem over the first `seconds` of each run's log: the blocks up to
    /// then, the windows that end before.
    pub(crate) fn head(&self, seconds: f64) -> Problem<'_> {
        let mut cut = Vec::with_capacity(self.blocks.len());
        let blocks: Vec<Blocks> = self
            .blocks
            .iter()
            .map(|b| {
                let end = b.t.first().map_or(0.0, |t0| t0 + seconds);
                let head = b.head(end);
                cut.push(head.t[head.t.len() - 1]);
                head
            })
            .collect();
        let windows = self
            .windows
            .iter()
            .filter(|w| {
                let tau = self
                    .nominals
                    .time_offsets_s
                    .get(w.run)
                    .copied()
                    .unwrap_or(0.0);
                self.runs[w.run].truth[w.b].time_s - tau <= cut[w.run]
            })
            .copied()
            .collect();
        Problem {
            layout: self.layout,
            nominals: self.nominals,
            runs: self.runs,
            blocks,
            windows,
            heading: self.heading,
        }
    }

    /// The residuals' robust scales per ladder step.
    pub(crate) fn scales(&self, r: &DVector<f64>, floor: f64) -> Scales {
        group_scales(r, &self.windows, self.heading, floor)
    }

    pub(crate) fn model(&self, values: &[f64]) -> Result<Model> {
        self.layout.model(values, self.nominals, self.runs.len())
    }

    pub(crate) fn trajectories(&self, model: &Model) -> Vec<Trajectory> {
        self.trajectories_with(model, None)
    }

    /// [`Problem::trajectories`] on each run's blocks' `known` geometries
    /// ([`replay_with`]).
    fn trajectories_with(
        &self,
        model: &Model,
        known: Option<&[Vec<SteerGeometry>]>,
    ) -> Vec<Trajectory> {
        self.blocks
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let mut t = Trajectory::default();
                replay_with(model, b, known.map(|k| k[i].as_slice()), &mut t);
                t
            })
            .collect()
    }

    /// The residual vector, three per window; a window whose end falls outside the
    /// replay (a time offset pushed it off the log) gives zeros.
    pub(crate) fn residuals(&self, model: &Model, trajs: &[Trajectory]) -> DVector<f64> {
        let mut lookups = self.lookups(model, trajs);
        self.residuals_with(model, &mut lookups)
    }

    /// Per run, the replay `trajs` to be looked up at the truth's samples (once each) at
    /// `model`'s clock offsets.
    pub(crate) fn lookups<'t>(
        &'t self,
        model: &Model,
        trajs: &'t [Trajectory],
    ) -> Vec<RunResiduals<'t>> {
        (0..self.runs.len())
            .map(|i| {
                let tau = model.time_offsets.get(i).copied().unwrap_or(0.0);
                RunResiduals::new(&self.runs[i], &self.blocks[i], &trajs[i], tau)
            })
            .collect()
    }

    /// [`Problem::residuals`] from `lookups` (of the trajectories `model` replays): those
    /// made at a clock offset other than `model`'s are made again.
    pub(crate) fn residuals_with(
        &self,
        model: &Model,
        lookups: &mut [RunResiduals],
    ) -> DVector<f64> {
        for (i, l) in lookups.iter_mut().enumerate() {
            l.retime(model.time_offsets.get(i).copied().unwrap_or(0.0));
        }
        let mut r = DVector::zeros(GROUPS * self.windows.len());
        for (k, w) in self.windows.iter().enumerate() {
            if let Some(v) = lookups[w.run].of(w, model.tracker) {
                for g in 0..GROUPS {
                    r[GROUPS * k + g] = v[g];
                }
            }
        }
        r
    }

    /// Residuals at `values`, with the trajectories; `None` if the values make no vehicle.
    pub(crate) fn evaluate(&self, values: &[f64]) -> Option<(DVector<f64>, Vec<Trajectory>)> {
        let model = self.model(values).ok()?;
        let trajs = self.trajectories(&model);
        Some((self.residuals(&model, &trajs), trajs))
    }

    /// Forward-difference Jacobian over the `free` parameters, columns shared between
    /// the available cores; a column whose parameter leaves R's trajectory alone
    /// (tracker, time offset) reuses `base`. A worker's panic is an error.
    pub(crate) fn jacobian(
        &self,
        values: &[f64],
        free: &[usize],
        r0: &DVector<f64>,
        base: &[Trajectory],
    ) -> Result<DMatrix<f64>> {
        let m = r0.len();
        // The radii's columns replay on the geometry at `values`.
        let shared: Option<Vec<Vec<SteerGeometry>>> = free
            .iter()
            .any(|&j| self.layout.params[j].kind.scales_wheels_only())
            .then(|| self.model(values).ok())
            .flatten()
            .map(|model| self.blocks.iter().map(|b| geometries(&model, b)).collect());
        let column = |j: usize| -> DVector<f64> {
            let p = &self.layout.params[j];
            // Forward, or backward where the forward step makes no valid vehicle.
            let mut h = 1e-4 * p.range;
            let mut v = values.to_vec();
            v[j] += h;
            let model = match self.model(&v) {
                Ok(model) => model,
                Err(_) => {
                    h = -h;
                    v[j] = values[j] + h;
                    let Ok(model) = self.model(&v) else {
                        return DVector::zeros(m);
                    };
                    model
                }
            };
            let r = if p.kind.moves_trajectory() {
                let known = shared.as_deref().filter(|_| p.kind.scales_wheels_only());
                let trajs = self.trajectories_with(&model, known);
                self.residuals(&model, &trajs)
            } else {
                self.residuals(&model, base)
            };
            (r - r0) / h
        };
        let threads = crate::parallel::threads(free.len(), 8);
        let columns: Vec<DVector<f64>> = if threads <= 1 {
            free.iter().map(|&j| column(j)).collect()
        } else {
            let mut out: Vec<DVector<f64>> = vec![DVector::zeros(m); free.len()];
            let shares = crate::parallel::on_threads(threads, "Jacobian", |t| {
                (t..free.len())
                    .step_by(threads)
                    .map(|c| (c, column(free[c])))
                    .collect::<Vec<_>>()
            })?;
            for (c, col) in shares.into_iter().flatten() {
                out[c] = col;
            }
            out
        };
        let mut j = DMatrix::zeros(m, free.len());
        for (c, col) in columns.iter().enumerate() {
            j.set_column(c, col);
        }
        Ok(j)
    }
}

/// `f` of each of `items`, in order, shared between the available cores (at most 8).
pub(crate) fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Result<Vec<R>> {
    let threads = crate::parallel::threads(items.len(), 8);
    if threads <= 1 {
        return Ok(items.iter().map(&f).collect());
    }
    let chunk = items.len().div_ceil(threads);
    let parts = crate::parallel::on_threads(threads, "parallel map", |t| {
        items
            .chunks(chunk)
            .nth(t)
            .map_or_else(Vec::new, |part| part.iter().map(&f).collect::<Vec<R>>())
    })?;
    Ok(parts.into_iter().flatten().collect())
}

/// Below this many windows a group's MAD says little (of three residuals, two alike
/// make it near zero and their weights huge): the scale is then at least the RMS about
/// the median, and at least what the last well-sampled length's scale grows to.
const FEW_WINDOWS: usize = 10;

/// The robust scales of the residuals, per ladder step and component.
pub(crate) type Scales = Vec<[f64; GROUPS]>;

/// How a component's scale grows with the window's length when it is extrapolated:
/// along and heading errors (and the chord) in proportion to the length (a scale error,
/// a heading bias), the across error of the second half without a heading and the
/// across error with one as length^1.5 (a random walk of the heading).
fn growth(heading: bool, g: usize) -> f64 {
    match (heading, g) {
        (true, 1) | (false, 2) => 1.5,
        _ => 1.0,
    }
}

/// The robust scale of each ladder step's residual group: 1.4826 × the median absolute
/// deviation from the group's median (the σ of Gaussian residuals), floored at `floor`;
/// with fewer than [`FEW_WINDOWS`] windows at that step, at least the RMS about the
/// median and the shorter steps' scale grown to this length.
pub(crate) fn group_scales(
    r: &DVector<f64>,
    windows: &[Window],
    heading: bool,
    floor: f64,
) -> Scales {
    let levels = super::window::levels(windows);
    let mut out: Scales = vec![[floor; GROUPS]; levels];
    // The last step with enough windows, per component: (level, scale).
    let mut reference: [Option<(usize, f64)>; GROUPS] = [None; GROUPS];
    for (level, o) in out.iter_mut().enumerate() {
        let rows: Vec<usize> = (0..windows.len())
            .filter(|&k| windows[k].level == level)
            .collect();
        for (g, slot) in o.iter_mut().enumerate() {
            let mut v: Vec<f64> = rows.iter().map(|&k| r[GROUPS * k + g]).collect();
            if v.is_empty() {
                continue;
            }
            let med = median(&mut v);
            let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
            let rms = (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt();
            let mad = 1.4826 * median(&mut dev);
            let scale = if v.len() < FEW_WINDOWS {
                let grown = reference[g].map_or(0.0, |(l, s)| {
                    s * 2f64.powf(growth(heading, g) * (level - l) as f64)
                });
                mad.max(rms).max(grown)
            } else {
                reference[g] = Some((level, mad.max(floor)));
                mad
            };
            *slot = scale.max(floor);
        }
    }
    out
}

/// Median (sorts `v`).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// IRLS weights (including 1/σ²) for residuals `r`, the longer windows' also times the
/// trust of their ends: a truth sample both of whose adjacent shortest windows are gross
/// outliers (a GPS jump) spoils every window that ends there, and one bad fix must not
/// drag a long baseline. An end's trust is the larger of its two shortest windows'
/// Cauchy weights 1/(1 + (z/2.385)²), z their worst component in scale units.
pub(crate) fn weights(
    r: &DVector<f64>,
    windows: &[Window],
    scales: &Scales,
    loss: RobustLoss,
) -> DVector<f64> {
    let cauchy = RobustLoss::Cauchy { c: 2.385 };
    let mut trust: std::collections::HashMap<(usize, usize), f64> =
        std::collections::HashMap::new();
    for (k, w) in windows.iter().enumerate() {
        if w.level != 0 {
            continue;
        }
        let q = (0..GROUPS)
            .map(|g| cauchy.weight(r[GROUPS * k + g] / scales[0][g]))
            .fold(1.0, f64::min);
        for end in [w.a, w.b] {
            let t = trust.entry((w.run, end)).or_insert(0.0);
            *t = t.max(q);
        }
    }
    let end_trust = |w: &Window| {
        if w.level == 0 {
            return 1.0;
        }
        let of = |i: usize| trust.get(&(w.run, i)).copied().unwrap_or(1.0);
        of(w.a).min(of(w.b))
    };
    DVector::from_iterator(
        r.len(),
        r.iter().enumerate().map(|(i, &x)| {
            let w = &windows[i / GROUPS];
            let s = scales[w.level][i % GROUPS];
            end_trust(w) * loss.weight(x / s) / (s * s)
        }),
    )
}

/// What a fit ends with.
pub(crate) struct Solution {
    pub values: Vec<f64>,
    /// The Jacobian at `values` over the free parameters (unweighted).
    pub jacobian: DMatrix<f64>,
    /// Covariance of the free parameters (in `free` order), scaled by the residuals'
    /// variance factor.
    pub covariance: DMatrix<f64>,
    pub residuals: DVector<f64>,
    pub weights: DVector<f64>,
    pub scales: Scales,
    pub trajectories: Vec<Trajectory>,
    pub iterations: usize,
    /// Σ w r² / (m − n).
    pub variance_factor: f64,
    /// The factor on the covariance for the windows' serial correlation.
    pub correlation_factor: f64,
}

/// Settings of one fit.
pub(crate) struct LmSettings {
    pub loss: RobustLoss,
    pub max_iterations: usize,
    pub scale_floor: f64,
    /// Factor on the covariance for the windows' overlap: the ladder's steps each use the
    /// same data once, so their number.
    pub overlap: f64,
}

/// A Jacobian is reused while it predicts the residuals' change over the last step to
/// this fraction (in the weighted norm): a step it gives is then off by about as much,
/// which the next steps correct, where the robust weights' change between iterations
/// already leaves ~0.6 of the error at each (a fresh forward-difference Jacobian itself
/// predicts a step to ~1 %). On the bench's hour it spares 4 of the first fit's 7.
const LINEAR_TOLERANCE: f64 = 0.1;

/// Converged when no step moves a parameter by more than this fraction of its σ: a
/// hundredth of what the data tell apart (at 10⁻³ the last fit spent 10 more
/// iterations polishing digits the σ does not resolve).
const STEP_TOLERANCE: f64 = 1e-2;

/// A step moves no parameter by more than this many of its resolutions
/// ([`Param::unit`](super::params::Param::unit)); a longer one is shortened as a whole.
/// Marquardt's damping scales with each direction's own curvature, near zero along a
/// direction the runs barely see (a tracker's forward offset on straight runs), so
/// there the damped step stays huge: unclipped, a fit of straight runs walked the
/// tracker 300 m away in one trial fit, on noise.
const MAX_STEP_UNITS: f64 = 10.0;

/// Robust LM from `start` over the `free` parameters; the others stay as in `start`.
///
/// The Jacobian (one replay per parameter that moves R's trajectory) is taken afresh
/// only when it no longer predicts the last step's change of the residuals to
/// [`LINEAR_TOLERANCE`], when its step fails, or to confirm convergence: converged means
/// that the step from the current values with a Jacobian taken there moves no parameter
/// by more than [`STEP_TOLERANCE`] of its σ, the robust scales settled; that Jacobian
/// gives the covariance. `known`: the Jacobian at `start` over `free`, when a fit that stopped
/// there already took it.
pub(crate) fn solve(
    problem: &Problem,
    start: &[f64],
    free: &[usize],
    s: &LmSettings,
    known: Option<DMatrix<f64>>,
) -> Result<Solution> {
    let mut x = start.to_vec();
    let Some((mut r, mut trajs)) = problem.evaluate(&x) else {
        return Err(crate::error::CalibError::NotEnoughData(
            "the nominal parameters make no valid vehicle".into(),
        ));
    };
    let n = free.len();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut scales = problem.scales(&r, s.scale_floor);
    let mut w = weights(&r, &problem.windows, &scales, s.loss);
    let mut jac = match known {
        Some(j) if j.shape() == (r.len(), n) => j,
        _ => problem.jacobian(&x, free, &r, &trajs)?,
    };
    // Whether `jac` was taken at `x`.
    let mut fresh = true;
    let mut scales_settled = false;
    while n > 0 && iterations < s.max_iterations {
        let jw = weighted_rows(&jac, &w);
        let a = jac.transpose() * &jw;
        let g = jw.transpose() * &r;
        let sigmas = step_sigmas(&a);
        if fresh && scales_settled {
            let proposed = damped_step(&a, &g, lambda);
            if proposed.is_some_and(|step| in_sigmas(&step, &sigmas) <= STEP_TOLERANCE) {
                break;
            }
        }
        let Some(Accepted {
            values: trial,
            residuals: rt,
            trajectories: tt,
            step,
        }) = lm_step(problem, &x, free, &a, &g, &r, &w, &mut lambda)
        else {
            if fresh {
                break;
            }
            // A stale Jacobian's step may fail where a fresh one's does not.
            jac = problem.jacobian(&x, free, &r, &trajs)?;
            fresh = true;
            continue;
        };
        iterations += 1;
        let nonlinear = linear_error(&jac, &step, &r, &rt, &w);
        x = trial;
        r = rt;
        trajs = tt;
        let new_scales = problem.scales(&r, s.scale_floor);
        scales_settled = new_scales
            .iter()
            .flatten()
            .zip(scales.iter().flatten())
            .all(|(a, b)| (a - b).abs() <= 1e-3 * b.max(1e-300));
        scales = new_scales;
        w = weights(&r, &problem.windows, &scales, s.loss);
        let size = in_sigmas(&step, &sigmas);
        // A small step is confirmed (or not) from a Jacobian at the new values; the last
        // iteration's gives the covariance.
        if size <= STEP_TOLERANCE || nonlinear > LINEAR_TOLERANCE || iterations >= s.max_iterations
        {
            jac = problem.jacobian(&x, free, &r, &trajs)?;
            fresh = true;
        } else {
            fresh = false;
        }
    }
    // Covariance from the weighted Jacobian at the final values.
    if !fresh {
        jac = problem.jacobian(&x, free, &r, &trajs)?;
    }
    let jw = weighted_rows(&jac, &w);
    let a = jac.transpose() * &jw;
    let m = r.len();
    let dof = (m as f64 - n as f64).max(1.0);
    let variance_factor = weighted_cost(&r, &w) / dof;
    let correlation = serial_correlation_factor(problem, &r, &scales);
    let covariance = pseudo_inverse(&a) * (variance_factor * s.overlap * correlation);
    Ok(Solution {
        jacobian: jac,
        values: x,
        covariance,
        residuals: r,
        weights: w,
        scales,
        trajectories: trajs,
        iterations,
        variance_factor,
        correlation_factor: correlation,
    })
}

/// The LM step for the normal equations `a`, gradient `g` (damping λ·diag(a), Marquardt's
/// scaling); `None` if the damped matrix is not positive definite.
fn damped_step(a: &DMatrix<f64>, g: &DVector<f64>, lambda: f64) -> Option<DVector<f64>> {
    let mut damped = a.clone();
    for k in 0..a.nrows() {
        damped[(k, k)] += lambda * a[(k, k)].max(1e-12);
    }
    damped.cholesky().map(|chol| chol.solve(&(-g)))
}

/// A step LM took: the new values, their residuals and trajectories, and the step over
/// the free parameters.
struct Accepted {
    values: Vec<f64>,
    residuals: DVector<f64>,
    trajectories: Vec<Trajectory>,
    step: DVector<f64>,
}

/// The first damped step from `x` that lowers the weighted cost (at the weights `w`),
/// λ raised until one does (at most 12 tries), lowered after; `None` if none does.
#[allow(clippy::too_many_arguments)]
fn lm_step(
    problem: &Problem,
    x: &[f64],
    free: &[usize],
    a: &DMatrix<f64>,
    g: &DVector<f64>,
    r: &DVector<f64>,
    w: &DVector<f64>,
    lambda: &mut f64,
) -> Option<Accepted> {
    let cost = weighted_cost(r, w);
    for _ in 0..12 {
        let Some(mut step) = damped_step(a, g, *lambda) else {
            *lambda *= 10.0;
            continue;
        };
        let units = free
            .iter()
            .enumerate()
            .map(|(k, &j)| step[k].abs() / problem.layout.params[j].unit(x[j]))
            .fold(0.0, f64::max);
        if units > MAX_STEP_UNITS {
            step *= MAX_STEP_UNITS / units;
        }
        let mut trial = x.to_vec();
        for (k, &j) in free.iter().enumerate() {
            trial[j] += step[k];
        }
        match problem.evaluate(&trial) {
            Some((rt, tt)) if weighted_cost(&rt, w) < cost => {
                *lambda = (*lambda / 3.0).max(1e-9);
                return Some(Accepted {
                    values: trial,
                    residuals: rt,
                    trajectories: tt,
                    step,
                });
            }
            _ => *lambda *= 4.0,
        }
    }
    None
}

/// How far `jac` is from predicting the change `r1 − r0` of the residuals over `step`:
/// ‖√w (r1 − r0 − J·step)‖ / ‖√w J·step‖ (infinite if it predicts no change).
fn linear_error(
    jac: &DMatrix<f64>,
    step: &DVector<f64>,
    r0: &DVector<f64>,
    r1: &DVector<f64>,
    w: &DVector<f64>,
) -> f64 {
    let predicted = jac * step;
    let (mut miss, mut norm) = (0.0, 0.0);
    for i in 0..predicted.len() {
        let e = r1[i] - r0[i] - predicted[i];
        miss += w[i] * e * e;
        norm += w[i] * predicted[i] * predicted[i];
    }
    if norm > 0.0 {
        (miss / norm).sqrt()
    } else {
        f64::INFINITY
    }
}

/// Each parameter's σ scale from the normal matrix `a`, √(a⁻¹)_kk; `None` if `a` is singular.
fn step_sigmas(a: &DMatrix<f64>) -> Option<Vec<f64>> {
    let inv = a.clone().try_inverse()?;
    Some(
        (0..a.nrows())
            .map(|k| inv[(k, k)].abs().sqrt().max(1e-300))
            .collect(),
    )
}

/// The largest |step_k| / σ_k; infinite without σ (a singular normal matrix never
/// converges by the step's size).
fn in_sigmas(step: &DVector<f64>, sigmas: &Option<Vec<f64>>) -> f64 {
    match sigmas {
        Some(sig) => step
            .iter()
            .zip(sig)
            .map(|(d, s)| d.abs() / s)
            .fold(0.0, f64::max),
        None => f64::INFINITY,
    }
}

/// (1 + ρ₁)/(1 − ρ₁) for the lag-one correlation ρ₁ of consecutive windows' scaled
/// residuals (same run, same component), when positive: the variance of a mean of AR(1)
/// terms grows by that factor, and the odometry's errors (the ground's slip, correlated
/// over metres) make neighbouring windows' residuals alike. At most 4.
fn serial_correlation_factor(problem: &Problem, r: &DVector<f64>, scales: &Scales) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (k, w) in problem.windows.iter().enumerate() {
        for g in 0..GROUPS {
            let z = r[GROUPS * k + g] / scales[w.level][g];
            den += z * z;
            if let Some(prev) = k.checked_sub(1).and_then(|p| problem.windows.get(p)) {
                if prev.run == w.run && prev.level == w.level && prev.b == w.a {
                    num += z * r[GROUPS * (k - 1) + g] / scales[w.level][g];
                }
            }
        }
    }
    let rho = if den > 0.0 {
        (num / den).clamp(0.0, 0.6)
    } else {
        0.0
    };
    (1.0 + rho) / (1.0 - rho)
}

fn weighted_rows(j: &DMatrix<f64>, w: &DVector<f64>) -> DMatrix<f64> {
    let mut out = j.clone();
    for (i, mut row) in out.row_iter_mut().enumerate() {
        row *= w[i];
    }
    out
}

fn weighted_cost(r: &DVector<f64>, w: &DVector<f64>) -> f64 {
    r.iter().zip(w.iter()).map(|(x, w)| w * x * x).sum()
}

/// (A)⁻¹ when A is well conditioned, else its pseudo-inverse (σ = ∞ would be honest,
/// but the observability test refuses such parameters before a result reports them).
pub(crate) fn pseudo_inverse(a: &DMatrix<f64>) -> DMatrix<f64> {
    if let Some(c) = a.clone().cholesky() {
        return c.inverse();
    }
    a.clone()
        .pseudo_inverse(1e-12 * a.amax().max(1e-300))
        .unwrap_or_else(|_| DMatrix::from_element(a.nrows(), a.ncols(), f64::INFINITY))
}

/// How independent each column of `j` (rows weighted by √w) is of the others: for the
/// columns scaled to unit norm, 1/√[(NᵀN)⁻¹]_kk, the sine of the angle between column k
/// and the span of the rest (1: orthogonal to them, 0: a combination of them); and the
/// columns' norms.
pub(crate) fn independence(j: &DMatrix<f64>, w: &DVector<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = j.ncols();
    let mut jn = j.clone();
    for (i, mut row) in jn.row_iter_mut().enumerate() {
        row *= w[i].sqrt();
    }
    let norms: Vec<f64> = (0..n).map(|k| jn.column(k).norm()).collect();
    for (k, &norm) in norms.iter().enumerate() {
        if norm > 0.0 {
            let mut c = jn.column_mut(k);
            c /= norm;
        }
    }
    let ntn = jn.transpose() * &jn;
    let mut iota = vec![0.0; n];
    if let Some(inv) = (ntn.clone() + DMatrix::identity(n, n) * 1e-14)
        .cholesky()
        .map(|c| c.inverse())
    {
        for (k, i) in iota.iter_mut().enumerate() {
            *i = if norms[k] > 0.0 {
                (1.0 / inv[(k, k)].max(1.0)).sqrt()
            } else {
                0.0
            };
        }
    }
    (iota, norms)
}
