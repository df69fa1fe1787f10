//! A solver step as one line of JSON, for progress that other programs read.

use radiosity_solve::StepReport;
use serde_json::json;

/// `step` as one JSON object on one line: `shots`, `unshot_fraction`, `unshot_percent`,
/// `seconds`, `shots_per_second`, `rays`, and `done` (whether it is the last line of a solve).
pub fn step_json_line(step: &StepReport, done: bool) -> String {
    let seconds = step.elapsed.as_secs_f64();
    json!({
        "shots": step.shots,
        "unshot_fraction": step.unshot_fraction,
        "unshot_percent": 100.0 * step.unshot_fraction,
        "seconds": seconds,
        "shots_per_second": shots_per_second(step),
        "rays": step.rays,
        "done": done,
    })
    .to_string()
}

/// Shots per second of shooting so far (0 before any time has passed).
pub fn shots_per_second(step: &StepReport) -> f64 {
    let seconds = step.elapsed.as_secs_f64();
    if seconds > 0.0 {
        step.shots as f64 / seconds
    } else {
        0.0
    }
}
