//! Progress on stderr while solving (a bar on a terminal, JSON lines on request, else
//! nothing), and the Ctrl-C flag that cancels a solve.

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use radiosity::display::{shots_per_second, step_json_line};
use radiosity::solve::StepReport;

use crate::args::{ProgressArg, SolveArgs};

/// Set by Ctrl-C: the solve stops at the next shot and the solution so far is written.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler that sets the flag [`interrupted`] reads (once, from `main`).
pub fn catch_ctrl_c() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst))
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Progress on stderr: a bar on a terminal, JSON lines on request, else nothing.
pub enum Progress {
    Hidden,
    Bar(ProgressBar),
    Json { last: Option<Instant> },
}

/// Bar positions: progress is measured in orders of magnitude of unshot energy, from 1 down
/// to the stop fraction, which progressive refinement crosses at a roughly steady pace.
const BAR_LENGTH: u64 = 1000;

impl Progress {
    pub fn new(args: &SolveArgs) -> Self {
        if args.progress == Some(ProgressArg::Json) {
            Progress::Json { last: None }
        } else if args.quiet || !std::io::stderr().is_terminal() {
            Progress::Hidden
        } else {
            let bar = ProgressBar::new(BAR_LENGTH);
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {msg} (ETA {eta})",
            ) {
                bar.set_style(style);
            }
            Progress::Bar(bar)
        }
    }

    /// Shows `step`, the last of the solve if `last`; `stop` is the stop fraction.
    pub fn update(&mut self, step: &StepReport, stop: f64, last: bool) {
        match self {
            Progress::Hidden => {}
            Progress::Bar(bar) => {
                let done = if step.unshot_fraction > 0.0 {
                    (step.unshot_fraction.ln() / stop.ln()).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                bar.set_position((done * BAR_LENGTH as f64) as u64);
                bar.set_message(format!(
                    "{:.3}% unshot, {} shots, {:.1} shots/s",
                    100.0 * step.unshot_fraction,
                    step.shots,
                    shots_per_second(step)
                ));
            }
            Progress::Json { last: printed } => {
                let due = printed.is_none_or(|t| t.elapsed() >= Duration::from_millis(100));
                if due || last {
                    *printed = Some(Instant::now());
                    eprintln!("{}", step_json_line(step, last));
                }
            }
        }
    }

    /// Clears the bar.
    pub fn clear(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}
