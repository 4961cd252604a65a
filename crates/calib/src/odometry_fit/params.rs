//! The parameters of the odometry a recorded run is replayed with: which exist for a
//! vehicle and a set of signals, their names, nominal values and scales, and the model
//! one vector of values stands for.

use crate::error::{CalibError, Result};
use odocab_filter::SteerCalibration;
use odocab_model::geometry::VehicleParams;
use odocab_model::run::{RunSignals, SteerSignal, WheelSignal};
use odocab_model::{Vehicle, VehicleKind, WheelId};

/// What one parameter stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Kind {
    /// Common relative correction s of every wheel's radius (or speed scale).
    RadiusScale,
    /// Left/right relative difference d: left wheels × (1 + d/2), right × (1 − d/2).
    RadiusLeftRight,
    /// Front/rear relative difference e: front wheels × (1 + e/2), rear × (1 − e/2).
    RadiusFrontRear,
    /// Diagonal relative difference g: fl and rr × (1 + g/2), fr and rl × (1 − g/2).
    RadiusDiagonal,
    /// Effective front track, m.
    TrackFront,
    /// Effective rear track, m.
    TrackRear,
    /// φ = gain·reading + offset: the gain.
    SteerGain,
    /// The offset, rad.
    SteerOffset,
    /// k of a four-wheel-steering vehicle.
    RearSteerRatio,
    /// Wheelbase of a car or a tricycle, m.
    Wheelbase,
    /// Tracked point forward of R, body frame, m.
    TrackerDx,
    /// Tracked point left of R, body frame, m.
    TrackerDy,
    /// The tracked pose's yaw relative to the body, rad (when the truth has a heading).
    TrackerYaw,
    /// Truth clock minus log clock of one run, s.
    TimeOffset(usize),
}

impl Kind {
    /// Whether changing it changes R's replayed trajectory (and not only what is
    /// compared with the truth).
    pub(crate) fn moves_trajectory(self) -> bool {
        !matches!(
            self,
            Kind::TrackerDx | Kind::TrackerDy | Kind::TrackerYaw | Kind::TimeOffset(_)
        )
    }

    /// Whether it changes only the wheels' radii (or speed scales), not the linkage's
    /// geometry: a replay may reuse another's [`geometries`](super::replay::geometries).
    pub(crate) fn scales_wheels_only(self) -> bool {
        matches!(
            self,
            Kind::RadiusScale
                | Kind::RadiusLeftRight
                | Kind::RadiusFrontRear
                | Kind::RadiusDiagonal
        )
    }

    /// Whether only turns make it visible.
    pub(crate) fn needs_turns(self) -> bool {
        matches!(
            self,
            Kind::TrackFront
                | Kind::TrackRear
                | Kind::RadiusFrontRear
                | Kind::RadiusDiagonal
                | Kind::SteerGain
                | Kind::RearSteerRatio
                | Kind::Wheelbase
                | Kind::TrackerDx
                | Kind::TrackerDy
        )
    }

    /// Which of several undetermined parameters is refused first (higher first): the
    /// finer distinctions before the quantities the odometry cannot do without.
    pub(crate) fn refusal_priority(self) -> u8 {
        match self {
            Kind::Wheelbase => 14,
            Kind::RadiusDiagonal => 12,
            Kind::RadiusFrontRear => 11,
            Kind::SteerGain => 10,
            Kind::TrackFront => 9,
            Kind::TrackerDx => 8,
            Kind::RearSteerRatio => 7,
            Kind::TrackerDy => 6,
            Kind::TrackerYaw => 6,
            Kind::TimeOffset(_) => 5,
            Kind::SteerOffset => 4,
            Kind::TrackRear => 3,
            Kind::RadiusLeftRight => 2,
            Kind::RadiusScale => 1,
        }
    }

    /// What it is, in words, for reasons.
    pub(crate) fn what(self) -> String {
        match self {
            Kind::RadiusScale => "common radius scale".into(),
            Kind::RadiusLeftRight => "left/right radius difference".into(),
            Kind::RadiusFrontRear => "front/rear radius difference".into(),
            Kind::RadiusDiagonal => "diagonal radius difference".into(),
            Kind::TrackFront => "front track".into(),
            Kind::TrackRear => "rear track".into(),
            Kind::SteerGain => "steering gain".into(),
            Kind::SteerOffset => "steering offset".into(),
            Kind::RearSteerRatio => "rear steering ratio k".into(),
            Kind::Wheelbase => "wheelbase".into(),
            Kind::TrackerYaw => "tracked pose's yaw offset".into(),
            Kind::TrackerDx => "tracked point's forward offset".into(),
            Kind::TrackerDy => "tracked point's lateral offset".into(),
            Kind::TimeOffset(_) => "time offset between the truth and the log".into(),
        }
    }
}

/// One parameter of the fit.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Param {
    pub kind: Kind,
    /// Its name in results (`radius_rl_m`, `track_rear_m`, …).
    pub name: String,
    /// Nominal value (the vehicle's, the settings').
    pub nominal: f64,
    /// The resolution the fit works in: for a scale-like parameter (`relative`) per unit
    /// of its value relative to the nominal, so that it follows the value the data give
    /// (a steering gain five times its nominal); else absolute. The yardstick of whether
    /// the data determine it (its σ must be well below [`Param::unit`]).
    pub range: f64,
    /// Whether it is scale-like (a gain, a length): its resolution is relative.
    pub relative: bool,
}

impl Param {
    /// The resolution at `value`: `range`, times |value/nominal| for a scale-like one.
    pub(crate) fn unit(&self, value: f64) -> f64 {
        if self.relative && self.nominal != 0.0 && value.is_finite() {
            self.range * (value / self.nominal).abs().max(1e-3)
        } else {
            self.range
        }
    }
}

/// The model one vector of parameter values stands for.
#[derive(Clone, Debug)]
pub(crate) struct Model {
    /// The vehicle with the radii, tracks and k of the vector.
    pub vehicle: Vehicle,
    /// The steering's reading to φ.
    pub steer: SteerCalibration,
    /// Tracked pose in the body frame from R: dx, dy m, yaw rad.
    pub tracker: [f64; 3],
    /// Truth clock minus log clock, per run, s.
    pub time_offsets: Vec<f64>,
}

/// The vehicle a set of runs is replayed on and its parameters.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub base: Vehicle,
    /// The wheels recorded: id, whether by counts (else by speed), nominal radius, side
    /// (+1 left, −1 right, 0 on the axis) and axle (+1 front, −1 rear).
    pub wheels: Vec<RecordedWheel>,
    pub params: Vec<Param>,
    /// The signals of the runs (the first run's; all must agree).
    pub signals: RunSignals,
}

/// A wheel the runs record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RecordedWheel {
    pub id: WheelId,
    pub counts: bool,
    pub radius_m: f64,
    pub side: f64,
    pub axle: f64,
}

impl RecordedWheel {
    /// The wheel's relative factor's gradient with respect to (s, d, e, g).
    pub(crate) fn basis(&self) -> [f64; 4] {
        [
            1.0,
            self.side / 2.0,
            self.axle / 2.0,
            self.side * self.axle / 2.0,
        ]
    }

    /// Its name in results: `radius_rl_m` or `speed_scale_rl`.
    pub(crate) fn name(&self) -> String {
        if self.counts {
            format!("radius_{}_m", self.id.name())
        } else {
            format!("speed_scale_{}", self.id.name())
        }
    }

    /// The value its relative factor stands for (radius m, or speed scale).
    pub(crate) fn value(&self, factor: f64) -> f64 {
        if self.counts {
            self.radius_m * factor
        } else {
            factor
        }
    }

    /// d value / d factor.
    pub(crate) fn unit(&self) -> f64 {
        if self.counts {
            self.radius_m
        } else {
            1.0
        }
    }
}

/// Settings that choose the nominal values.
pub(crate) struct Nominals {
    pub steer: SteerCalibration,
    pub tracker: [f64; 2],
    /// The tracked pose's nominal yaw relative to the body, rad.
    pub tracker_yaw_rad: f64,
    /// Whether the truth gives the heading (the tracked pose's yaw is seen only then).
    pub heading: bool,
    pub fit_tracker: bool,
    pub fit_time_offset: bool,
    /// Truth clock minus log clock per run, s: the settings' value, or where the coarse
    /// alignment put a free one.
    pub time_offsets_s: Vec<f64>,
}

impl Layout {
    /// The parameters `signals` make sense of on `vehicle`, for `runs` runs.
    pub(crate) fn new(
        vehicle: &Vehicle,
        signals: &RunSignals,
        runs: usize,
        nominals: &Nominals,
    ) -> Result<Layout> {
        let mut params = Vec::new();
        let mut push = |kind: Kind, name: String, nominal: f64, range: f64| {
            params.push(Param {
                kind,
                name,
                nominal,
                range,
                relative: matches!(
                    kind,
                    Kind::TrackFront | Kind::TrackRear | Kind::SteerGain | Kind::Wheelbase
                ),
            })
        };
        let mut wheels = Vec::new();
        for (id, signal) in signals.wheels() {
            let Some(wheel) = vehicle.wheel(id) else {
                return Err(CalibError::NotEnoughData(format!(
                    "the runs record the {} wheel, which the vehicle {} does not have",
                    id.name(),
                    vehicle.name()
                )));
            };
            wheels.push(RecordedWheel {
                id,
                counts: matches!(signal, WheelSignal::Counts { .. }),
                radius_m: wheel.radius_m,
                side: if wheel.y_m.abs() < 1e-9 {
                    0.0
                } else {
                    wheel.y_m.signum()
                },
                axle: if id.is_front() { 1.0 } else { -1.0 },
            });
        }
        push(Kind::RadiusScale, "radius_scale".into(), 0.0, 0.02);
        let left = wheels.iter().any(|w| w.side > 0.0);
        let right = wheels.iter().any(|w| w.side < 0.0);
        let front = wheels.iter().any(|w| w.axle > 0.0);
        let rear = wheels.iter().any(|w| w.axle < 0.0);
        if left && right {
            push(Kind::RadiusLeftRight, "radius_left_right".into(), 0.0, 0.02);
        }
        if front && rear {
            push(Kind::RadiusFrontRear, "radius_front_rear".into(), 0.0, 0.02);
        }
        if wheels.len() == 4 {
            push(Kind::RadiusDiagonal, "radius_diagonal".into(), 0.0, 0.02);
        }
        let has = |f: fn(WheelId) -> bool| signals.wheels().any(|(id, _)| f(id));
        let front_pair = signals.wheels[0].is_some() && signals.wheels[1].is_some();
        let rear_pair = signals.wheels[3].is_some() && signals.wheels[4].is_some();
        if vehicle.kind() != VehicleKind::Tricycle
            && has(WheelId::is_front)
            && (front_pair || rear_pair)
        {
            push(
                Kind::TrackFront,
                "track_front_m".into(),
                vehicle.front_track_m(),
                0.1 * vehicle.front_track_m(),
            );
        }
        if has(|id| !id.is_front()) && (front_pair || rear_pair) {
            push(
                Kind::TrackRear,
                "track_rear_m".into(),
                vehicle.rear_track_m(),
                0.1 * vehicle.rear_track_m(),
            );
        }
        if let Some(steer) = signals.steer {
            let gain = nominals.steer.gain;
            if !gain.is_finite() || gain == 0.0 {
                return Err(CalibError::Invalid {
                    what: "the steering's nominal gain",
                    expected: "finite and non-zero",
                    value: gain,
                });
            }
            let gain_range = match steer {
                SteerSignal::Rad => 0.1,
                SteerSignal::Counts => 0.1 * gain.abs(),
            };
            push(Kind::SteerGain, "steer_gain".into(), gain, gain_range);
            push(
                Kind::SteerOffset,
                "steer_offset_rad".into(),
                nominals.steer.offset_rad,
                2f64.to_radians(),
            );
            if vehicle.kind() == VehicleKind::FourWheelSteering {
                push(
                    Kind::RearSteerRatio,
                    "rear_steer_ratio".into(),
                    vehicle.rear_steer_ratio(),
                    0.2,
                );
            } else {
                // The Cycab's wheelbase stays the vehicle file's: k and the gain already
                // stand for its turning geometry.
                push(
                    Kind::Wheelbase,
                    "wheelbase_m".into(),
                    vehicle.wheelbase_m(),
                    0.1 * vehicle.wheelbase_m(),
                );
            }
        }
        if nominals.fit_tracker {
            push(
                Kind::TrackerDx,
                "tracker_dx_m".into(),
                nominals.tracker[0],
                0.5,
            );
            push(
                Kind::TrackerDy,
                "tracker_dy_m".into(),
                nominals.tracker[1],
                0.5,
            );
            if nominals.heading {
                push(
                    Kind::TrackerYaw,
                    "tracker_dyaw_rad".into(),
                    nominals.tracker_yaw_rad,
                    2f64.to_radians(),
                );
            }
        }
        if nominals.fit_time_offset {
            for run in 0..runs {
                let name = if runs == 1 {
                    "time_offset_s".to_string()
                } else {
                    format!("time_offset_s_run{run}")
                };
                let nominal = nominals.time_offsets_s.get(run).copied().unwrap_or(0.0);
                push(Kind::TimeOffset(run), name, nominal, 0.5);
            }
        }
        Ok(Layout {
            base: vehicle.clone(),
            wheels,
            params,
            signals: *signals,
        })
    }

    /// The nominal values, in parameter order.
    pub(crate) fn nominal(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.nominal).collect()
    }

    /// The model of `values` (one per parameter); `Err` when the values make no valid
    /// vehicle (a step of the fit that went too far).
    pub(crate) fn model(&self, values: &[f64], nominals: &Nominals, runs: usize) -> Result<Model> {
        let mut vp = VehicleParams::of(&self.base);
        let mut steer = nominals.steer;
        let mut tracker = [
            nominals.tracker[0],
            nominals.tracker[1],
            nominals.tracker_yaw_rad,
        ];
        let mut time_offsets: Vec<f64> = (0..runs)
            .map(|r| nominals.time_offsets_s.get(r).copied().unwrap_or(0.0))
            .collect();
        let mut basis = [0.0; 4];
        for (p, &v) in self.params.iter().zip(values) {
            match p.kind {
                Kind::RadiusScale => basis[0] = v,
                Kind::RadiusLeftRight => basis[1] = v,
                Kind::RadiusFrontRear => basis[2] = v,
                Kind::RadiusDiagonal => basis[3] = v,
                Kind::TrackFront => vp.front_track_m = v,
                Kind::TrackRear => vp.rear_track_m = v,
                Kind::SteerGain => steer.gain = v,
                Kind::SteerOffset => steer.offset_rad = v,
                Kind::RearSteerRatio => vp.rear_steer_ratio = v,
                Kind::TrackerDx => tracker[0] = v,
                Kind::TrackerDy => tracker[1] = v,
                Kind::TrackerYaw => tracker[2] = v,
                Kind::Wheelbase => vp.wheelbase_m = v,
                Kind::TimeOffset(run) => {
                    if let Some(t) = time_offsets.get_mut(run) {
                        *t = v;
                    }
                }
            }
        }
        // The replay takes the log's steering as it is: the vehicle file's steering limit
        // (and its check that the centre of rotation stays outside the track at full
        // lock, which a shorter wheelbase could fail) has no say in it.
        vp.max_steer_rad = vp.max_steer_rad.min(1e-3);
        for w in &self.wheels {
            let factor = 1.0
                + w.basis()
                    .iter()
                    .zip(&basis)
                    .map(|(a, b)| a * b)
                    .sum::<f64>();
            // A speed wheel's rotation is its distance over the nominal radius.
            set_radius(&mut vp, w.id, w.radius_m * factor);
        }
        Ok(Model {
            vehicle: Vehicle::new(vp)?,
            steer,
            tracker,
            time_offsets,
        })
    }
}

fn set_radius(vp: &mut VehicleParams, id: WheelId, radius: f64) {
    if let Some(slot) = vp.wheel_radius_m.iter_mut().find(|(w, _)| *w == id) {
        slot.1 = radius;
    }
}
