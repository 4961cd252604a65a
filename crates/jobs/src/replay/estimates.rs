//! One estimator's estimate of every frame of a recording, in frame order: what a
//! caller holding the whole run (the Python module) takes as arrays. A filter's estimate
//! of a frame is its belief after it; a smoother's is the one it settles later.

use crate::error::{bail, Result};
use odocab_eval::registry::{build, Setup};
use odocab_filter::Estimate;
use odocab_log::recording::CommandEntry;
use odocab_model::{DriveCommand, SensorFrame};

/// `setup`'s estimator fed `frames`, each with the command in force (`commands` in time
/// order, each until the next), as `odocab replay` feeds it; its estimates, one per frame.
/// A frame the estimator refuses keeps the estimate before it (counted in the second
/// value).
pub fn estimates(
    setup: &Setup,
    frames: &[SensorFrame],
    commands: &[CommandEntry],
) -> Result<(Vec<Estimate>, u64)> {
    let mut estimator = build(setup.name, &setup.calibration, setup.start)?;
    let delayed = estimator.is_delayed();
    let mut out = Vec::with_capacity(frames.len());
    let (mut ci, mut refused) = (0, 0);
    let mut given = DriveCommand::default();
    for frame in frames {
        while ci < commands.len() && commands[ci].time <= frame.time {
            given = commands[ci].given;
            ci += 1;
        }
        if estimator.update(frame, &given).is_err() {
            refused += 1;
        }
        if delayed {
            out.extend(std::iter::from_fn(|| estimator.settled()));
        } else {
            out.push(estimator.estimate());
        }
    }
    if delayed {
        estimator.finish();
        out.extend(std::iter::from_fn(|| estimator.settled()));
        if out.len() != frames.len() {
            bail!(
                "{}: settled {} estimates of {} frames",
                setup.name,
                out.len(),
                frames.len()
            );
        }
    }
    Ok((out, refused))
}

#[cfg(test)]
mod tests {
    use super::*;
    use odocab_eval::bench_run::{record_run, Tracker};
    use odocab_log::recording::Recording;
    use odocab_model::{Vehicle, WheelLaw};
    use odocab_sim::{scenario, SimSettings};

    fn simulated() -> Recording {
        let cycab = Vehicle::cycab();
        let s = scenario("circles50").expect("shipped").with_drive_s(20.0);
        let run = record_run(
            &cycab,
            &SimSettings::default(),
            WheelLaw::Separate,
            s,
            4,
            &Tracker::default(),
        )
        .expect("simulated");
        crate::replay::csv::from_run(&run, &cycab, None, None, None, "sim").expect("a run")
    }

    #[test]
    fn a_filter_ends_where_the_replay_ends() {
        let source = simulated();
        let setups = crate::replay::setups(&["ekf".into()], None, &source).expect("setups");
        let (all, refused) =
            estimates(&setups[0], &source.frames, &source.commands).expect("estimates");
        assert_eq!(refused, 0);
        assert_eq!(all.len(), source.frames.len());
        for (e, f) in all.iter().zip(&source.frames) {
            assert_eq!(e.time, f.time);
        }
        // The replay loop (odocab replay's own, through its tracks) ends at the same pose.
        let input = crate::replay::run::Input {
            setups: &setups,
            frames: &source.frames,
            commands: &source.commands,
            truth: &source.truth,
            end: source.end,
            recorded: &[],
            slots: vec![None],
            tracker: None,
        };
        let replayed = crate::replay::run::replay(&input, None).expect("replayed");
        let last = all.last().expect("frames");
        assert_eq!(replayed.end_poses[0].1, last.pose);
        assert!(last.covariance.is_some());
    }

    #[test]
    fn the_smoother_settles_every_frame_once_in_order() {
        let source = simulated();
        let setups =
            crate::replay::setups(&["ekf-smoother".into()], None, &source).expect("setups");
        let (all, _) = estimates(&setups[0], &source.frames, &[]).expect("estimates");
        assert_eq!(all.len(), source.frames.len());
        assert!(all
            .iter()
            .zip(&source.frames)
            .all(|(e, f)| e.time == f.time));
    }

    #[test]
    fn an_unknown_estimator_is_refused() {
        let source = simulated();
        let e = crate::replay::setups(&["kalman".into()], None, &source).expect_err("unknown");
        assert!(e.to_string().contains("unknown"), "{e}");
    }
}
