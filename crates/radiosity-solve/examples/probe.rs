use glam::DVec3;
use std::ops::ControlFlow;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut scene = radiosity_scene::Scene::load(&path).unwrap();
    if let Some(n) = std::env::args().nth(2) {
        scene.mesh.elements = Some(n.parse().unwrap());
    }
    if let Some(m) = std::env::args().nth(3) {
        scene.solver.form_factors = radiosity_scene::FormFactorMethod::from_name(&m).unwrap();
    }
    if let Some(p) = std::env::args().nth(4) {
        let p: f32 = p.parse().unwrap();
        let sizes = radiosity_mesh::MeshSizes::resolve(&scene, &scene.mesh).unwrap();
        scene.mesh.patch_size = Some(p);
        scene.mesh.element_size = Some(sizes.element_size);
        scene.mesh.elements = None;
    }
    if std::env::var("OS0").is_ok() {
        scene.solver.overshoot = false;
    }
    let t = std::time::Instant::now();
    let mut s = radiosity_solve::Solver::from_scene(&scene).unwrap();
    println!(
        "setup {:?} leaves {} patches {}",
        t.elapsed(),
        s.leaves().len(),
        s.mesh().n_patches()
    );
    let r = s
        .run(|r| {
            if r.shots % 200 == 0 {
                println!("{} {:.5} {:?}", r.shots, r.unshot_fraction, r.elapsed);
            }
            if r.shots > 20000 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    let e = s.energy();
    println!(
        "{r:?} shots {} t {:?} imbalance {:e} escaped {:?} emitted {:?}",
        s.shots(),
        s.elapsed(),
        e.imbalance(),
        e.escaped,
        e.emitted
    );
    let b = s.radiosity();
    let (mn, mx) = b
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, c), v| (a.min(v.x), c.max(v.x)));
    let objs = s.mesh().element_object();
    let mut per = vec![(DVec3::ZERO, 0.0f64); scene.objects.len()];
    for (k, e) in s.leaves().iter().enumerate() {
        let a = s.mesh().element_areas()[e.index()] as f64;
        per[objs[e.index()] as usize].0 += b[k] * a;
        per[objs[e.index()] as usize].1 += a;
    }
    for (o, (sum, a)) in scene.objects.iter().zip(&per) {
        println!(
            "  {:12} {:?}",
            o.name,
            (*sum / *a)
                .to_array()
                .map(|x| (x * 1000.0).round() / 1000.0)
        );
    }
    let mean: f64 = b
        .iter()
        .zip(s.leaves())
        .map(|(v, e)| v.x * s.mesh().element_areas()[e.index()] as f64)
        .sum::<f64>()
        / s.leaves()
            .iter()
            .map(|e| s.mesh().element_areas()[e.index()] as f64)
            .sum::<f64>();
    println!(
        "B.x min {mn} max {mx} mean {mean}  2pi={}",
        2.0 * std::f64::consts::PI
    );
}
