//! Mismatch campaigns: the scenarios run on simulated vehicles that differ from what
//! the estimators were told (`odocab scenario … --mismatch FILE|default`). A grid is a
//! list of cells, each a name and the simulator settings it changes, merged over the
//! base settings (`config/mismatch.toml` is the default grid).

use crate::error::{EvalError, Result};
use odocab_sim::SimSettings;
use serde::Deserialize;

/// The default grid, `config/mismatch.toml`.
pub const DEFAULT_GRID: &str = include_str!("../../../config/mismatch.toml");

/// One simulated vehicle of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Its name, for the report.
    pub name: String,
    /// The simulator's settings it changes: sections of `config/sim.toml`.
    pub sim: toml::Table,
}

/// A grid of cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The cells, in report order.
    pub cells: Vec<Cell>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    cell: Vec<RawCell>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCell {
    name: String,
    #[serde(default)]
    sim: toml::Table,
}

impl Grid {
    /// Parses a grid; every cell's settings are checked over the shipped simulator.
    pub fn from_toml(text: &str) -> Result<Grid> {
        let raw: RawGrid = toml::from_str(text)
            .map_err(|e| EvalError::Invalid(odocab_model::config::one_line(&e, text)))?;
        if raw.cell.is_empty() {
            return Err(EvalError::Invalid(
                "a grid needs at least one [[cell]]".into(),
            ));
        }
        let grid = Grid {
            cells: raw
                .cell
                .into_iter()
                .map(|c| Cell {
                    name: c.name,
                    sim: c.sim,
                })
                .collect(),
        };
        for c in &grid.cells {
            c.settings(&toml::Table::new())?;
        }
        Ok(grid)
    }

    /// The default grid.
    pub fn default_grid() -> Grid {
        // The shipped file is checked by this module's tests, so this cannot fail.
        Grid::from_toml(DEFAULT_GRID).expect("config/mismatch.toml is a valid grid")
    }
}

impl Cell {
    /// The simulator's settings of this cell: `base` (a settings file's table, empty
    /// for the shipped settings) with the cell's keys over it.
    pub fn settings(&self, base: &toml::Table) -> Result<SimSettings> {
        let mut merged = base.clone();
        merge(&mut merged, &self.sim);
        let text = toml::to_string(&merged)
            .map_err(|e| EvalError::Invalid(format!("cell {:?}: {e}", self.name)))?;
        SimSettings::from_toml(&text)
            .map_err(|e| EvalError::Invalid(format!("cell {:?}: {e}", self.name)))
    }
}

/// `over`'s keys into `base`, tables merged key by key.
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_grid_changes_what_its_cells_say() {
        let grid = Grid::default_grid();
        assert!(grid.cells.len() >= 12);
        let base = SimSettings::default();
        assert_eq!(
            grid.cells[0].settings(&toml::Table::new()).expect("cell"),
            base
        );
        let noisy = grid
            .cells
            .iter()
            .find(|c| c.name == "gyro noise x2")
            .expect("cell");
        let s = noisy.settings(&toml::Table::new()).expect("settings");
        assert_eq!(
            s.config().gyro.noise_deg_s,
            2.0 * base.config().gyro.noise_deg_s
        );
        assert_eq!(s.config().compass, base.config().compass);
    }

    #[test]
    fn a_cell_merges_over_a_settings_file() {
        let base: toml::Table = toml::from_str("[gyro]\nbias_sigma_deg_s = 0.1\n").expect("toml");
        let grid =
            Grid::from_toml("[[cell]]\nname = \"n\"\nsim.gyro.noise_deg_s = 0.3\n").expect("grid");
        let s = grid.cells[0].settings(&base).expect("settings");
        assert_eq!(s.config().gyro.noise_deg_s, 0.3);
        assert_eq!(s.config().gyro.bias_sigma_deg_s, 0.1);
    }

    #[test]
    fn bad_grids_are_refused_in_one_line() {
        for (text, needle) in [
            (
                "[[cell]]\nname = \"x\"\nsim.gyro.nois_deg_s = 1\n",
                "nois_deg_s",
            ),
            ("[[cell]]\nname = \"x\"\nsim.body.mass_kg = -3\n", "mass_kg"),
            ("[[cell]]\nnme = \"x\"\n", "nme"),
            ("", "cell"),
        ] {
            let e = Grid::from_toml(text).expect_err(text).to_string();
            assert!(e.contains(needle) && !e.contains('\n'), "{text}: {e}");
        }
    }
}
