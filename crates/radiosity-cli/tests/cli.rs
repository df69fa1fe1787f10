//! End-to-end tests of the `radiosity` binary: every command, its help, and its error paths.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn radiosity(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radiosity"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_describes_every_shipped_scene() {
    for (scene, needles) in [
        (
            "scenes/cornell_box.json",
            &[
                "8 object(s), 17 polygon(s)",
                "tall_block",
                "emission (17.0000, 12.0000, 4.0000)",
                "warnings   0",
            ][..],
        ),
        ("scenes/cornell_box.obj", &["8 object(s)", "light"][..]),
        (
            "scenes/furnace.json",
            &["1 object(s), 6 polygon(s)", "total area 6.000000e0"][..],
        ),
        (
            "scenes/lamp_room.json",
            &[
                "lamp",
                "point at (2.0000, 1.6000, 2.5000)",
                "reading_spot",
                "spot at",
            ][..],
        ),
    ] {
        let o = radiosity(&["info", scene]);
        assert!(o.status.success(), "{scene}: {}", stderr(&o));
        let out = stdout(&o);
        for n in needles {
            assert!(out.contains(n), "{scene}: missing {n:?} in\n{out}");
        }
    }
}

#[test]
fn bad_input_exits_2_with_the_file_named() {
    let o = radiosity(&["info", "scenes/does_not_exist.json"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.starts_with("error: cannot read scenes/does_not_exist.json"),
        "{err}"
    );
    let o = radiosity(&["info", "scenes"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    let o = radiosity(&["info", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown scene format"));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(radiosity(&[]).status.code(), Some(2));
    assert_eq!(radiosity(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(radiosity(&["info"]).status.code(), Some(2));
}

#[test]
fn help_and_version_work_for_every_command() {
    let o = radiosity(&["--version"]);
    assert!(o.status.success());
    assert!(stdout(&o).starts_with(&format!("radiosity {}", env!("CARGO_PKG_VERSION"))));
    for args in [
        &["--help"][..],
        &["info", "--help"],
        &["schema", "--help"],
        &["help", "info"],
    ] {
        let o = radiosity(args);
        assert!(o.status.success(), "{args:?}");
        assert!(stdout(&o).contains("Usage: radiosity"), "{args:?}");
    }
}

#[test]
fn schema_prints_the_json_schema() {
    let o = radiosity(&["schema"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    assert_eq!(v["title"], "radiosity scene");
    assert_eq!(v["$schema"], "https://json-schema.org/draft/2020-12/schema");
}
