//! The Cornell box (`scenes/cornell_box.json`) against an independent path tracer: Mitsuba 3's
//! per-object radiosity, radiance at 50 surface points and a 256×256 render
//! (`tests/data/reference/cornell_box`, made by `tools/reference/reference.py`).
//!
//! One test per form-factor method, each one solve at the scene's default settings (10,398
//! elements): about 1 s with the hemicube, 15 s with analytic and 45 s with ray-cast in
//! release on two cores. The objects' tolerances are what each method achieves plus at least
//! three of the reference's standard errors, never looser than the 2%; every point,
//! on the blocks too, is held to the 5%, and the render to 3% (the 5%).

mod support;

use radiosity::scene::FormFactorMethod;
use support::reference as refs;

/// Objects on the blocks, whose points' errors are reported apart.
const BLOCKS: [&str; 2] = ["short_block", "tall_block"];

struct Tolerances {
    /// Largest |relative error| per channel of a per-object mean.
    objects: f64,
    /// Largest |relative error| per channel at a reference point, compared with the leaf that
    /// contains it. The points were chosen smooth over 2.5% of the scene's diagonal, about one
    /// default element.
    points: f64,
    /// Relative RMSE of our render against the reference image.
    render: f64,
}

/// The hemicube's tolerances (see `cornell_hemicube_matches_path_tracer`).
const HEMICUBE: Tolerances = Tolerances {
    objects: 0.005,
    points: 0.05,
    render: 0.03,
};

fn check(method: FormFactorMethod, tol: &Tolerances) {
    check_file("scenes/cornell_box.json", method, tol);
}

fn check_file(path: &str, method: FormFactorMethod, tol: &Tolerances) {
    let reference = refs::reference("cornell_box");
    let scene = refs::scene(path, method, None);
    let mut solver = refs::solver(&scene);
    refs::run(&mut solver);
    let what = format!("{} with {} leaves", method.name(), solver.leaves().len());

    let rows = refs::compare_objects(&scene, &solver, &reference);
    let table = refs::describe(&rows);
    eprintln!("{what}:\n{table}");
    for (name, _, _, err, se) in &rows {
        // Each tolerance keeps three standard errors of the reference beyond what we achieve.
        assert!(
            tol.objects >= 3.0 * se.max_element(),
            "{what}: tolerance below 3 standard errors for {name}"
        );
        assert!(
            err.abs().max_element() <= tol.objects,
            "{what}: {name} off by more than {}%:\n{table}",
            tol.objects * 100.0
        );
    }

    let points = refs::compare_points(&scene, &solver, &reference);
    let worst = |on_blocks: bool| {
        points
            .iter()
            .zip(&reference.points)
            .filter(|(_, p)| BLOCKS.contains(&p.object.as_str()) == on_blocks)
            .map(|((_, _, err), _)| err.abs().max_element())
            .fold(0.0, f64::max)
    };
    let on_blocks: Vec<f64> = points
        .iter()
        .zip(&reference.points)
        .filter(|(_, p)| BLOCKS.contains(&p.object.as_str()))
        .map(|((_, _, err), _)| err.element_sum() / 3.0)
        .collect();
    eprintln!(
        "{what}: points off the blocks within {:.2}%, on the blocks within {:.2}% (mean {:+.2}%)",
        worst(false) * 100.0,
        worst(true) * 100.0,
        on_blocks.iter().sum::<f64>() / on_blocks.len() as f64 * 100.0
    );
    for ((r, ours, err), p) in points.iter().zip(&reference.points) {
        let se = (p.standard_error / p.radiance).max_element();
        assert!(
            err.abs().max_element() <= tol.points,
            "{what}: point on {} at {} has L = {ours:.4} against {r:.4} (± {:.2}%)",
            p.object,
            p.position,
            se * 100.0
        );
    }

    let image = refs::render(&scene, &solver, &reference);
    let rmse = refs::relative_rmse(&image, &reference.image);
    eprintln!("{what}: render relative RMSE {:.2}%", rmse * 100.0);
    assert!(
        rmse <= tol.render,
        "{what}: render relative RMSE {:.2}% (reference noise {:.2}%)",
        rmse * 100.0,
        reference.image_noise * 100.0
    );
}

/// Achieved: objects within 0.17% (green wall, green), points off the blocks within 3.18%, on
/// the blocks within 4.07% (1.2% low on average), render 1.77%. (One eye per shooter puts
/// each leaf twice as far from the analytic method's solve: see
/// `cornell_hemicube_leaves_match_the_analytic_solve`. The lights' patches render 2 × 2
/// hemicubes each.)
///
/// The worst point, on the short block's side facing the tall one, read 6.3% low while a
/// floor patch under both blocks' corners took the convex hull of its buried leaves, most
/// of its open part between them, for the part that emits nothing (the point lost 43% of that
/// patch's light); with one hull per block 4.9%, and with the buried leaves themselves
/// (merged into convex pieces, no hull over a staircase of leaves) 4.1%.
///
/// Receivers whose plane cuts a shooter with the eye behind it (a block's side over a floor
/// patch beside it) take their value from rays: the z-buffer saw only the block from there,
/// and the blocks read 0.6% low, their points 2.6% low on average (worst 8.9%).
///
/// Floor patches that straddle a block's footprint shoot their open part's radiosity from an
/// eye in that part, over the polygon's exact form factors less the buried part's: before,
/// they averaged it over the part under the block, and the blocks read 2.5% low.
#[test]
fn cornell_hemicube_matches_path_tracer() {
    check(FormFactorMethod::Hemicube, &HEMICUBE);
}

/// The same box written as 32 triangles (`scenes/cornell_box_triangles.json`, each quad split
/// along its shorter diagonal, as exporters write it) is meshed as its quads and held to the
/// same tolerances as the 16-quad file. Achieved: objects within 0.21% (green wall, green),
/// points off the blocks within 3.43%, on the blocks within 4.08%, render 1.77%.
#[test]
fn cornell_as_triangles_matches_path_tracer() {
    check_file(
        "scenes/cornell_box_triangles.json",
        FormFactorMethod::Hemicube,
        &HEMICUBE,
    );
}

/// Analytic (Lambert's contour formula, 25 visibility rays). Achieved: objects within 0.89%
/// (ceiling, blue), points off the blocks within 4.70% (a floor point behind the tall block,
/// ± 0.19%), on the blocks within 3.17% (1.5% low on average), render 1.77%.
///
/// The blocks read 4.2% and 2.5% low while patches straddling a block's footprint shot their
/// mean radiosity, part of it into the block's closed interior; they shoot their open part's
/// now, as with the hemicube.
#[test]
fn cornell_analytic_matches_path_tracer() {
    check(
        FormFactorMethod::Analytic,
        &Tolerances {
            objects: 0.012,
            points: 0.05,
            render: 0.03,
        },
    );
}

/// Ray-cast. Achieved: objects within 0.68% (ceiling, blue), points off the blocks within
/// 4.03%, on the blocks within 3.60% (1.8% low on average), render 1.77%.
///
/// At 1,500 elements and with patches straddling the blocks' footprints shooting their mean,
/// the blocks read up to 6.7% low and the walls 3% low; at the default mesh, with the open
/// part's radiosity, all within 0.8%.
#[test]
fn cornell_raycast_matches_path_tracer() {
    check(
        FormFactorMethod::Raycast,
        &Tolerances {
            objects: 0.011,
            points: 0.05,
            render: 0.03,
        },
    );
}

/// Per-leaf values of one mesh (the Cornell box at 2,500 elements) solved by the hemicube
/// against the analytic method's `accurate` preset (exact form factors, 64 visibility rays
/// per receiver; checked against closed forms in radiosity-formfactor), over the leaves that
/// are lit (a twentieth of the mean and up, not buried under a block). The hemicube at its
/// defaults: median 1.2%, 90th percentile 3.6%. With one eye per shooter, the lights' shadows
/// are a point light's: 8.9% at the 90th percentile (at 10k elements, 3.5% against 1.7%).
#[test]
fn cornell_hemicube_leaves_match_the_analytic_solve() {
    use radiosity::formfactor::{HemicubeParams, Method, MethodKind};
    let scene = refs::scene(
        "scenes/cornell_box.json",
        FormFactorMethod::Hemicube,
        Some(2500),
    );
    let solve = |method: Method| {
        let mesh = radiosity::mesh::Mesh::from_scene_with(&scene, &scene.mesh).unwrap();
        let mut options = radiosity::solve::SolverOptions::from_scene(&scene);
        options.method = method;
        let mut solver = radiosity::solve::Solver::new(&scene, mesh, options).unwrap();
        refs::run(&mut solver);
        let areas: Vec<f64> = solver
            .leaves()
            .iter()
            .map(|&e| solver.mesh().element_areas()[e.index()] as f64)
            .collect();
        (solver.radiosity_with_ambient(), areas)
    };
    let (oracle, areas) = solve(Method::high(MethodKind::Analytic));
    let total = |b: &glam::DVec3| b.element_sum();
    let mean = oracle
        .iter()
        .zip(&areas)
        .map(|(b, a)| total(b) * a)
        .sum::<f64>()
        / areas.iter().sum::<f64>();
    let percentiles = |method: Method| {
        let (ours, _) = solve(method);
        let mut errors: Vec<f64> = ours
            .iter()
            .zip(&oracle)
            .filter(|(_, o)| total(o) >= 0.05 * mean && total(o) <= 10.0 * mean)
            .map(|(b, o)| (total(b) / total(o) - 1.0).abs())
            .collect();
        errors.sort_by(f64::total_cmp);
        let at = |q: f64| errors[((errors.len() - 1) as f64 * q) as usize];
        (at(0.5), at(0.9))
    };
    let (median, p90) = percentiles(Method::new(MethodKind::Hemicube));
    let one_eye = Method::Hemicube(HemicubeParams {
        eyes: 1,
        ..Default::default()
    });
    let (_, p90_one_eye) = percentiles(one_eye);
    eprintln!(
        "hemicube against analytic (accurate), 2,500 elements: median {:.2}%, p90 {:.2}% \
         (one eye: p90 {:.2}%)",
        100.0 * median,
        100.0 * p90,
        100.0 * p90_one_eye
    );
    assert!(median < 0.025 && p90 < 0.05, "median {median}, p90 {p90}");
    assert!(p90_one_eye > p90, "one eye {p90_one_eye} against {p90}");
}
