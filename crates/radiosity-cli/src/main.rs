//! The `radiosity` command: parse arguments, validate them into settings, call the libraries,
//! report. Nothing here that a library user cannot do (see `radiosity::Session`).
//!
//! Exit codes: 0 success, 1 failure while running (for example an unwritable output, or an
//! internal error: a panic on any thread ends the process at once), 2 bad input or usage, 130
//! interrupted by Ctrl-C (after writing the solution so far).

mod args;
mod info;
mod progress;
mod relight;
mod run;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use radiosity::scene::{self, Scene};

use crate::args::{BakeArgs, RelightArgs, RenderArgs};

const EXIT_CODES: &str = "Exit codes: 0 success, 1 failure while running, 2 bad input or \
usage, 130 interrupted (Ctrl-C; the solution so far is written).";

/// Diffuse global illumination by progressive-refinement radiosity.
#[derive(Debug, Parser)]
#[command(name = "radiosity", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve a scene and bake the light into vertex colours (.glb, .ply or .obj).
    #[command(after_help = EXIT_CODES)]
    Bake(BakeArgs),
    /// Solve a scene and render an image (.exr linear radiance, .png tone mapped).
    #[command(after_help = EXIT_CODES)]
    Render(RenderArgs),
    /// Describe a scene: objects, polygons, area, materials, lights, bounds, warnings.
    Info {
        /// A .json scene or an .obj file.
        scene: PathBuf,
        /// Which side of each surface is its front (default: the scene's, else auto); says
        /// what it turns.
        #[arg(long, value_parser = args::orientation_names())]
        orientation: Option<radiosity::scene::Orientation>,
    },
    /// Scale the light groups of a layered bake (.glb or .ply) without solving again.
    #[command(after_help = EXIT_CODES)]
    Relight(RelightArgs),
    /// Print the JSON Schema of the scene format (for editors: "$schema" in a scene file).
    Schema,
}

/// Exit code for a failure while running.
const EXIT_FAILURE: u8 = 1;
/// Exit code for bad input or usage (clap uses it for usage errors too).
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code after Ctrl-C (128 + SIGINT, as shells report it).
const EXIT_INTERRUPTED: u8 = 130;

/// An error with the exit code it maps to.
struct Failure {
    error: anyhow::Error,
    code: u8,
}

fn bad_input(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: EXIT_BAD_INPUT,
    }
}

fn failure(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: EXIT_FAILURE,
    }
}

fn main() -> ExitCode {
    exit_on_panic();
    let cli = Cli::parse();
    if matches!(cli.command, Command::Bake(_) | Command::Render(_))
        && let Err(e) = progress::catch_ctrl_c()
    {
        eprintln!("warning: Ctrl-C will end the process without writing anything: {e}");
    }
    let result = match cli.command {
        Command::Bake(args) => run::bake(&args),
        Command::Render(args) => run::render(&args),
        Command::Info { scene, orientation } => match Scene::load(&scene) {
            Ok(scene) => info::run(scene, orientation),
            Err(e) => Err(bad_input(e)),
        },
        Command::Relight(args) => relight::run(&args),
        Command::Schema => {
            print!("{}", scene::JSON_SCHEMA);
            Ok(ExitCode::SUCCESS)
        }
    };
    result.unwrap_or_else(|f| fail(&f.error, f.code))
}

/// A panic on any thread (the main one or a worker of the pool) ends the process at once:
/// the message, no partial file (the unfinished temporaries are removed), exit code 1. Left
/// to unwind, a panic on a worker could leave the others waiting.
fn exit_on_panic() {
    std::panic::set_hook(Box::new(|info| {
        radiosity::display::remove_unfinished();
        eprintln!("error: internal error: {info}");
        std::process::exit(i32::from(EXIT_FAILURE));
    }));
}

/// Prints the whole error chain and returns the exit code.
fn fail(error: &anyhow::Error, code: u8) -> ExitCode {
    eprintln!("error: {error}");
    for cause in error.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
    ExitCode::from(code)
}

#[cfg(test)]
mod tests {
    use std::io::Write as _;
    use std::time::{Duration, Instant};

    use super::*;

    /// Set for the child process this test starts (in the test binary, not the command).
    const CHILD: &str = "RADIOSITY_TEST_PANIC_CHILD";

    #[test]
    fn a_panic_on_a_worker_ends_the_process_at_once_leaving_no_partial_file() {
        if let Some(dir) = std::env::var_os(CHILD) {
            // The child: a file being written on this thread, a panic on a pool worker.
            exit_on_panic();
            rayon::spawn(|| {
                std::thread::sleep(Duration::from_millis(300));
                panic!("deliberate test panic");
            });
            let _ =
                radiosity::display::write_atomically(&PathBuf::from(dir).join("out.bin"), |w| {
                    w.write_all(b"partial")?;
                    w.flush()?;
                    std::thread::sleep(Duration::from_secs(30));
                    Ok(())
                });
            return;
        }
        let dir = std::env::temp_dir().join(format!("radiosity-panic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let started = Instant::now();
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "tests::a_panic_on_a_worker_ends_the_process_at_once_leaving_no_partial_file",
                "--nocapture",
            ])
            .env(CHILD, &dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(started.elapsed() < Duration::from_secs(10), "{err}");
        assert_eq!(out.status.code(), Some(i32::from(EXIT_FAILURE)), "{err}");
        assert!(err.contains("error: internal error: "), "{err}");
        assert!(err.contains("deliberate test panic"), "{err}");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
