//! `odocab replay --plot`: the map of a replay, drawn with the calibration's SVG
//! helper: the truth and each estimator's track as the ATE compares them (at the
//! tracked point when there is one), each named with its ATE, and the fixes as dots.

use crate::error::{bail, Context, Result};
use crate::replay::run::Replayed;
use odocab_calib::plot::{lines_and_dots_svg, ChartStyle, Series};
use odocab_model::SensorFrame;
use std::path::Path;

/// Writes the map of `replayed` (the fixes of `frames` as dots) to `path`.
pub fn write(path: &Path, title: &str, replayed: &Replayed, frames: &[SensorFrame]) -> Result<()> {
    if replayed
        .trajectories
        .first()
        .is_none_or(|(_, t)| t.is_empty())
    {
        bail!("--plot: the recording has no truth to sample the trajectories at");
    }
    let ate = |i: usize| {
        let metrics = replayed.result.as_ref().map(|r| &r.metrics);
        metrics.and_then(|m| m.get(i)).map(|m| m.ate_m)
    };
    let series: Vec<Series> = replayed
        .trajectories
        .iter()
        .enumerate()
        .map(|(i, (name, poses))| Series {
            // The truth comes first, then the estimators in the metrics' order.
            name: match i.checked_sub(1).and_then(ate) {
                Some(a) => format!("{name} (ATE {a:.3} m)"),
                None => name.clone(),
            },
            points: poses.iter().map(|(_, p)| (p.x, p.y)).collect(),
        })
        .collect();
    let fixes = Series {
        name: "fixes".into(),
        points: frames
            .iter()
            .filter_map(|f| f.fix.map(|x| (x.x_m, x.y_m)))
            .collect(),
    };
    let style = ChartStyle {
        title: format!("{title}: trajectories"),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        size: (800, 800),
        equal_axes: true,
    };
    let svg = if fixes.points.is_empty() {
        odocab_calib::plot::line_chart_svg(&style, &series)?
    } else {
        lines_and_dots_svg(&style, &series, &fixes)?
    };
    std::fs::write(path, svg).with_context(|| format!("--plot: cannot write {}", path.display()))
}
