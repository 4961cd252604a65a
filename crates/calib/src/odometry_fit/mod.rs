//! `odocab calibrate odometry`'s fit: the odometry's parameters from recorded runs whose
//! truth (a tracked point's positions, with or without the heading) was logged on its own
//! clock.
//!
//! The runs are replayed through [`WheelOdometry`](odocab_model::WheelOdometry) (least
//! squares over every wheel recorded, the steering's curvature when one wheel is left)
//! on a vehicle whose radii (or speed scales), tracks, steering gain and offset and k
//! are parameters, and compared with the truth over windows of a few metres: the
//! displacement and heading change between a window's ends in the frame of its start
//! (or, without a heading, the second half's displacement in the frame of the first
//! half's chord), so that an early error does not dominate. The tracked point's offset
//! from R and the truth's clock offset are parameters too, the latter started by a coarse
//! alignment of the truth's speed profile with the odometry's (`clock`: a receiver's
//! clock may be hours from the log's). Robust Levenberg–Marquardt (Huber or Cauchy
//! weights on the residuals' MAD scale) fits them; a parameter the data
//! do not determine (no turns, no sensor, too little motion, or an uncertainty that
//! would move a run's trajectory more than the nominal odometry's error there) is
//! refused with a reason and held at its nominal value. Derivation:
//! `docs/estimation.md`, "Odometry calibration from recorded runs".

mod clock;
mod global;
mod lm;
mod noise;
mod params;
mod refusals;
mod replay;
mod report;
mod settings;
mod time_index;
mod window;
mod windows;

pub use lm::RobustLoss;
pub use report::{
    EndError, HoldOut, LadderStep, OdometryCalibration, ParameterEstimate, RefusedParameter,
    ResidualSample, RunReport, RunTrack,
};
pub use settings::OdometryFitSettings;

use clock::search_time_offsets;
use refusals::{
    conditional_start, hold_refused, most_aligned, most_correlated, no_effect_reason,
    trajectory_uncertainty, turn_or, Motion,
};
use report::report;
use settings::check_settings;

use crate::error::{CalibError, Result};
use lm::{independence, solve, weights, LmSettings, Problem, Solution};
use params::{Kind, Layout, Model, Nominals};
use replay::{align, Blocks, Trajectory};

use odocab_filter::SteerCalibration;
use odocab_model::run::RecordedRun;
use odocab_model::Vehicle;

/// LM iterations of a fit whose σ decides a refusal.
const TRIAL_ITERATIONS: usize = 8;

/// The global stage looks at the first this many seconds of each run.
const GLOBAL_STAGE_S: f64 = 600.0;

/// Fits the odometry of `vehicle` to `runs` (each with its truth).
///
/// Errors when the runs are unusable (no truth, different signals, samples out of
/// order), when they barely move (`too little motion: 0.3 m travelled`), or when no
/// parameter at all is determined.
///
/// ```
/// use odocab_calib::{calibrate_odometry, OdometryFitSettings};
/// use odocab_model::run::{RecordedRun, RunSample, RunSignals, TruthSample, WheelSignal};
/// use odocab_model::Vehicle;
///
/// // The two rear encoders at 100 Hz of a Cycab that rolls 0.5 m and stops.
/// let mut signals = RunSignals::default();
/// signals.wheels[3] = Some(WheelSignal::Counts { counts_per_rev: 4096.0 });
/// signals.wheels[4] = signals.wheels[3];
/// let rolled = |t: f64| (0.5 * t).min(0.5);
/// let samples = (0..200)
///     .map(|k| {
///         let t = f64::from(k) * 0.01;
///         let mut s = RunSample::empty(t);
///         s.wheels[3] = (rolled(t) / 0.2 / std::f64::consts::TAU * 4096.0).floor();
///         s.wheels[4] = s.wheels[3];
///         s
///     })
///     .collect();
/// let truth = (0..20)
///     .map(|k| {
///         let t = f64::from(k) * 0.1;
///         TruthSample { time_s: t, x_m: rolled(t), y_m: 0.0, theta_rad: 0.0 }
///     })
///     .collect();
/// let run = RecordedRun {
///     source: "lab.csv".into(),
///     signals,
///     samples,
///     truth,
///     truth_has_heading: true,
/// };
/// let settings = OdometryFitSettings::default();
/// let refused = calibrate_odometry(&Vehicle::cycab(), &[run], &settings).unwrap_err();
/// assert!(refused.to_string().starts_with("too little motion: 0.5 m travelled"));
/// ```
pub fn calibrate_odometry(
    vehicle: &Vehicle,
    runs: &[RecordedRun],
    settings: &OdometryFitSettings,
) -> Result<OdometryCalibration> {
    check_settings(settings)?;
    let Some(first) = runs.first() else {
        return Err(CalibError::NotEnoughData(
            "no runs to calibrate from".into(),
        ));
    };
    for run in runs {
        if run.signals != first.signals {
            return Err(CalibError::NotEnoughData(format!(
                "{}: its signals differ from {}'s; calibrate runs of one recording setup together",
                run.source, first.source
            )));
        }
        if run.truth.len() < 2 {
            return Err(CalibError::NotEnoughData(format!(
                "{}: no truth to calibrate against ({} sample(s))",
                run.source,
                run.truth.len()
            )));
        }
    }
    if first.signals.wheels().next().is_none() {
        return Err(CalibError::NotEnoughData(format!(
            "{}: no wheel recorded",
            first.source
        )));
    }
    // A run that logs the rear axle's mean says so to the odometry.
    let vehicle = &first.signals.vehicle_as_read(vehicle);
    let heading = runs.iter().all(|r| r.truth_has_heading);
    let mut nominals = Nominals {
        steer: settings.steer,
        tracker: settings.tracker_m,
        tracker_yaw_rad: settings.tracker_yaw_rad,
        heading,
        fit_tracker: settings.fit_tracker,
        fit_time_offset: settings.fit_time_offset,
        time_offsets_s: vec![settings.time_offset_s; runs.len()],
    };
    let first_layout = Layout::new(vehicle, &first.signals, runs.len(), &nominals)?;
    let runs_owned;
    let runs: &[RecordedRun] = if heading || runs.iter().all(|r| !r.truth_has_heading) {
        runs
    } else {
        // Mixed: compare positions only.
        runs_owned = runs
            .iter()
            .map(|r| RecordedRun {
                truth_has_heading: false,
                ..r.clone()
            })
            .collect::<Vec<_>>();
        &runs_owned
    };
    let blocks = runs
        .iter()
        .map(|r| Blocks::new(r, vehicle, settings.block_s))
        .collect::<Result<Vec<_>>>()?;
    // R's nominal trajectories do not depend on the clock offsets.
    let nominal_trajs: Vec<Trajectory> = {
        let model = first_layout.model(&first_layout.nominal(), &nominals, runs.len())?;
        blocks
            .iter()
            .map(|b| {
                let mut t = Trajectory::default();
                replay::replay(&model, b, &mut t);
                t
            })
            .collect()
    };
    let motion = Motion::of(&nominal_trajs);
    // A free clock offset starts where the truth's speed profile meets the odometry's
    // (over every offset at which the two overlap), not at the settings' value.
    // Without the truth's heading, longer windows: the heading seen between two half
    // chords improves with their length over the truth's noise.
    let window_m = if heading {
        settings.window_m
    } else {
        settings.window_positions_m
    };
    if settings.fit_time_offset && motion.distance_m >= window_m {
        for p in &first_layout.params {
            if let Kind::TimeOffset(i) = p.kind {
                if settings.hold.contains(&p.name) {
                    continue;
                }
                let found = clock::align_clock(
                    &runs[i],
                    &blocks[i],
                    &nominal_trajs[i],
                    settings.max_truth_gap_s,
                    2.0 * window_m,
                )?;
                nominals.time_offsets_s[i] = found.offset_s;
            }
        }
    }
    let layout = Layout::new(vehicle, &first.signals, runs.len(), &nominals)?;
    let nominal_values = layout.nominal();
    let nominal_model = layout.model(&nominal_values, &nominals, runs.len())?;
    let mut problem = Problem {
        layout: &layout,
        nominals: &nominals,
        runs,
        blocks,
        windows: Vec::new(),
        heading,
    };
    let spacings: Vec<f64> = runs
        .iter()
        .enumerate()
        .flat_map(|(i, run)| {
            windows::spacings(
                run,
                &problem.blocks[i],
                &nominal_trajs[i],
                nominal_model.time_offsets[i],
            )
        })
        .collect();
    let longest_base_m = window_m;
    let window_m = windows::shortest(&spacings, window_m);
    let mut per_run_windows = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let w = windows::ladder(
            i,
            run,
            &problem.blocks[i],
            &nominal_trajs[i],
            nominal_model.time_offsets[i],
            window_m,
        );
        per_run_windows.push(w.len());
        problem.windows.extend(w);
    }
    if motion.distance_m < longest_base_m || problem.windows.len() < 2 {
        return Err(CalibError::NotEnoughData(format!(
            "too little motion: {:.1} m travelled, {} window(s) of {} m between truth samples \
             (at least 2 needed)",
            motion.distance_m,
            problem.windows.len(),
            longest_base_m
        )));
    }

    let mut refused: Vec<RefusedParameter> = Vec::new();
    let mut free: Vec<usize> = Vec::new();
    for (j, p) in layout.params.iter().enumerate() {
        if settings.hold.contains(&p.name) {
            refused.push(RefusedParameter {
                name: p.name.clone(),
                reason: format!(
                    "the {} is held at its nominal value by the settings",
                    p.kind.what()
                ),
                nominal: p.nominal,
            });
        } else {
            free.push(j);
        }
    }
    let lm_settings = LmSettings {
        loss: settings.loss,
        max_iterations: settings.max_iterations,
        scale_floor: 1e-6,
        overlap: window::levels(&problem.windows).max(1) as f64,
    };
    // Structural test at the nominal values: no effect, or a combination of others.
    let Some((r0, t0)) = problem.evaluate(&nominal_values) else {
        return Err(CalibError::NotEnoughData(
            "the nominal parameters make no valid vehicle".into(),
        ));
    };
    let scales0 = problem.scales(&r0, lm_settings.scale_floor);
    // The clock offsets: a coarse search first, as the residuals' robust weights
    // would let LM settle where a wrong offset's transitions count as outliers.
    let mut start = nominal_values.clone();
    search_time_offsets(&problem, &mut start, &free, &t0, &scales0)?;
    let nominal_values = start.clone();
    let ate_nominal: Vec<f64> = match problem.model(&nominal_values) {
        Ok(model) => (0..runs.len())
            .map(|i| align(&runs[i], &problem.blocks[i], &t0[i], &model, i).ate_m)
            .collect(),
        Err(_) => vec![f64::INFINITY; runs.len()],
    };
    // The nominal values may be far off: the global stage sets the start.
    // (On the first ten minutes of each run: it only has to find the basin.)
    global::start(
        &problem.head(GLOBAL_STAGE_S),
        &mut start,
        &free,
        lm_settings.scale_floor,
    )?;
    let (rs, ts) = match problem.evaluate(&start) {
        Some(e) => e,
        None => {
            start = nominal_values.clone();
            (r0.clone(), t0.clone())
        }
    };
    let ws = weights(
        &rs,
        &problem.windows,
        &problem.scales(&rs, lm_settings.scale_floor),
        settings.loss,
    );
    // Structural test at the start: no effect, or a combination of others. One
    // Jacobian: a refused parameter's column is dropped, the others do not change.
    let mut jac = problem.jacobian(&start, &free, &rs, &ts)?;
    loop {
        if free.is_empty() {
            break;
        }
        let (iota, norms) = independence(&jac, &ws);
        let effects: Vec<f64> = free
            .iter()
            .zip(&norms)
            .map(|(&j, n)| n * layout.params[j].unit(start[j]))
            .collect();
        let max_effect = effects.iter().copied().fold(0.0, f64::max);
        if let Some(k) =
            (0..free.len()).find(|&k| effects[k] <= 1e-6 * max_effect || effects[k] < 1e-3)
        {
            let p = &layout.params[free[k]];
            refused.push(RefusedParameter {
                name: p.name.clone(),
                reason: no_effect_reason(p.kind, &motion, &layout),
                nominal: p.nominal,
            });
            free.remove(k);
            jac = jac.remove_column(k);
            continue;
        }
        let worst = (0..free.len())
            .filter(|&k| iota[k] < settings.min_independence)
            .max_by_key(|&k| layout.params[free[k]].kind.refusal_priority());
        match worst {
            Some(k) => {
                let p = &layout.params[free[k]];
                let partner = most_aligned(&jac, &ws, k)
                    .map(|c| layout.params[free[c]].name.clone())
                    .unwrap_or_default();
                refused.push(RefusedParameter {
                    name: p.name.clone(),
                    reason: turn_or(
                        p.kind,
                        &motion,
                        format!(
                            "the {} is not determined: the runs move it only together with {partner} \
                             (independence {:.1e})",
                            p.kind.what(),
                            iota[k]
                        ),
                    ),
                    nominal: p.nominal,
                });
                free.remove(k);
                jac = jac.remove_column(k);
            }
            None => break,
        }
    }
    hold_refused(&layout, &mut start, &free, &refused);
    // Fit, refuse the least determined, fit again from the last fit's values with the
    // refused one's drag on the others undone (`conditional_start`; from the global
    // stage's values when the covariance says nothing of it).
    let global_start = start.clone();
    let mut researched = false;
    // The refusal passes judge σ, which a few iterations already give: they stop at
    // `TRIAL_ITERATIONS`; the fit that refuses nothing is then carried on to
    // convergence from where it stopped (and judged again).
    let trial = LmSettings {
        max_iterations: lm_settings.max_iterations.min(TRIAL_ITERATIONS),
        ..lm_settings
    };
    let mut polished = false;
    // The Jacobian at `start` when the last fit stopped there (the polish carries on).
    let mut known_jacobian = None;
    let solution: Solution = loop {
        if free.is_empty() {
            let why = refused
                .first()
                .map(|r| r.reason.clone())
                .unwrap_or_else(|| "no parameter".into());

            return Err(CalibError::NotEnoughData(format!(
                "nothing can be determined from the runs: {why}"
            )));
        }
        let s = solve(
            &problem,
            &start,
            &free,
            if polished { &lm_settings } else { &trial },
            known_jacobian.take(),
        )?;
        let ratios: Vec<f64> = free
            .iter()
            .enumerate()
            .map(|(k, &j)| s.covariance[(k, k)].sqrt() / layout.params[j].unit(s.values[j]))
            // σ = 0 is a column the pseudo-inverse dropped (no effect at the solution).
            .map(|x| {
                if x.is_finite() && x > 0.0 {
                    x
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let by_sigma = (0..free.len())
            .filter(|&k| ratios[k] > settings.determined_fraction)
            .max_by_key(|&k| layout.params[free[k]].kind.refusal_priority());
        let worst = match by_sigma {
            Some(k) => Some((k, None)),
            None => {
                let u = trajectory_uncertainty(&problem, &s, &free)?;
                u.worst_run(&ate_nominal)
                    .map(|(run, k)| (k, Some((run, u.rms_m[run]))))
            }
        };
        match worst {
            Some((k, Some((run, effect)))) => {
                let p = &layout.params[free[k]];
                let sigma = s.covariance[(k, k)].max(0.0).sqrt();
                refused.push(RefusedParameter {
                    name: p.name.clone(),
                    reason: format!(
                        "the {} is not determined well enough to help: with its σ {sigma:.3e} \
                         the fit's uncertainty moves {}'s trajectory by {effect:.3} m RMS (after \
                         the rigid alignment), more than the nominal odometry's ATE {:.3} m there",
                        p.kind.what(),
                        problem.runs[run].source,
                        ate_nominal[run]
                    ),
                    nominal: p.nominal,
                });
                start = conditional_start(&s, &free, k, p.nominal, &global_start);
                free.remove(k);
                hold_refused(&layout, &mut start, &free, &refused);
            }
            Some((k, None)) => {
                let p = &layout.params[free[k]];
                let sigma = s.covariance[(k, k)].max(0.0).sqrt();
                let partner = most_correlated(&s.covariance, k)
                    .map(|(c, rho)| (layout.params[free[c]].name.clone(), rho));
                let generic = match &partner {
                    Some((name, rho)) => format!(
                        "the {} is not determined: σ {sigma:.3e} exceeds {} of its resolution \
                         {:.3e} (correlation {rho:+.3} with {name})",
                        p.kind.what(),
                        settings.determined_fraction,
                        p.unit(s.values[free[k]])
                    ),
                    None => format!(
                        "the {} is not determined: σ {sigma:.3e} exceeds {} of its resolution {:.3e}",
                        p.kind.what(),
                        settings.determined_fraction,
                        p.unit(s.values[free[k]])
                    ),
                };
                refused.push(RefusedParameter {
                    name: p.name.clone(),
                    reason: turn_or(p.kind, &motion, generic),
                    nominal: p.nominal,
                });
                start = conditional_start(&s, &free, k, p.nominal, &global_start);
                free.remove(k);
                hold_refused(&layout, &mut start, &free, &refused);
            }
            None if !polished && s.iterations >= trial.max_iterations => {
                polished = true;
                start = s.values;
                known_jacobian = Some(s.jacobian);
            }
            None => {
                // The clock offsets again, around the fitted values: a first search at
                // the nominal parameters may have picked a wrong basin.
                let mut again = s.values.clone();
                search_time_offsets(&problem, &mut again, &free, &s.trajectories, &s.scales)?;
                let moved = free.iter().enumerate().any(|(k, &j)| {
                    (again[j] - s.values[j]).abs() > 3.0 * s.covariance[(k, k)].max(0.0).sqrt()
                });
                if moved && !researched {
                    researched = true;
                    start = again;
                    continue;
                }
                break s;
            }
        }
    };
    report(
        &problem,
        &layout,
        &nominals,
        settings,
        &free,
        refused,
        solution,
        &nominal_model,
        &nominal_trajs,
        &r0,
        per_run_windows,
        heading,
        window_m,
    )
}

/// R's return position over `run` in the frame of its start (x along the start
/// heading), by the odometry of `vehicle` with `steer`, and by the truth (taken at R,
/// its first sample's heading the start frame's): `(odometry, truth)`, m.
pub(crate) fn return_positions(
    vehicle: &Vehicle,
    steer: SteerCalibration,
    run: &RecordedRun,
) -> Result<([f64; 2], [f64; 2])> {
    let (Some(first), Some(last)) = (run.truth.first(), run.truth.last()) else {
        return Err(CalibError::NotEnoughData(format!(
            "{}: no truth",
            run.source
        )));
    };
    if !first.theta_rad.is_finite() {
        return Err(CalibError::NotEnoughData(format!(
            "{}: the truth's first sample has no heading (UMBmark needs the start pose)",
            run.source
        )));
    }
    let blocks = Blocks::new(run, vehicle, 0.02)?;
    let model = Model {
        vehicle: vehicle.clone(),
        steer,
        tracker: [0.0; 3],
        time_offsets: vec![0.0],
    };
    let mut traj = Trajectory::default();
    replay::replay(&model, &blocks, &mut traj);
    let end = traj.pose.last().copied().unwrap_or([0.0; 3]);
    let truth = window::rotate(
        -first.theta_rad,
        [last.x_m - first.x_m, last.y_m - first.y_m],
    );
    Ok(([end[0], end[1]], truth))
}
