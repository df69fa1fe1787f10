//! `radiosity relight`: a layered bake's light groups scaled and recombined, without solving.

use std::process::ExitCode;

use radiosity::display::{self, RelightOptions, Scales};

use crate::args::RelightArgs;
use crate::{Failure, bad_input, failure};

/// Relights `args.baked` into `args.output` and prints what it did.
pub fn run(args: &RelightArgs) -> Result<ExitCode, Failure> {
    let mut scales = Scales::new();
    if let Some(file) = &args.scales {
        scales.add_json_file(file).map_err(bad_input)?;
    }
    for setting in &args.set {
        scales.set_from_str(setting).map_err(bad_input)?;
    }
    let options = RelightOptions {
        exposure: args.exposure.and_then(|e| e.0),
    };
    let started = std::time::Instant::now();
    let report =
        radiosity::relight(&args.baked, &args.output, &scales, &options).map_err(|e| match e {
            display::Error::Io { .. } => failure(e),
            _ => bad_input(e),
        })?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(path) = &args.report {
        report.save(path).map_err(failure)?;
    }
    let groups: Vec<String> = report
        .groups
        .iter()
        .zip(&report.scales)
        .map(|(g, s)| {
            if s[0] == s[1] && s[1] == s[2] {
                format!("{g} × {}", s[0])
            } else {
                format!("{g} × ({}, {}, {})", s[0], s[1], s[2])
            }
        })
        .collect();
    eprintln!(
        "relit {} vertices in {seconds:.3} s: {}; exposure scale {}; wrote {}",
        report.vertices,
        groups.join(", "),
        report.exposure_scale,
        args.output.display()
    );
    Ok(ExitCode::SUCCESS)
}
