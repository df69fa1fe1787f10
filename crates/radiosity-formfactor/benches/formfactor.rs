//! One full shot on Cornell-box-like rooms of about 1k, 10k and 100k elements for every method,
//! and raw obvhs occlusion rays per second on the same BVH, all on one thread.

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::vec3;
use radiosity_formfactor::{FormFactors, HemicubeParams, Method, MethodKind, Shooter};

/// Room area (6 faces of the unit cube plus the two boxes), to turn a count into an element size.
const ROOM_AREA: f32 = 6.0 + 0.45 + 0.81;

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let light = support::CEILING_LIGHT;
    let shooter = Shooter::new(0, &light, false).expect("light");
    for target in [1_000usize, 10_000, 100_000] {
        let scene = support::cornell_room((ROOM_AREA / target as f32).sqrt());
        let n = scene.polys.len();
        let vis = scene.visibility();
        let receivers = scene.receivers();
        let mut out = vec![0.0f32; n];

        let mut group = c.benchmark_group(format!("shot/{n}"));
        // The hemicube at its defaults (automatic eyes: 3 × 3 hemicubes for this light, after
        // one from its centre to choose), and one hemicube.
        let one_eye = Method::Hemicube(HemicubeParams {
            eyes: 1,
            ..Default::default()
        });
        let methods = MethodKind::ALL
            .map(|kind| (kind.name(), Method::new(kind)))
            .into_iter()
            .chain([("hemicube-1-eye", one_eye)]);
        for (name, method) in methods {
            let mut ff = FormFactors::new(method).expect("method");
            let report = ff
                .shoot(&vis, &shooter, &receivers, &mut out)
                .expect("shot");
            if report.n_rays > 0 {
                group.throughput(Throughput::Elements(report.n_rays));
            }
            group.bench_function(
                BenchmarkId::new(name, format!("{} rays", report.n_rays)),
                |b| {
                    pool.install(|| {
                        b.iter(|| {
                            ff.shoot(&vis, &shooter, &receivers, &mut out)
                                .expect("shot")
                        })
                    })
                },
            );
        }
        group.finish();

        // Raw occlusion rays with the same distribution: receiver centres to stratified points
        // of the light, through the same offsets.
        let n_i = shooter.normal();
        let rays: Vec<_> = (0..100_000)
            .map(|k| {
                let j = k % n;
                let (u, v) = (
                    ((k * 7919) % 1000) as f32 / 1000.0,
                    ((k * 104_729) % 997) as f32 / 997.0,
                );
                let s = vec3(0.4 + 0.2 * u, 0.4 + 0.2 * v, 0.999);
                (scene.centres[j], scene.normals[j], s)
            })
            .filter(|(p, nj, s)| nj.dot(*s - *p) > 0.0 && n_i.dot(*p - *s) > 0.0)
            .collect();
        let mut group = c.benchmark_group(format!("rays/{n}"));
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_function("occlusion", |b| {
            b.iter(|| {
                rays.iter()
                    .filter(|(p, nj, s)| vis.is_visible(*p, *nj, *s, n_i))
                    .count()
            })
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
