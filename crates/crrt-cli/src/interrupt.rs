//! Ctrl-C handling and progress bars for long runs (tracking, benchmarks).

use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

use crrt_core::pipeline::Stage;
use indicatif::{ProgressBar, ProgressStyle};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static INSTALL: Once = Once::new();

/// Installs the Ctrl-C handler (once per process) and clears the flag. Long runs poll
/// [`interrupted`] and stop cleanly, writing nothing half-done.
pub fn install() {
    INSTALL.call_once(|| {
        // If another handler is already installed (e.g. by an embedding program), keep it.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// Whether Ctrl-C was pressed since [`install`].
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// Runs `f` with a tracking progress hook and a stage hook: Ctrl-C handling installed,
/// a progress bar on stderr following `(done, total)` and labelled with the stage
/// ("track", or "reshaping the curve" during the safety policy's curve shaping, which
/// reports no steps), and `false` (stop) once Ctrl-C was pressed.
pub fn with_track_progress<T>(
    f: impl FnOnce(&dyn Fn(usize, usize) -> bool, &dyn Fn(Stage)) -> T,
) -> T {
    install();
    let bar = bar(0, "track");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        !interrupted()
    };
    let on_stage = |stage: Stage| match stage {
        Stage::Shape => {
            bar.set_position(0);
            bar.set_message("reshaping the curve (whole-body safety's last step)");
        }
        _ => bar.set_message("track"),
    };
    let out = f(&progress, &on_stage);
    bar.finish_and_clear();
    out
}
