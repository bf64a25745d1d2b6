//! Running the cells of a grid, or of one shard of it, in parallel on the current rayon pool.
//!
//! Shards split the canonical order round-robin, as cargo-nextest's `--partition count:K/N`:
//! cell `i` (from 0) belongs to shard `i mod N + 1`. Under a Slurm job array
//! (`sbatch --array=1-N`) the shard is task `SLURM_ARRAY_TASK_ID` of `SLURM_ARRAY_TASK_COUNT`.
//!
//! Every cell that shares an epoch and ephemeris node spacing shares one Sun/Moon table, built
//! once before the cells start. A cell's time series and firing log are written to its
//! directory when it finishes and dropped: memory holds the cells that are running, not the
//! cells of the grid.

use super::cell::Cell;
use super::merge::Manifest;
use super::spec::Grid;
use super::GridError;
use crate::scenario::Scenario;
use crate::summary::Summary;
use geokeep_model::ephemeris::SunMoonTable;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Which cells a `grid run` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shard {
    /// Every cell.
    All,
    /// Shard `k` of `n` (1-based): the cells `i` with `i mod n = k − 1`.
    Part {
        /// This shard, 1 ≤ k ≤ n.
        k: usize,
        /// Number of shards.
        n: usize,
    },
}

impl Shard {
    /// Parses `--shard`: `K/N`, or `slurm` to read `SLURM_ARRAY_TASK_ID` and
    /// `SLURM_ARRAY_TASK_COUNT` through `env` (the array must be `--array=1-N`).
    pub fn parse(text: &str, env: impl Fn(&str) -> Option<String>) -> Result<Self, GridError> {
        let usage = |m: String| GridError::Usage(format!("--shard {text}: {m}"));
        if text == "slurm" {
            let var = |name: &str| -> Result<usize, GridError> {
                let v = env(name).ok_or_else(|| {
                    usage(format!(
                        "{name} is not set: --shard slurm runs as a task of a Slurm job array \
                         (sbatch --array=1-N); outside Slurm give --shard K/N"
                    ))
                })?;
                v.trim()
                    .parse()
                    .map_err(|_| usage(format!("{name} = {v:?} is not a number")))
            };
            let (k, n) = (var("SLURM_ARRAY_TASK_ID")?, var("SLURM_ARRAY_TASK_COUNT")?);
            if let Some(min) = env("SLURM_ARRAY_TASK_MIN") {
                if min.trim() != "1" {
                    return Err(usage(format!(
                        "SLURM_ARRAY_TASK_MIN = {min}: the array must be --array=1-N"
                    )));
                }
            }
            return Self::checked(k, n).map_err(|m| {
                usage(format!(
                    "SLURM_ARRAY_TASK_ID = {k}, SLURM_ARRAY_TASK_COUNT = {n}: {m}; the array \
                     must be --array=1-N"
                ))
            });
        }
        let (k, n) = text
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)))
            .ok_or_else(|| usage("must be K/N (e.g. 2/4) or slurm".into()))?;
        Self::checked(k, n).map_err(usage)
    }

    fn checked(k: usize, n: usize) -> Result<Self, String> {
        if n == 0 {
            return Err("N must be at least 1".into());
        }
        if k == 0 || k > n {
            return Err(format!(
                "K must be between 1 and N = {n} (shards count from 1)"
            ));
        }
        Ok(Shard::Part { k, n })
    }

    /// Whether cell `index` (from 0) belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        match *self {
            Shard::All => true,
            Shard::Part { k, n } => index % n == k - 1,
        }
    }
}

/// The default number of worker threads: `SLURM_CPUS_PER_TASK` under Slurm, otherwise one per
/// core.
pub fn default_jobs(env: impl Fn(&str) -> Option<String>) -> usize {
    env("SLURM_CPUS_PER_TASK")
        .and_then(|v| v.trim().parse().ok())
        .filter(|&n: &usize| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// What a cell of a run came to.
#[derive(Debug, Clone)]
pub struct CellOutcome {
    /// The cell's position.
    pub index: usize,
    /// Its id.
    pub id: String,
    /// Its summary, or why it failed (the [`super::cell::CellError`]'s message, as its
    /// `error.txt` records it).
    pub result: Result<Box<Summary>, String>,
    /// Whether it was finished before this run (and not run again).
    pub skipped: bool,
    /// Wall time of this run of the cell (0 when skipped).
    pub wall_time_s: f64,
}

/// Progress of a grid run, reported from the worker threads.
#[derive(Debug, Clone, Copy)]
pub enum GridEvent<'a> {
    /// Progress within running cells: `per_mille` more thousandths of a cell were simulated
    /// (a skipped cell counts its 1000 at once).
    Progress {
        /// Thousandths of a cell.
        per_mille: u64,
    },
    /// A cell finished, failed, or was found finished.
    Finished {
        /// The cell.
        cell: &'a Cell,
        /// What it came to.
        outcome: &'a CellOutcome,
    },
}

/// What a grid run did.
#[derive(Debug, Clone)]
pub struct GridRun {
    /// One outcome per cell of the shard, in the canonical order.
    pub outcomes: Vec<CellOutcome>,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

impl GridRun {
    /// Cells that failed.
    pub fn failed(&self) -> usize {
        self.outcomes.iter().filter(|o| o.result.is_err()).count()
    }
}

/// Runs the cells of `shard` of `grid` into `dir` on the current rayon pool: writes
/// `dir/grid.toml`, skips the finished cells, and runs the others, each into its directory.
/// A cell that fails or panics is recorded and the others go on.
pub fn run_grid(
    grid: &Grid,
    dir: &Path,
    shard: Shard,
    events: &(dyn Fn(GridEvent<'_>) + Sync),
) -> Result<GridRun, GridError> {
    let start = Instant::now();
    Manifest::of(grid).write(dir)?;
    std::fs::create_dir_all(super::cell::cells_dir(dir))
        .map_err(|e| GridError::io(super::cell::cells_dir(dir), e))?;
    let mine: Vec<&Cell> = grid
        .cells
        .iter()
        .filter(|c| shard.contains(c.index))
        .collect();
    let mut outcomes = Vec::with_capacity(mine.len());
    let mut todo = Vec::new();
    for cell in mine {
        match cell.state(dir, grid.protocol) {
            super::CellState::Finished(summary) => {
                let outcome = CellOutcome {
                    index: cell.index,
                    id: cell.id.clone(),
                    result: Ok(summary),
                    skipped: true,
                    wall_time_s: 0.0,
                };
                events(GridEvent::Progress { per_mille: 1000 });
                events(GridEvent::Finished {
                    cell,
                    outcome: &outcome,
                });
                outcomes.push(outcome);
            }
            _ => todo.push(cell),
        }
    }
    let tables = ephemerides(grid, &todo);
    let ran: Vec<CellOutcome> = todo
        .par_iter()
        .with_max_len(1)
        .map(|cell| {
            let t0 = Instant::now();
            let table = tables.get(&Scenario::ephemeris_key(&cell.config)).cloned();
            let mut done = 0u64;
            let mut progress = |f: f64| {
                let now = ((f.clamp(0.0, 1.0)) * 1000.0) as u64;
                if now > done {
                    events(GridEvent::Progress {
                        per_mille: now - done,
                    });
                    done = now;
                }
            };
            let result = cell.run(dir, grid.protocol, table, &mut progress);
            if done < 1000 {
                events(GridEvent::Progress {
                    per_mille: 1000 - done,
                });
            }
            let outcome = CellOutcome {
                index: cell.index,
                id: cell.id.clone(),
                result: result.map(Box::new).map_err(|e| e.to_string()),
                skipped: false,
                wall_time_s: t0.elapsed().as_secs_f64(),
            };
            events(GridEvent::Finished {
                cell,
                outcome: &outcome,
            });
            outcome
        })
        .collect();
    outcomes.extend(ran);
    outcomes.sort_by_key(|o| o.index);
    Ok(GridRun {
        outcomes,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// One Sun/Moon table per distinct [`Scenario::ephemeris_key`] among `cells`, covering the
/// longest run that uses it; built in parallel.
fn ephemerides(grid: &Grid, cells: &[&Cell]) -> HashMap<(String, u64), Arc<SunMoonTable>> {
    let mut longest: HashMap<(String, u64), (f64, &Cell)> = HashMap::new();
    for cell in cells {
        let span = crate::run::span_s(&cell.config, grid.protocol);
        let entry = longest
            .entry(Scenario::ephemeris_key(&cell.config))
            .or_insert((span, cell));
        if span > entry.0 {
            *entry = (span, cell);
        }
    }
    let mut keys: Vec<_> = longest.into_iter().collect();
    keys.sort_by(|a, b| a.0.cmp(&b.0));
    keys.into_par_iter()
        .map(|(key, (span, cell))| (key, Arc::new(Scenario::ephemeris(&cell.config, span))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn shards_parse_and_split_round_robin() {
        let none = env(&[]);
        assert_eq!(
            Shard::parse("2/3", &none).unwrap(),
            Shard::Part { k: 2, n: 3 }
        );
        let s = Shard::parse("2/3", &none).unwrap();
        let mine: Vec<usize> = (0..8).filter(|&i| s.contains(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        for bad in ["0/2", "3/2", "1/0", "2", "a/b", "1/2/3", ""] {
            let e = Shard::parse(bad, &none).unwrap_err().to_string();
            assert!(e.contains(&format!("--shard {bad}")), "{e}");
        }
        assert!(Shard::parse("0/2", &none)
            .unwrap_err()
            .to_string()
            .contains("between 1 and N"));
    }

    #[test]
    fn cells_of_one_epoch_share_one_ephemeris_table() {
        let spec = super::super::GridSpec::from_toml_str(
            "name = \"t\"\ndays = 2\n[axes]\n\"scenario.epoch_utc\" = \
             [\"2017-01-01T00:00:00Z\", \"2027-01-01T00:00:00Z\"]\n\
             \"quantizer.kind\" = [\"continuous\", \"pwm\"]\n\
             \"controller.qp_mpc.horizon\" = [5, 30]\n",
            Path::new("<test>"),
        )
        .unwrap();
        let grid = Grid::resolve(spec, Path::new(".")).unwrap();
        let cells: Vec<&Cell> = grid.cells.iter().collect();
        let tables = ephemerides(&grid, &cells);
        assert_eq!(tables.len(), 2, "one per epoch");
        for c in &cells {
            let t = &tables[&Scenario::ephemeris_key(&c.config)];
            // Every cell's run, its longest horizon included, lies inside its table.
            assert!(t.covers(crate::run::span_s(&c.config, grid.protocol)));
        }
        let longest = crate::run::span_s(&cells[1].config, grid.protocol);
        assert!(tables.values().all(|t| t.covers(longest)));
    }

    #[test]
    fn slurm_shards_come_from_the_array_task() {
        let e = Shard::parse("slurm", env(&[])).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(
            Shard::parse("slurm", env(&vars)).unwrap(),
            Shard::Part { k: 3, n: 4 }
        );
        let zero_based = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ];
        let e = Shard::parse("slurm", env(&zero_based))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--array=1-N"), "{e}");
        assert_eq!(default_jobs(env(&[("SLURM_CPUS_PER_TASK", "3")])), 3);
        assert!(default_jobs(env(&[])) >= 1);
    }
}
