//! `crrt run`: the main job — plan, smooth and track on a map with
//! [`crrt_core::pipeline::Pipeline`], writing plan.json, smooth.json, track.json and
//! their pictures. The output folder always holds one run's set: members the run did
//! not produce (after a failure) are removed, and nothing changes on Ctrl-C.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use crrt_core::pipeline::{
    DEFAULT_MARGIN, Hooks, Pipeline, PlanOptions, RobotOptions, RunOptions, RunResult,
    SmoothOptions, TrackOptions,
};

use crate::args::MapArgs;
use crate::output::{check_writable, write_atomic};
use crate::plan::{plan_picture, report};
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
    /// path keeps it, the body radius alone is used (and a note printed).
    #[arg(long, value_name = "MM", default_value_t = DEFAULT_MARGIN, allow_hyphen_values = true)]
    pub margin: f64,
    /// Also write out-dir/track.gif, an animation of the robot feeding along the path.
    #[arg(long)]
    pub gif: bool,
    /// Directory for the JSON files and pictures.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out_dir: PathBuf,
    /// Write 0 for every time field.
    #[arg(long)]
    pub no_timings: bool,
}

/// Every file a run may write; those a run does not produce are removed.
const MEMBERS: [&str; 7] = [
    "plan.json",
    "plan.png",
    "smooth.json",
    "smooth.png",
    "track.json",
    "track.png",
    "track.gif",
];

impl RunCmd {
    /// The pipeline's options from the flags.
    pub fn options(&self) -> RunOptions {
        RunOptions {
            plan: self.plan.clone(),
            smooth: self.smooth.clone(),
            robot: self.robot.clone(),
            track: TrackOptions {
                no_timings: self.no_timings,
                ..self.track.clone()
            },
            margin: Some(self.margin),
            record_tree: true,
        }
    }
}

/// Runs the pipeline and writes its documents and pictures.
pub fn exec(c: &RunCmd, out: &mut dyn Write) -> Result<(), Failure> {
    if !(c.margin.is_finite() && c.margin >= 0.0) {
        return Err(Failure::input(format!(
            "invalid --margin {}: must be a finite number of mm, at least 0",
            c.margin
        )));
    }
    let (map, name) = common::load(&c.map, true)?;
    let pipeline = Pipeline::new(&map, &c.options())?;
    let _ = writeln!(out, "map: {name}, {}x{} cells", map.width(), map.height());
    interrupt::install();
    let bar = interrupt::bar(0, "track");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        !interrupt::interrupted()
    };
    let hooks = Hooks {
        track_progress: &progress,
        ..Hooks::default()
    };
    let run = pipeline.run(&hooks);
    bar.finish_and_clear();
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
    let mut written: Vec<&str> = vec!["plan.json", "plan.png"];
    if run.smooth.is_some() {
        written.extend(["smooth.json", "smooth.png", "track.json", "track.png"]);
        if c.gif {
            written.push("track.gif");
        }
    }
    // Every output must be writable before any is written or any stale one removed.
    for name in &written {
        check_writable(&dir(name))?;
    }
    remove_stale(&c.out_dir, &written)?;
    let timings = !c.no_timings;
    write_atomic(
        &dir("plan.json"),
        run.plan.to_json(timings, false).as_bytes(),
    )?;
    write_atomic(&dir("plan.png"), &plan_picture(map, &run.plan).png_bytes()?)?;
    report(&run.plan, &dir("plan.json").display().to_string(), out)?;
    let (Some(smoothed), Some(tracked)) = (&run.smooth, &run.track) else {
        return Err(Failure::no_solution(
            run.failure
                .clone()
                .unwrap_or_else(|| "no trajectory".into()),
        ));
    };
    let checker = pipeline.checker();
    write_atomic(&dir("smooth.json"), smoothed.to_json().as_bytes())?;
    write_atomic(
        &dir("smooth.png"),
        &smooth::smooth_picture(map, &run.plan.path, smoothed).png_bytes()?,
    )?;
    smooth::summary(smoothed, &dir("smooth.json").display().to_string(), out);
    write_atomic(&dir("track.json"), tracked.to_json().as_bytes())?;
    write_atomic(
        &dir("track.png"),
        &track::track_picture(map, checker, smoothed, tracked).png_bytes()?,
    )?;
    if c.gif {
        write_atomic(
            &dir("track.gif"),
            &track::track_gif(map, checker, smoothed, tracked)?,
        )?;
    }
    track::summary(tracked, &dir("track.json").display().to_string(), out);
    Ok(())
}

/// Removes the members of a previous run that this run will not write, so the folder
/// never mixes two runs' files.
fn remove_stale(dir: &Path, written: &[&str]) -> Result<(), Failure> {
    for name in MEMBERS.iter().filter(|m| !written.contains(m)) {
        let path = dir.join(name);
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|e| {
                Failure::input(format!("cannot remove stale {}: {e}", path.display()))
            })?;
        }
    }
    Ok(())
}
