//! The global stage before LM: the parameters a nominal value may have far off, set from
//! the data so that LM starts in the right basin.
//!
//! - The common radius (speed) scale in closed form: the median over the shortest
//!   windows of the truth's displacement over the odometry's.
//! - The steering gain on a grid of its ratio to the nominal, both signs, 0.2 to 5 on a
//!   log scale, then refined by golden section; with the wheelbase free, the wheelbase
//!   over ±25 % on a grid with the gain scaled along (gain/wheelbase is what small angles
//!   see, the tan's curvature and the wheel's cos φ the rest), the gain refined again.
//!   The cost is the Cauchy loss Σ ln(1 + (r/σ)²) of every window at the scales the
//!   residuals have at the start, held fixed so that candidates compare.
//! - The tracked pose's yaw relative to the body in closed form, when the truth has a
//!   heading: the median angle between the truth's and the odometry's displacements over
//!   the windows that barely turn (where the tracked point's offset does not matter).

use super::lm::{par_map, Problem, Scales, GROUPS};
use super::params::Kind;
use super::replay::Trajectory;
use super::window::rotate;
use crate::error::Result;
use nalgebra::DVector;

/// Ratios of the steering gain to its start value tried, per sign: 0.15 to 6.7 by 10 %
/// (the 0.2 to 5 a nominal value may be off by, and a margin).
const GAIN_STEPS: usize = 41;

/// Runs the global stage on `values` (the free parameters are `free`), the grids'
/// candidates shared between the cores; a worker's panic is an error.
pub(crate) fn start(
    problem: &Problem,
    values: &mut [f64],
    free: &[usize],
    floor: f64,
) -> Result<()> {
    let slot = |kind: Kind| {
        free.iter()
            .copied()
            .find(|&j| problem.layout.params[j].kind == kind)
    };
    if let Some(j) = slot(Kind::RadiusScale) {
        scale_from_distances(problem, values, j);
    }
    if let Some(j) = slot(Kind::SteerGain) {
        let Some((r, _)) = problem.evaluate(values) else {
            return Ok(());
        };
        let scales = problem.scales(&r, floor);
        let pose_free: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&k| {
                matches!(
                    problem.layout.params[k].kind,
                    Kind::TrackerDx | Kind::TrackerDy | Kind::TrackerYaw
                )
            })
            .collect();
        // Each candidate's cost with the tracked pose's offsets at their best for it.
        let cost = |v: &[f64]| {
            let mut v = v.to_vec();
            match tracked_pose(problem, &mut v, &pose_free, &scales) {
                Some(trajs) => cauchy_cost(problem, &v, &scales, &trajs),
                None => f64::INFINITY,
            }
        };
        let g0 = values[j];
        let (low, high) = (0.15f64.ln(), (1.0f64 / 0.15).ln());
        let step = (high - low) / (GAIN_STEPS - 1) as f64;
        let gains: Vec<f64> = [1.0, -1.0]
            .iter()
            .flat_map(|sign| {
                (0..GAIN_STEPS).map(move |k| sign * g0 * (low + step * k as f64).exp())
            })
            .collect();
        let costs = par_map(&gains, |&g| {
            let mut v = values.to_vec();
            v[j] = g;
            cost(&v)
        })?;
        values[j] = first_lowest(cost(values), g0, gains.into_iter().zip(costs));
        refine_gain(values, j, step, &cost);
        tracked_pose(problem, values, &pose_free, &scales);
        if let Some(l) = slot(Kind::Wheelbase) {
            let (l0, g) = (values[l], values[j]);
            let candidates: Vec<(f64, f64)> = (-6i32..=6)
                .map(|k| l0 * (1.0 + 0.05 * f64::from(k)))
                .map(|wheelbase| (wheelbase, g * wheelbase / l0))
                .collect();
            let costs = par_map(&candidates, |&(wheelbase, gain)| {
                let mut v = values.to_vec();
                v[l] = wheelbase;
                v[j] = gain;
                cost(&v)
            })?;
            (values[l], values[j]) =
                first_lowest(cost(values), (l0, g), candidates.into_iter().zip(costs));
            refine_gain(values, j, step / 4.0, &cost);
            tracked_pose(problem, values, &pose_free, &scales);
        }
        if let Some(s) = slot(Kind::RadiusScale) {
            scale_from_distances(problem, values, s);
        }
    }
    if problem.heading {
        if let Some(j) = slot(Kind::TrackerYaw) {
            yaw_from_straight_windows(problem, values, j);
        }
    }
    Ok(())
}

/// The candidate of lowest cost, the earliest among equals, unless none is below
/// `current`'s cost (then `current`): what a sequential scan keeping the first strict
/// improvement finds.
fn first_lowest<T>(current_cost: f64, current: T, candidates: impl Iterator<Item = (T, f64)>) -> T {
    let mut best = (current_cost, current);
    for (x, c) in candidates {
        if c < best.0 {
            best = (c, x);
        }
    }
    best.1
}

/// Golden-section search of the gain's log over ± `span` around its value.
fn refine_gain(values: &mut [f64], j: usize, span: f64, cost: &dyn Fn(&[f64]) -> f64) {
    let g = values[j];
    let at = |u: f64| {
        let mut v = values.to_vec();
        v[j] = g * u.exp();
        cost(&v)
    };
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (-span, span);
    let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
    let (mut fc, mut fd) = (at(c), at(d));
    for _ in 0..12 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = at(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = at(d);
        }
    }
    let u = (a + b) / 2.0;
    if at(u) < at(0.0) {
        values[j] = g * u.exp();
    }
}

/// The tracked pose's offsets (`pose`: dx, dy, yaw, which leave R's trajectory alone)
/// by three Gauss–Newton steps of the Cauchy-weighted residuals on one replay: linear in
/// dx and dy, nearly so in the yaw. The replay, or `None` if `values` make no vehicle.
fn tracked_pose(
    problem: &Problem,
    values: &mut [f64],
    pose: &[usize],
    scales: &Scales,
) -> Option<Vec<Trajectory>> {
    let model = problem.model(values).ok()?;
    let trajs = problem.trajectories(&model);
    if pose.is_empty() {
        return Some(trajs);
    }
    // The tracked pose leaves R's replay alone: one look-up of it serves every step.
    let mut lookups = problem.lookups(&model, &trajs);
    let mut residuals = |v: &[f64]| {
        problem
            .model(v)
            .ok()
            .map(|m| problem.residuals_with(&m, &mut lookups))
    };
    let cauchy = super::lm::RobustLoss::Cauchy { c: 2.385 };
    for _ in 0..3 {
        let Some(r) = residuals(values) else {
            break;
        };
        let n = pose.len();
        let mut jac = nalgebra::DMatrix::zeros(r.len(), n);
        for (c, &k) in pose.iter().enumerate() {
            let h = 1e-4 * problem.layout.params[k].range;
            let mut v = values.to_vec();
            v[k] += h;
            let Some(rk) = residuals(&v) else {
                return Some(trajs);
            };
            jac.set_column(c, &((rk - &r) / h));
        }
        let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut g = nalgebra::DVector::<f64>::zeros(n);
        for i in 0..r.len() {
            let s = scales[problem.windows[i / GROUPS].level][i % GROUPS];
            let w = cauchy.weight(r[i] / s) / (s * s);
            for p in 0..n {
                g[p] += w * jac[(i, p)] * r[i];
                for q in 0..n {
                    a[(p, q)] += w * jac[(i, p)] * jac[(i, q)];
                }
            }
        }
        let Some(step) = a.cholesky().map(|c| c.solve(&(-g))) else {
            break;
        };
        for (c, &k) in pose.iter().enumerate() {
            values[k] += step[c];
        }
    }
    Some(trajs)
}

/// Σ ln(1 + (r/σ)²) over every residual at `values` on the replay `trajs`, σ per ladder
/// step and component.
fn cauchy_cost(problem: &Problem, values: &[f64], scales: &Scales, trajs: &[Trajectory]) -> f64 {
    let Ok(model) = problem.model(values) else {
        return f64::INFINITY;
    };
    let r = problem.residuals(&model, trajs);
    r.iter()
        .enumerate()
        .map(|(i, x)| {
            let s = scales[problem.windows[i / GROUPS].level][i % GROUPS];
            (x / s).powi(2).ln_1p()
        })
        .sum()
}

/// The truth's and the prediction's displacement (or, without a heading, first-half
/// chord) over each shortest window, each in its own start frame, from the residuals.
fn displacements(problem: &Problem, r: &DVector<f64>) -> Vec<([f64; 2], [f64; 2], f64)> {
    let mut out = Vec::new();
    for (k, w) in problem.windows.iter().enumerate() {
        if w.level != 0 {
            continue;
        }
        let truth = &problem.runs[w.run].truth;
        let (ta, tb, tm) = (&truth[w.a], &truth[w.b], &truth[w.m]);
        let row = GROUPS * k;
        if problem.heading {
            let d = rotate(-ta.theta_rad, [tb.x_m - ta.x_m, tb.y_m - ta.y_m]);
            let turn = odocab_model::wrap_angle(tb.theta_rad - ta.theta_rad);
            out.push((d, [d[0] + r[row], d[1] + r[row + 1]], turn));
        } else {
            let c = (tm.x_m - ta.x_m).hypot(tm.y_m - ta.y_m);
            out.push(([c, 0.0], [c + r[row], 0.0], f64::NAN));
        }
    }
    out
}

/// The common scale s so that (1 + s) is the median truth/odometry distance ratio times
/// its value.
fn scale_from_distances(problem: &Problem, values: &mut [f64], j: usize) {
    let Some((r, _)) = problem.evaluate(values) else {
        return;
    };
    let mut ratios: Vec<f64> = displacements(problem, &r)
        .into_iter()
        .map(|(t, p, _)| (t[0].hypot(t[1]), p[0].hypot(p[1])))
        .filter(|&(t, p)| t > 0.0 && p > 0.0)
        .map(|(t, p)| t / p)
        .collect();
    if ratios.len() < 3 {
        return;
    }
    let ratio = super::lm::median(&mut ratios);
    if (0.5..2.0).contains(&ratio) {
        values[j] = (1.0 + values[j]) * ratio - 1.0;
    }
}

/// The tracked pose's yaw: its value plus the median angle from the truth's to the
/// odometry's displacement over the shortest windows turning less than 0.1 rad.
fn yaw_from_straight_windows(problem: &Problem, values: &mut [f64], j: usize) {
    let Some((r, _)) = problem.evaluate(values) else {
        return;
    };
    let mut angles: Vec<f64> = displacements(problem, &r)
        .into_iter()
        .filter(|(t, p, turn)| turn.abs() < 0.1 && t[0].hypot(t[1]) > 0.0 && p[0].hypot(p[1]) > 0.0)
        .map(|(t, p, _)| odocab_model::wrap_angle(p[1].atan2(p[0]) - t[1].atan2(t[0])))
        .collect();
    if angles.len() >= 3 {
        values[j] += super::lm::median(&mut angles);
    }
}
