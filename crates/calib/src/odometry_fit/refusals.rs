//! Whether the runs determine a parameter: the reasons of the structural refusals (no
//! effect, a combination of others, no turns), and how far the fit's uncertainty moves
//! each run's trajectory.

use super::lm::{par_map, Problem, Solution};
use super::params::{Kind, Layout, Model};
use super::replay::{self, Trajectory};
use super::report::RefusedParameter;
use crate::error::Result;

/// The refused parameters of `values` back at their nominal values; a refused wheelbase's
/// change carried over to a free steering gain, whose ratio to it is what small angles
/// determine (the global stage may have moved both).
pub(super) fn hold_refused(
    layout: &Layout,
    values: &mut [f64],
    free: &[usize],
    refused: &[RefusedParameter],
) {
    let find = |kind: Kind| layout.params.iter().position(|p| p.kind == kind);
    for r in refused {
        let Some(j) = layout.params.iter().position(|p| p.name == r.name) else {
            continue;
        };
        if layout.params[j].kind == Kind::Wheelbase {
            if let Some(g) = find(Kind::SteerGain).filter(|g| free.contains(g)) {
                values[g] *= layout.params[j].nominal / values[j];
            }
        }
        values[j] = layout.params[j].nominal;
    }
}

/// The values of fit `s` with `free[k]` held at `held` and the others moved by the
/// Gauss–Newton step of removing it, x_l − C_lk/C_kk·(x_k − held): where the refit
/// after a refusal starts (an ill-determined parameter's drag on the others undone to
/// first order, instead of a whole fit again from the global stage). `fallback` when
/// the covariance says nothing of k.
pub(super) fn conditional_start(
    s: &Solution,
    free: &[usize],
    k: usize,
    held: f64,
    fallback: &[f64],
) -> Vec<f64> {
    let c = &s.covariance;
    let (ckk, dx) = (c[(k, k)], s.values[free[k]] - held);
    if !(ckk.is_finite() && ckk > 0.0) {
        return fallback.to_vec();
    }
    let mut v = s.values.clone();
    for (l, &j) in free.iter().enumerate() {
        let shift = c[(l, k)] / ckk * dx;
        if !shift.is_finite() {
            return fallback.to_vec();
        }
        v[j] -= shift;
    }
    v[free[k]] = held;
    v
}

/// What the nominal odometry says the runs did.
pub(super) struct Motion {
    pub(super) distance_m: f64,
    pub(super) turn_deg: f64,
}

impl Motion {
    pub(super) fn of(trajs: &[Trajectory]) -> Motion {
        let (mut d, mut t) = (0.0, 0.0);
        for tr in trajs {
            if let Some(c) = tr.cum.last() {
                d += c[0];
                t += c[1];
            }
        }
        Motion {
            distance_m: d,
            turn_deg: t.to_degrees(),
        }
    }

    pub(super) fn never_turns(&self) -> bool {
        self.turn_deg < 45.0
    }

    pub(super) fn describe(&self) -> String {
        format!(
            "{:.1}° of heading change in all over {:.0} m",
            self.turn_deg, self.distance_m
        )
    }
}

/// The reason for a turn-dependent parameter when the runs never turn, else `generic`.
pub(super) fn turn_or(kind: Kind, motion: &Motion, generic: String) -> String {
    if kind.needs_turns() && motion.never_turns() {
        format!(
            "the {} is not determined: the runs never turn ({})",
            kind.what(),
            motion.describe()
        )
    } else {
        generic
    }
}

pub(super) fn no_effect_reason(kind: Kind, motion: &Motion, layout: &Layout) -> String {
    let generic = match kind {
        Kind::SteerGain | Kind::SteerOffset | Kind::RearSteerRatio => format!(
            "the {} is not determined: the steering does not enter the odometry of the wheels \
             recorded ({})",
            kind.what(),
            layout
                .signals
                .wheels()
                .map(|(id, _)| id.name())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => format!(
            "the {} is not determined: it has no effect on the runs' relative motions",
            kind.what()
        ),
    };
    turn_or(kind, motion, generic)
}

/// The column most aligned with column `k` (weighted rows).
pub(super) fn most_aligned(
    j: &nalgebra::DMatrix<f64>,
    w: &nalgebra::DVector<f64>,
    k: usize,
) -> Option<usize> {
    let mut jn = j.clone();
    for (i, mut row) in jn.row_iter_mut().enumerate() {
        row *= w[i].sqrt();
    }
    let ck = jn.column(k).normalize();
    (0..jn.ncols()).filter(|&c| c != k).max_by(|&a, &b| {
        let ca = jn.column(a).normalize().dot(&ck).abs();
        let cb = jn.column(b).normalize().dot(&ck).abs();
        ca.total_cmp(&cb)
    })
}

pub(super) fn most_correlated(c: &nalgebra::DMatrix<f64>, k: usize) -> Option<(usize, f64)> {
    (0..c.ncols())
        .filter(|&l| l != k)
        .map(|l| (l, c[(k, l)] / (c[(k, k)] * c[(l, l)]).sqrt()))
        .filter(|(_, r)| r.is_finite())
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

/// How far the fit's uncertainty moves each run's trajectory: the tracked point at the
/// truth's samples, rigidly aligned as ATE aligns it, propagated from the covariance.
pub(super) struct TrajectoryUncertainty {
    /// Per run, √(mean over its samples of the position variance), m.
    pub(super) rms_m: Vec<f64>,
    /// Per run and free parameter, the RMS move of a σ step of that parameter alone, m.
    pub(super) marginal_m: Vec<Vec<f64>>,
}

impl TrajectoryUncertainty {
    /// The first run (in order) whose uncertainty exceeds its nominal ATE, and the free
    /// parameter (index into `free`) that moves it most on its own.
    pub(super) fn worst_run(&self, ate_nominal: &[f64]) -> Option<(usize, usize)> {
        let run = (0..self.rms_m.len()).find(|&i| self.rms_m[i] > ate_nominal[i])?;
        let k = (0..self.marginal_m[run].len())
            .max_by(|&a, &b| self.marginal_m[run][a].total_cmp(&self.marginal_m[run][b]))?;
        Some((run, k))
    }
}

/// The trajectory uncertainty of solution `s`: each free parameter stepped by its σ,
/// the runs replayed, the tracked point's move at every truth sample after the rigid
/// motion that best maps it back (a start pose is never determined), and
/// C = covariance combined over the steps' moves. The steps' replays are shared between
/// the cores; a worker's panic is an error.
pub(super) fn trajectory_uncertainty(
    problem: &Problem,
    s: &Solution,
    free: &[usize],
) -> Result<TrajectoryUncertainty> {
    let runs = problem.runs;
    let n = free.len();
    let base: Vec<Vec<(usize, [f64; 3])>> = match problem.model(&s.values) {
        Ok(model) => (0..runs.len())
            .map(|i| raw_points(problem, &s.trajectories[i], &model, i))
            .collect(),
        Err(_) => vec![Vec::new(); runs.len()],
    };
    let sigmas: Vec<f64> = (0..n)
        .map(|k| s.covariance[(k, k)].max(0.0).sqrt())
        .collect();
    // moves[k][run]: the aligned move of the tracked point per unit σ step, per sample.
    let steps: Vec<usize> = (0..n).collect();
    let moves: Vec<Vec<Vec<[f64; 2]>>> = par_map(&steps, |&k| {
        let j = free[k];
        let mut v = s.values.clone();
        v[j] += sigmas[k];
        match problem.model(&v) {
            Ok(model) if sigmas[k] > 0.0 => {
                let moved;
                let trajs = if problem.layout.params[j].kind.moves_trajectory() {
                    moved = problem.trajectories(&model);
                    &moved
                } else {
                    &s.trajectories
                };
                (0..runs.len())
                    .map(|i| rigid_moves(&base[i], &raw_points(problem, &trajs[i], &model, i)))
                    .collect()
            }
            _ => vec![Vec::new(); runs.len()],
        }
    })?;
    let mut rms_m = vec![0.0; runs.len()];
    let mut marginal_m = vec![vec![0.0; n]; runs.len()];
    for run in 0..runs.len() {
        let count = base[run].len().max(1) as f64;
        let dot = |a: usize, b: usize| -> f64 {
            let (ma, mb) = (&moves[a][run], &moves[b][run]);
            ma.iter()
                .zip(mb)
                .map(|(p, q)| p[0] * q[0] + p[1] * q[1])
                .sum::<f64>()
        };
        let mut var = 0.0;
        for a in 0..n {
            marginal_m[run][a] = (dot(a, a) / count).sqrt();
            for b in 0..n {
                let rho = s.covariance[(a, b)] / (sigmas[a] * sigmas[b]);
                if rho.is_finite() {
                    var += rho * dot(a, b);
                }
            }
        }
        rms_m[run] = (var.max(0.0) / count).sqrt();
    }
    Ok(TrajectoryUncertainty { rms_m, marginal_m })
}

/// The predicted tracked point at each truth sample of run `i` inside the replay.
pub(super) fn raw_points(
    problem: &Problem,
    traj: &Trajectory,
    model: &Model,
    i: usize,
) -> Vec<(usize, [f64; 3])> {
    let run = &problem.runs[i];
    let tau = model.time_offsets.get(i).copied().unwrap_or(0.0);
    run.truth
        .iter()
        .enumerate()
        .filter(|(_, p)| p.x_m.is_finite() && p.y_m.is_finite())
        .filter_map(|(k, p)| {
            replay::at(&problem.blocks[i], traj, p.time_s - tau)
                .map(|(pose, _)| (k, replay::tracked(pose, model.tracker)))
        })
        .collect()
}

/// `moved` − `base` at the samples both have, after the rigid motion that maps `moved`
/// onto `base` best (Horn): the move a start pose cannot absorb. Samples only one has
/// count as no move.
pub(super) fn rigid_moves(
    base: &[(usize, [f64; 3])],
    moved: &[(usize, [f64; 3])],
) -> Vec<[f64; 2]> {
    let mut pairs = Vec::with_capacity(base.len());
    let mut j = 0;
    for &(i, b) in base {
        while j < moved.len() && moved[j].0 < i {
            j += 1;
        }
        match moved.get(j) {
            Some(&(k, m)) if k == i => pairs.push(Some(([m[0], m[1]], [b[0], b[1]]))),
            _ => pairs.push(None),
        }
    }
    let both: Vec<([f64; 2], [f64; 2])> = pairs.iter().flatten().copied().collect();
    if both.is_empty() {
        return vec![[0.0; 2]; base.len()];
    }
    let n = both.len() as f64;
    let (mut cm, mut cb) = ([0.0; 2], [0.0; 2]);
    for (m, b) in &both {
        for a in 0..2 {
            cm[a] += m[a] / n;
            cb[a] += b[a] / n;
        }
    }
    let (mut sc, mut ss) = (0.0, 0.0);
    for (m, b) in &both {
        let (ax, ay) = (m[0] - cm[0], m[1] - cm[1]);
        let (bx, by) = (b[0] - cb[0], b[1] - cb[1]);
        sc += ax * bx + ay * by;
        ss += ax * by - ay * bx;
    }
    let phi = ss.atan2(sc);
    pairs
        .iter()
        .map(|p| match p {
            Some((m, b)) => {
                let r = super::window::rotate(phi, [m[0] - cm[0], m[1] - cm[1]]);
                [r[0] + cb[0] - b[0], r[1] + cb[1] - b[1]]
            }
            None => [0.0; 2],
        })
        .collect()
}
