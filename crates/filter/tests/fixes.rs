//! Position fixes in `ekf` and `ekf-smoother` on the model's own frames (tests/common):
//! the lever arm, the gate against jumps, re-acquisition when the filter is the one
//! that is wrong.

mod common;

use common::{drive, lap, seg, Drive};
use odocab_filter::{
    Calibration, Ekf, EkfDiagnostics, EkfSettings, EkfSmoother, Estimator, FixPrior, StartPrior,
};
use odocab_model::{Pose2, PositionFix, Vehicle};

/// Standard normal draws from a fixed seed (xorshift and Box–Muller): the fixes' noise.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Gives the drive a fix every second (500 frames) of the point `lever` from R, with
/// `sigma` of noise per coordinate, shifted by `offset(second)`; none where `offset`
/// says `None`.
fn with_fixes(
    d: &mut Drive,
    lever: [f64; 2],
    sigma: f64,
    offset: impl Fn(usize) -> Option<[f64; 2]>,
) {
    let point = FixPrior {
        sigma_m: sigma,
        lever_arm_m: lever,
    };
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    for (k, (frame, truth)) in d.frames.iter_mut().zip(&d.truth).enumerate() {
        if k % 500 != 0 || k == 0 {
            continue;
        }
        let (nx, ny) = (sigma * noise.normal(), sigma * noise.normal());
        let Some([ox, oy]) = offset(k / 500) else {
            continue;
        };
        let [px, py] = point.point(*truth);
        frame.fix = Some(PositionFix {
            x_m: px + nx + ox,
            y_m: py + ny + oy,
            sigma_m: None,
        });
    }
}

/// `ekf` on the kinematic frames (massless: no side slip to model), told `fix`.
fn ekf(vehicle: &Vehicle, fix: FixPrior, start: Pose2, start_prior: StartPrior) -> Ekf {
    let calibration = Calibration {
        fix,
        start: start_prior,
        ..Calibration::nominal(vehicle)
    };
    let settings = EkfSettings {
        mass_kg: 0.0,
        ..EkfSettings::default()
    };
    Ekf::with_settings(&calibration, start, settings).expect("valid")
}

/// Runs `e` over the drive; the RMS position error over the frames from `from_s` on.
fn rms_error(e: &mut dyn Estimator, d: &Drive, from_s: f64) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for ((f, c), truth) in d.frames.iter().zip(&d.commands).zip(&d.truth) {
        e.update(f, c).expect("a good frame");
        if f.time.as_secs_f64() >= from_s {
            let p = e.estimate().pose;
            sum += (p.x - truth.x).powi(2) + (p.y - truth.y).powi(2);
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

/// A filter started 4 m off, its fixes of an antenna 1.5 m ahead and 0.5 m left of R:
/// told the lever arm, it finds R; told the antenna is above R, it stays off by about
/// the lever arm's length as the heading turns it.
#[test]
fn the_lever_arm_puts_the_fix_on_its_point_of_the_body() {
    let vehicle = Vehicle::cycab();
    let mut d = drive(&vehicle, &lap(4.0), 0.0, None);
    let lever = [1.5, 0.5];
    with_fixes(&mut d, lever, 0.5, |_| Some([0.0, 0.0]));
    let wrong_start = Pose2::new(3.0, -2.5, 0.0);
    let loose = StartPrior {
        position_sigma_m: 5.0,
        ..StartPrior::default()
    };
    let told = |lever_arm_m| FixPrior {
        sigma_m: 0.5,
        lever_arm_m,
    };
    let mut right = ekf(&vehicle, told(lever), wrong_start, loose);
    let mut above = ekf(&vehicle, told([0.0, 0.0]), wrong_start, loose);
    let (e_right, e_above) = (
        rms_error(&mut right, &d, 60.0),
        rms_error(&mut above, &d, 60.0),
    );
    eprintln!("RMS error told the lever arm {e_right:.3} m, told none {e_above:.3} m");
    assert!(e_right < 0.2, "told the lever arm: {e_right} m");
    assert!(e_above > 0.6, "told the antenna is above R: {e_above} m");
    let diagnostics = right.diagnostics();
    assert_eq!(diagnostics.fix_gated, 0, "{diagnostics:?}");
    assert!(diagnostics.fix_accepted > 200, "{diagnostics:?}");
}

/// Standing still, 60 fixes at a second each.
fn standing(offset: impl Fn(usize) -> Option<[f64; 2]>) -> (EkfDiagnostics, Pose2) {
    let vehicle = Vehicle::cycab();
    let mut d = drive(&vehicle, &[seg(61.0, 0.0, 0.0)], 0.0, None);
    with_fixes(&mut d, [0.0, 0.0], 0.5, offset);
    let mut e = ekf(
        &vehicle,
        FixPrior {
            sigma_m: 0.5,
            ..FixPrior::default()
        },
        Pose2::default(),
        StartPrior::default(),
    );
    rms_error(&mut e, &d, 0.0);
    (e.diagnostics(), e.estimate().pose)
}

/// After 10 s the fixes all say the vehicle is 27 m away (it was carried, or its start
/// was wrong): the first refusals agree with each other, so after five of them the
/// filter takes itself for wrong, widens its position and follows the fixes.
#[test]
fn refused_fixes_that_agree_with_each_other_re_acquire() {
    let (d, pose) = standing(|s| Some(if s <= 10 { [0.0, 0.0] } else { [25.0, 10.0] }));
    assert_eq!(d.fix_reacquired, 1, "{d:?}");
    assert_eq!(d.fix_gated, 5, "{d:?}");
    // Fixes at 1..=61 s: ten good ones, then 51 away, the fifth of which re-acquires.
    assert_eq!(d.fix_accepted, 10 + 51 - 5, "{d:?}");
    assert!(
        (pose.x - 25.0).abs() < 0.3 && (pose.y - 10.0).abs() < 0.3,
        "{pose:?}"
    );
}

/// Jumps of 10 to 30 m every other second, each in another direction: every one is
/// refused, none agrees with the one before, and the filter stays where it is.
#[test]
fn jumps_are_refused_and_never_re_acquire() {
    let jumps = [
        [25.0, 0.0],
        [-14.0, 14.0],
        [0.0, -30.0],
        [10.0, 1.0],
        [-8.0, -9.0],
    ];
    let (d, pose) = standing(|s| {
        Some(if s % 2 == 0 {
            jumps[s / 2 % 5]
        } else {
            [0.0, 0.0]
        })
    });
    assert_eq!(d.fix_reacquired, 0, "{d:?}");
    assert_eq!(d.fix_gated, 30, "{d:?}");
    assert_eq!(d.fix_accepted, 31, "{d:?}");
    assert!(pose.x.hypot(pose.y) < 0.3, "{pose:?}");
    // Five jumps in a row, all different: refused, still no re-acquisition.
    let (d, pose) = standing(|s| Some(if s > 40 { jumps[s % 5] } else { [0.0, 0.0] }));
    assert_eq!((d.fix_reacquired, d.fix_gated), (0, 21), "{d:?}");
    assert!(pose.x.hypot(pose.y) < 0.3, "{pose:?}");
}

/// No fix for a minute in the middle of a drive: nothing is updated, nothing refused;
/// the first fixes after it are taken on the covariance grown meanwhile.
#[test]
fn a_dropout_is_skipped_and_the_fixes_after_it_are_taken() {
    let vehicle = Vehicle::cycab();
    let mut d = drive(&vehicle, &lap(4.0), 0.0, None);
    with_fixes(&mut d, [1.0, 0.0], 2.0, |s| {
        (!(60..120).contains(&s)).then_some([0.0, 0.0])
    });
    let told = FixPrior {
        sigma_m: 2.0,
        lever_arm_m: [1.0, 0.0],
    };
    let fixes = d.frames.iter().filter(|f| f.fix.is_some()).count() as u64;
    let mut smoother = EkfSmoother::with_lag(
        ekf(&vehicle, told, Pose2::default(), StartPrior::default()),
        10.0,
    )
    .expect("valid");
    for (f, c) in d.frames.iter().zip(&d.commands) {
        smoother.update(f, c).expect("a good frame");
    }
    let diagnostics = smoother.filter().diagnostics();
    assert_eq!(diagnostics.fix_accepted, fixes, "{diagnostics:?}");
    assert_eq!(diagnostics.fix_gated, 0, "{diagnostics:?}");
}

/// A fix on the run's very first frame (no time step yet) is taken, not dropped: from
/// a start 3 m off with a 10 m prior, one fix of 0.5 m at the true point moves the
/// estimate to within 0.5·σ-weighted reach of it at once: x = 3·0.5²/(10² + 0.5²).
#[test]
fn a_fix_on_the_first_frame_is_taken() {
    let vehicle = Vehicle::cycab();
    let mut d = drive(&vehicle, &[seg(1.0, 0.0, 0.0)], 0.0, None);
    d.frames[0].fix = Some(PositionFix {
        x_m: 0.0,
        y_m: 0.0,
        sigma_m: None,
    });
    let mut e = ekf(
        &vehicle,
        FixPrior {
            sigma_m: 0.5,
            ..FixPrior::default()
        },
        Pose2::new(3.0, 0.0, 0.0),
        StartPrior {
            heading_sigma_rad: 0.01,
            position_sigma_m: 10.0,
        },
    );
    e.update(&d.frames[0], &d.commands[0])
        .expect("a good frame");
    assert_eq!(e.diagnostics().fix_accepted, 1);
    let x = e.estimate().pose.x;
    let expected = 3.0 * 0.25 / (100.0 + 0.25);
    assert!((x - expected).abs() < 1e-9, "x = {x}, expected {expected}");
}
