//! `crrt run`: the main job — plan, smooth and track on a map with
//! [`crrt_core::pipeline::Pipeline`], writing plan.json, smooth.json, track.json and
//! their pictures. The output folder always holds one run's set: members the run did
//! not produce (after a failure) are removed, and nothing changes on Ctrl-C.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use crrt_core::pipeline::{
    Hooks, Pipeline, PlanOptions, RobotOptions, RunOptions, RunResult, SmoothOptions, TrackOptions,
};
use crrt_core::safety::Effort;

use crate::args::MapArgs;
use crate::output::{check_writable, write_all_atomic};
use crate::plan::{plan_picture_of, report};
use crate::{Failure, common, interrupt, smooth, track};

/// `crrt run`.
#[derive(Debug, Args)]
pub struct RunCmd {
    #[command(flatten)]
    /// Map (default: the paper-like map built into the binary).
    pub map: MapArgs,
    #[command(flatten)]
    /// Planner.
    pub plan: PlanOptions,
    #[command(flatten)]
    /// Smoother.
    pub smooth: SmoothOptions,
    #[command(flatten)]
    /// Robot.
    pub robot: RobotOptions,
    #[command(flatten)]
    /// Tracking.
    pub track: TrackOptions,
    /// Clearance in mm kept by the planner and the smoother on top of the body radius:
    /// room for the tracking error (the body itself is checked with its radius). If no
    /// path keeps it, the body radius alone is used (and a note printed). [default: 10;
    /// 0 with --preset paper]
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub margin: Option<f64>,
    /// How far the whole-body safety policy goes where the first rounds leave the body
    /// touching: `full` (every default pass, up to about 6 s on the bench's hard maps on 2
    /// cores; none after the rounds at the turning radii where their best track touches
    /// at more than 40 % of its steps, as no pass made such a track safe on the bench's
    /// maps), `quick` (the rounds at the turning radii only: up to about 2 s there, most
    /// under 1 s, fewer maps made safe; a note says when the full effort might help) or
    /// `exhaustive` (`full` without giving up). [default: full]
    #[arg(long, value_name = "LEVEL")]
    pub effort: Option<Effort>,
    /// Also write out-dir/track.gif, an animation of the robot feeding along the path.
    #[arg(long)]
    pub gif: bool,
    /// Directory for the JSON files and pictures.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out_dir: PathBuf,
    /// Write 0 for every time field.
    #[arg(long)]
    pub no_timings: bool,
    /// Exit 0 even when the tracked body touches obstacles or leaves the map (the
    /// files are written either way; without this flag such a run exits 1).
    #[arg(long)]
    pub allow_contact: bool,
    /// Accepted for compatibility: the body points are left out unless `--body`.
    #[arg(long = "no-body", hide = true, conflicts_with = "body")]
    pub no_body_compat: bool,
}

impl RunCmd {
    /// The pipeline's options from the flags.
    pub fn options(&self) -> RunOptions {
        RunOptions {
            plan: PlanOptions {
                start: self.map.units.point_to_mm(self.plan.start),
                goal: self.map.units.point_to_mm(self.plan.goal),
                ..self.plan.clone()
            },
            smooth: self.smooth.clone(),
            robot: self.robot.clone(),
            track: TrackOptions {
                no_timings: self.no_timings,
                ..self.track.clone()
            },
            margin: self.margin,
            effort: self.effort,
            record_tree: true,
        }
    }
}

/// Runs the pipeline and writes its documents and pictures.
pub fn exec(c: &RunCmd, out: &mut dyn Write) -> Result<(), Failure> {
    if let Some(m) = c.margin
        && !(m.is_finite() && m >= 0.0)
    {
        return Err(Failure::input(format!(
            "invalid --margin {m}: must be a finite number of mm, at least 0"
        )));
    }
    let outs = common::run_outputs(&c.out_dir);
    let outs: Vec<&Path> = outs.iter().map(PathBuf::as_path).collect();
    let (map, name) = common::load(&c.map, true, &outs, &[])?;
    let pipeline = Pipeline::new(&map, &c.options())?;
    common::warn_units(&map, pipeline.setup().start, pipeline.setup().goal);
    let _ = writeln!(out, "map: {name}, {}x{} cells", map.width(), map.height());
    let run = interrupt::with_track_progress(|progress, on_stage| {
        pipeline.run(&Hooks {
            on_stage,
            track_progress: progress,
            cancel: &interrupt::interrupted,
        })
    });
    let run = run?;
    for note in &run.notes {
        let _ = writeln!(out, "note: {note}");
    }
    write_outputs(c, &map, &pipeline, &run, out)
}

fn write_outputs(
    c: &RunCmd,
    map: &crrt_core::map::GridMap,
    pipeline: &Pipeline,
    run: &RunResult,
    out: &mut dyn Write,
) -> Result<(), Failure> {
    std::fs::create_dir_all(&c.out_dir).map_err(|e| {
        Failure::input(format!(
            "cannot create output folder {}: {e}",
            c.out_dir.display()
        ))
    })?;
    let dir = |f: &str| c.out_dir.join(f);
    let timings = !c.no_timings;
    // Everything is rendered first, checked, then written together. The three
    // pictures are independent: they are drawn and encoded side by side.
    let tracked = run.smooth.as_ref().zip(run.track.as_ref());
    let checker = pipeline.checker();
    let (plan_png, pictures) = std::thread::scope(|s| {
        let pictures = tracked.map(|(smoothed, tracked)| {
            let smooth =
                s.spawn(move || smooth::smooth_picture(map, &run.plan.path, smoothed).png_bytes());
            let track =
                s.spawn(move || track::track_picture(map, checker, smoothed, tracked).png_bytes());
            (smooth, track)
        });
        let plan = plan_picture_of(map, &run.plan, run.pushed_mm > 0.0).png_bytes();
        let joined = |h: std::thread::ScopedJoinHandle<'_, Result<Vec<u8>, Failure>>| {
            h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
        };
        (plan, pictures.map(|(a, b)| (joined(a), joined(b))))
    });
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        ("plan.json", run.plan.to_json(timings, false).into_bytes()),
        ("plan.png", plan_png?),
    ];
    if let (Some((smoothed, tracked)), Some((smooth_png, track_png))) = (tracked, pictures) {
        files.push(("smooth.json", smoothed.to_json().into_bytes()));
        files.push(("smooth.png", smooth_png?));
        files.push(("track.json", tracked.to_json().into_bytes()));
        files.push(("track.png", track_png?));
        if c.gif {
            files.push((
                "track.gif",
                track::track_gif(map, checker, smoothed, tracked)?,
            ));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|(name, _)| dir(name)).collect();
    for p in &paths {
        check_writable(p)?;
    }
    let names: Vec<&str> = files.iter().map(|(name, _)| *name).collect();
    remove_stale(&c.out_dir, &names)?;
    let batch: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(&files)
        .map(|(p, (_, bytes))| (p.as_path(), bytes.as_slice()))
        .collect();
    write_all_atomic(&batch)?;
    report(&run.plan, &dir("plan.json").display().to_string(), out)?;
    let Some((smoothed, tracked)) = tracked else {
        return Err(Failure::no_solution(
            run.failure
                .clone()
                .unwrap_or_else(|| "no trajectory".into()),
        ));
    };
    smooth::summary(smoothed, &dir("smooth.json").display().to_string(), out);
    if let Some(w) = track::feeder_warning(pipeline.checker(), smoothed, tracked) {
        let _ = writeln!(out, "warning: {w}");
    }
    track::summary(tracked, &dir("track.json").display().to_string(), out);
    track::verdict(tracked, c.allow_contact, out)
}

/// Removes the members of a previous run that this run will not write, so the folder
/// never mixes two runs' files.
fn remove_stale(dir: &Path, written: &[&str]) -> Result<(), Failure> {
    for path in common::run_outputs(dir) {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if !written.contains(&name) && path.is_file() {
            std::fs::remove_file(&path).map_err(|e| {
                Failure::input(format!("cannot remove stale {}: {e}", path.display()))
            })?;
        }
    }
    Ok(())
}
