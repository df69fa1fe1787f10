//! Solver benchmark: time to 1e-3 unshot, shots per second and memory per element for the
//! Cornell box at about 1k, 10k and 100k elements, for each form-factor method.
//!
//! `cargo bench -p radiosity-solve --bench solve [-- COUNTS… METHODS…]` prints a table. Ray-based methods at large
//! element counts are capped at a number of shots and their time to converge extrapolated
//! from the shot rate and the hemicube's shot count (marked `~`). Memory is measured by a
//! counting allocator: the heap the solver holds at the end, and the peak while building and
//! solving (BVH construction is the peak), per leaf element.
// The counting allocator is the one unsafe thing in the workspace: it forwards to `System`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use radiosity_formfactor::{Method, MethodKind};
use radiosity_mesh::Mesh;
use radiosity_scene::{MeshSettings, Scene};
use radiosity_solve::{Solver, SolverOptions, StopReason};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged and only counts bytes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn main() {
    let scene =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_box.json"))
            .expect("the Cornell box loads");
    let sizes: Vec<u32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    // Method names among the arguments pick the methods (all three by default).
    let picked: Vec<MethodKind> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1_000, 10_000, 100_000]
    } else {
        sizes
    };
    println!(
        "| elements | patches | method | shots | time to 1e-3 | shots/s | ms/shot | rays | heap B/element | peak heap B/element |"
    );
    println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &sizes {
        let mut hemicube_shots = None;
        for kind in [
            MethodKind::Hemicube,
            MethodKind::Raycast,
            MethodKind::Analytic,
        ] {
            if !picked.is_empty() && !picked.contains(&kind) {
                continue;
            }
            let base = CURRENT.load(Ordering::Relaxed);
            PEAK.store(base, Ordering::Relaxed);
            let settings = MeshSettings {
                elements: Some(n),
                ..MeshSettings::default()
            };
            let mesh = Mesh::from_scene_with(&scene, &settings).expect("meshes");
            let mut options = SolverOptions::from_scene(&scene);
            options.method = Method::new(kind);
            // Ray methods at large counts: a sample of shots, extrapolated.
            let cap = match (kind, n) {
                (MethodKind::Hemicube, _) => None,
                (_, n) if n >= 50_000 => Some(10),
                (_, n) if n >= 5_000 => Some(60),
                _ => None,
            };
            options.stop.max_shots = cap;
            let start = Instant::now();
            let mut solver = Solver::new(&scene, mesh, options).expect("solver");
            let reason = solver.run(|_| ControlFlow::Continue(())).expect("runs");
            let seconds = start.elapsed().as_secs_f64();
            let shots = solver.shots();
            let rate = shots as f64 / solver.elapsed().as_secs_f64();
            let leaves = solver.leaves().len();
            let peak = PEAK.load(Ordering::Relaxed) - base;
            let retained = CURRENT.load(Ordering::Relaxed) - base;
            let time = match reason {
                StopReason::Converged => {
                    if kind == MethodKind::Hemicube {
                        hemicube_shots = Some(shots);
                    }
                    format!("{seconds:.2} s")
                }
                _ => match hemicube_shots {
                    Some(h) => format!("~{:.0} s", h as f64 / rate),
                    None => "n/a".to_owned(),
                },
            };
            println!(
                "| {leaves} | {} | {} | {shots} | {time} | {rate:.1} | {:.2} | {} | {:.0} | {:.0} |",
                solver.mesh().n_patches(),
                kind.name(),
                1000.0 / rate,
                solver.rays(),
                retained as f64 / leaves as f64,
                peak as f64 / leaves as f64
            );
            drop(solver);
        }
    }
}
