//! `crrt bench`: the paper's experiments, reproducible with one command each.
//!
//! - [`table2`]: Table II, RRT / RRT\* / continuum-RRT\* on N seeded random maps, with
//!   an optional export in OMPL's benchmark log format ([`ompl_log`]).
//! - [`bias`]: the bias coefficient ε × `max_turn` trade-off of Fig. 8.
//! - [`tracking`]: Table III, plan → smooth → track on random scenes.
//! - [`timing`]: continuum-RRT\* variants timed per map, one thread (crrt's side of
//!   `benches/ompl_native/compare.py`).
//! - [`safety`]: whole-body safety of the main job on cluttered random maps.
//!
//! Every experiment is deterministic: the maps and planner seeds derive from `--seed`,
//! the work is spread over maps with rayon and collected in map order, so the output is
//! identical for any thread count except for the time fields (`--no-timings` zeroes
//! them).

mod bias;
mod ompl_log;
mod safety;
mod table2;
mod timing;
mod tracking;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use crrt_core::geom::v2;
use crrt_core::map::{GeneratedMap, GridMap, MapGenParams, generate_map};
use crrt_core::planner::PlanStats;
use indicatif::{ProgressBar, ProgressDrawTarget};
use serde::Serialize;

use crate::Failure;
use crate::output::{check_writable, write_atomic};

/// The options every bench subcommand takes (one declaration, flattened into each).
#[derive(Debug, Args, Clone)]
pub struct BenchArgs {
    /// Seed S of the first map or scene (planner and swarm seeds derive from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steering step in mm, the same for every planner.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 30.0,
        allow_hyphen_values = true
    )]
    pub step: f64,
    /// Body radius in mm [default: 10; 8 for tracking] (the random maps' goal is 10 mm
    /// from the border).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Samples drawn before a planner gives up.
    #[arg(long, default_value_t = 20_000)]
    pub max_iterations: usize,
    /// Write the results as JSON.
    #[arg(long, value_name = "F.json")]
    pub out: Option<PathBuf>,
    /// Write 0 for every time field, so identical runs give identical files.
    #[arg(long)]
    pub no_timings: bool,
    /// Worker threads (default: RAYON_NUM_THREADS or one per core); outputs do not
    /// depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `crrt bench`.
#[derive(Debug, Args)]
pub struct BenchCmd {
    /// Which experiment.
    #[command(subcommand)]
    pub which: BenchWhich,
}

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum BenchWhich {
    /// Table II: RRT, RRT* and continuum-RRT* on N seeded random 1000x1000 maps.
    Table2(table2::Table2Cmd),
    /// Fig. 8: sweep of the bias coefficient epsilon and the turn limit (iterations,
    /// path length, success) on random maps and the shipped maze and bug trap.
    Bias(bias::BiasCmd),
    /// Table III: plan, smooth and track on random scenes; max tip and path error in %
    /// of the robot length, per pipeline (turn test x smoother).
    Tracking(tracking::TrackingCmd),
    /// continuum-RRT* variants (defaults, angle test, paper preset, with refinement)
    /// timed per map on table2's maps, one thread: crrt's side of the native OMPL
    /// comparison (benches/ompl_native/compare.py).
    Timing(timing::TimingCmd),
    /// Whole-body safety: the main job on N cluttered random maps (15-40 obstacles,
    /// start and goal 10 mm from the border); safe runs, penetration, path error, time.
    Safety(safety::SafetyCmd),
}

/// Runs an experiment.
pub fn run(c: &BenchCmd, out: &mut dyn Write) -> Result<(), Failure> {
    match &c.which {
        BenchWhich::Table2(t) => table2::run(t, out),
        BenchWhich::Bias(b) => bias::run(b, out),
        BenchWhich::Tracking(t) => tracking::run(t, out),
        BenchWhich::Timing(t) => timing::run(t, out),
        BenchWhich::Safety(s) => safety::run(s, out),
    }
}

/// Runs `f` in a rayon pool of `threads` threads (`None`: the global pool, sized by
/// `RAYON_NUM_THREADS` or the number of cores). Results never depend on it.
pub(crate) fn in_pool<R, F>(threads: Option<usize>, f: F) -> Result<R, Failure>
where
    R: Send,
    F: FnOnce() -> Result<R, Failure> + Send,
{
    match threads {
        None => f(),
        Some(0) => Err(Failure::input("--threads must be at least 1")),
        Some(n) if n > 1024 => Err(Failure::input(format!(
            "--threads must be at most 1024, got {n}"
        ))),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Failure::input(format!("cannot start {n} threads: {e}")))?
            .install(f),
    }
}

/// Start of the built-in paper-like setting (mm).
pub(crate) const START: [f64; 2] = [20.0, 20.0];
/// Goal of the built-in paper-like setting (mm), 10 mm from the upper-right border.
pub(crate) const GOAL: [f64; 2] = [990.0, 990.0];
/// Side of the paper-like maps (cells of 1 mm).
pub(crate) const SIDE: usize = 1000;
/// Largest number of maps or scenes one experiment accepts.
pub(crate) const MAX_MAPS: usize = 100_000;

/// The paper-like random map for `seed`: 1000 × 1000 cells at 1 mm, start (20, 20),
/// goal (990, 990), solvable for body radius `radius`.
pub(crate) fn paper_like_map(seed: u64, radius: f64) -> Result<GeneratedMap, Failure> {
    let params = MapGenParams {
        width: SIDE,
        height: SIDE,
        resolution: 1.0,
        obstacles: None,
        start: Some(v2(START[0], START[1])),
        goal: Some(v2(GOAL[0], GOAL[1])),
        radius,
        min_turn_radius: None,
        seed,
    };
    generate_map(&params).map_err(|e| {
        let mut f = Failure::from(e);
        f.message = format!("map seed {seed}: {}", f.message);
        f
    })
}

/// Checks a `--maps`/`--scenes` count.
pub(crate) fn check_count(flag: &str, n: usize) -> Result<(), Failure> {
    if n == 0 || n > MAX_MAPS {
        return Err(Failure::input(format!(
            "{flag} must be in 1..={MAX_MAPS}, got {n}"
        )));
    }
    Ok(())
}

/// Checks an optional output file up front (folder exists, extension) so that bad
/// output paths fail before any work.
pub(crate) fn check_out(path: Option<&Path>, ext: &str, flag: &str) -> Result<(), Failure> {
    if let Some(p) = path {
        crate::output::check_ext(p, ext, flag)?;
        check_writable(p)?;
    }
    Ok(())
}

/// Writes `value` as pretty JSON (with a final newline) atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), Failure> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Failure::input(format!("cannot encode {}: {e}", path.display())))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// A bench's ending: `report` written as JSON to `path` (if given), printed by `print`,
/// then a line naming the file.
pub(crate) fn publish<R: Serialize>(
    report: &R,
    path: Option<&Path>,
    out: &mut dyn Write,
    print: impl FnOnce(&R, &mut dyn Write),
) -> Result<(), Failure> {
    if let Some(p) = path {
        write_json(p, report)?;
    }
    print(report, out);
    if let Some(p) = path {
        let _ = writeln!(out, "-> {}", p.display());
    }
    Ok(())
}

/// Creates the `--save-maps` folder (and its parents) if it does not exist yet.
pub(crate) fn create_save_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::input(format!(
            "cannot create --save-maps folder {}: {e}",
            dir.display()
        ))
    })
}

/// Refuses an `--out` that one of the `--save-maps` files would overwrite (or that
/// would overwrite one), `DIR/map-SEED.json` for a seed of a run of `maps` maps from
/// `seed`.
pub(crate) fn check_not_a_saved_map(
    dir: &Path,
    out: &Path,
    seed: u64,
    maps: usize,
) -> Result<(), Failure> {
    let canon = |d: &Path| std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf());
    let out_dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    if canon(out_dir.unwrap_or(Path::new("."))) != canon(dir) {
        return Ok(());
    }
    let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let saved = name
        .strip_prefix("map-")
        .and_then(|n| n.strip_suffix(".json"))
        .and_then(|n| n.parse::<u64>().ok());
    match saved {
        Some(s) if (seed..=seed + (maps as u64 - 1)).contains(&s) => Err(Failure::input(format!(
            "--out `{}` is the sidecar --save-maps writes for map seed {s}",
            out.display()
        ))),
        _ => Ok(()),
    }
}

/// Writes `map` as a binary PGM (P5: 0 obstacle, 255 free) at `dir/name.pgm` with a
/// sidecar `dir/name.json` (start, goal, radius), readable by `crrt` and by plain numpy.
pub(crate) fn save_map(dir: &Path, name: &str, map: &GridMap) -> Result<PathBuf, Failure> {
    let (w, h) = (map.width(), map.height());
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.reserve(w * h);
    for row in 0..h {
        for col in 0..w {
            bytes.push(if map.is_occupied(col, row) { 0 } else { 255 });
        }
    }
    let pgm = dir.join(format!("{name}.pgm"));
    write_atomic(&pgm, &bytes)?;
    let side = crrt_core::map::MapSidecar {
        start: map.start.map(|p| [p.x, p.y]),
        goal: map.goal.map(|p| [p.x, p.y]),
        resolution: (map.resolution() != 1.0).then_some(map.resolution()),
        radius: map.radius,
    };
    write_json(&dir.join(format!("{name}.json")), &side)?;
    Ok(pgm)
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub(crate) fn progress(len: usize, what: &str) -> ProgressBar {
    let pb = crate::interrupt::bar(len as u64, what);
    if !std::io::stderr().is_terminal() {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb
}

/// Fails with exit code 130 when Ctrl-C was pressed (like `track` and `run`); no
/// result file is written after it.
pub(crate) fn check_interrupt() -> Result<(), Failure> {
    if crate::interrupt::interrupted() {
        Err(interrupted())
    } else {
        Ok(())
    }
}

/// The failure of an interrupted experiment.
pub(crate) fn interrupted() -> Failure {
    Failure {
        message: "interrupted (Ctrl-C); no results written".into(),
        ..Failure::interrupted()
    }
}

/// Zeroes the time fields of `stats` unless `timings`.
pub(crate) fn strip_times(mut stats: PlanStats, timings: bool) -> PlanStats {
    if !timings {
        stats.time_s = 0.0;
        stats.search_time_s = 0.0;
        stats.optimize_time_s = 0.0;
    }
    stats
}

/// Mean of `xs` (`None` when empty).
pub(crate) fn mean(xs: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for x in xs {
        sum += x;
        n += 1;
    }
    (n > 0).then(|| sum / n as f64)
}

/// Median of `xs` (`None` when empty; the mean of the two middle values for even counts).
pub(crate) fn median(xs: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = xs.into_iter().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Relative change of `new` against `old` in percent (negative: `new` is smaller).
pub(crate) fn pct_change(new: Option<f64>, old: Option<f64>) -> Option<f64> {
    match (new, old) {
        (Some(a), Some(b)) if b != 0.0 => Some((a - b) / b * 100.0),
        _ => None,
    }
}

/// Formats an optional number with `prec` decimals, `-` when absent.
pub(crate) fn fmt_opt(x: Option<f64>, prec: usize) -> String {
    match x {
        Some(v) => format!("{v:.prec$}"),
        None => "-".to_string(),
    }
}

/// Parses a comma-separated list of finite numbers for `flag`.
pub(crate) fn parse_list(flag: &str, s: &str) -> Result<Vec<f64>, Failure> {
    let mut out = Vec::new();
    for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let v: f64 = t
            .parse()
            .map_err(|_| Failure::input(format!("{flag}: `{t}` is not a number")))?;
        if !v.is_finite() {
            return Err(Failure::input(format!("{flag}: `{t}` is not finite")));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err(Failure::input(format!("{flag} needs at least one value")));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        assert_eq!(mean([1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(mean(std::iter::empty()), None);
        assert_eq!(median([5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median([4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(pct_change(Some(90.0), Some(100.0)), Some(-10.0));
        assert_eq!(pct_change(Some(1.0), Some(0.0)), None);
        assert!(parse_list("--x", "1, 2,3").unwrap() == vec![1.0, 2.0, 3.0]);
        assert!(parse_list("--x", "1,NaN").is_err());
        assert!(parse_list("--x", "").is_err());
    }
}
