//! Bench binary: meshes the Cornell box into about 1,000,000 elements and prints time and
//! bytes per element (targets: under 1 s, under 200 bytes per element). Run with
//! `cargo bench -p radiosity-mesh --bench mesh`.

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::{Duration, Instant};

use radiosity_mesh::{ElementId, Mesher};
use radiosity_scene::MeshSettings;

/// Peak resident set size of this process, bytes (Linux `VmHWM`), if readable.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn main() {
    let target = 1_000_000;
    let scene = support::cornell_box(MeshSettings {
        elements: Some(target),
        ..Default::default()
    });
    let rss_before = peak_rss();

    let start = Instant::now();
    let mesher = Mesher::new(&scene, &scene.mesh).expect("welds");
    let sizes = mesher.resolve_sizes().expect("sizes");
    let resolve = start.elapsed();

    let runs = 5;
    let mut build_times = Vec::new();
    let mut mesh = None;
    for _ in 0..runs {
        // Free the previous mesh first, so the peak RSS is that of one mesh being built.
        drop(mesh.take());
        let start = Instant::now();
        let m = mesher.build(&sizes).expect("meshes");
        build_times.push(start.elapsed());
        mesh = Some(m);
    }
    let mut mesh = mesh.expect("at least one run");
    let rss_after = peak_rss();
    let n = mesh.n_elements();
    let (n_patches, n_vertices) = (mesh.n_patches(), mesh.n_vertices());

    let start = Instant::now();
    let display = mesh.display();
    let display_time = start.elapsed();

    let start = Instant::now();
    let picks: Vec<ElementId> = mesh.leaves().iter().copied().step_by(100).collect();
    mesh.refine(&picks).expect("refines");
    let refine_time = start.elapsed();
    let start = Instant::now();
    let refined_display = mesh.display();
    let refined_display_time = start.elapsed();

    let start = Instant::now();
    mesh.validate().expect("valid");
    let validate_time = start.elapsed();

    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "radiosity-mesh bench: Cornell box, elements: Some({target}), {threads} hardware threads"
    );
    println!("| measure | value |");
    println!("| --- | --- |");
    println!("| elements / patches / vertices | {n} / {n_patches} / {n_vertices} |");
    println!(
        "| sizes (patch, element) | {:.3} mm, {:.3} mm |",
        sizes.patch_size, sizes.element_size
    );
    println!(
        "| weld + resolve sizes | {:.1} ms |",
        resolve.as_secs_f64() * 1e3
    );
    println!(
        "| build, median of {runs} (min) | {:.1} ms ({:.1} ms) |",
        median(build_times.clone()).as_secs_f64() * 1e3,
        build_times.iter().min().expect("runs").as_secs_f64() * 1e3
    );
    println!(
        "| build per element | {:.0} ns |",
        median(build_times).as_secs_f64() * 1e9 / n as f64
    );
    println!(
        "| estimated before meshing | {:.1} bytes/element |",
        mesher.estimate(&sizes).bytes as f64 / n as f64
    );
    let fresh = mesher.build(&sizes).expect("meshes");
    println!(
        "| retained heap | {:.1} bytes/element ({:.1} MB) |",
        fresh.heap_bytes() as f64 / n as f64,
        fresh.heap_bytes() as f64 / 1e6
    );
    if let (Some(a), Some(b)) = (rss_before, rss_after) {
        println!(
            "| peak RSS growth while building | {:.1} bytes/element |",
            (b.saturating_sub(a)) as f64 / n as f64
        );
    }
    println!(
        "| display triangulation | {:.1} ms, {} triangles |",
        display_time.as_secs_f64() * 1e3,
        display.triangles.len()
    );
    println!(
        "| refine every 100th leaf ({} splits) | {:.1} ms |",
        picks.len(),
        refine_time.as_secs_f64() * 1e3
    );
    println!(
        "| display after refinement | {:.1} ms, {} triangles |",
        refined_display_time.as_secs_f64() * 1e3,
        refined_display.triangles.len()
    );
    println!(
        "| validate (after refinement) | {:.1} ms |",
        validate_time.as_secs_f64() * 1e3
    );
}
