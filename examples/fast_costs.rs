//! Where the fast CPU backend's pose goes, on the bench rod (`axdeform bench`'s scene): the same
//! 1 M vertices laid out once, then the median of many poses of each part — the loads and stores
//! alone (each vertex's inputs read, a position written, no arithmetic), the whole kernel
//! into new buffers and into kept ones, without and with the fold measure, the span records, the same vertices scrambled (sorted by span, placed back), the normals — beside the host's copy
//! bandwidth floor. Run: `cargo run --release --example fast_costs [vertices]`.

use std::time::Instant;

use axdeform::BoundScene;
use axdeform::fast::FastDeformer;
use axdeform::rig::{LocalCriterion, parse_rig};

fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let clock = Instant::now();
            f();
            clock.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    let vertices: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1_000_000);
    let mesh = axdeform::scenes::bench_tube(vertices);
    let rig = |f: usize| parse_rig(std::path::Path::new("bench"), &axdeform::scenes::bench_rig_json(f)).unwrap();
    let scene = BoundScene::bind(rig(0), mesh.positions.clone()).unwrap();
    let fast = FastDeformer::new(&scene, &mesh.triangles).unwrap();
    let posed = rig(3);
    let (_, tables) = scene.pose(&posed).unwrap();
    let runs = 40;
    let mut into = fast.pose(&scene, &tables, None);
    let fold = Some(LocalCriterion::PrincipalNormal);
    let rows = [
        ("frames (posed tables, f64)", median_ms(runs, || drop(std::hint::black_box(scene.pose(&posed))))),
        ("span records", median_ms(runs, || drop(std::hint::black_box(axdeform::fast::spans::span_records(&tables))))),
        ("loads + stores only", median_ms(runs, || fast.loads_and_stores(&mut into.positions))),
        ("deform (new buffers)", median_ms(runs, || drop(std::hint::black_box(fast.pose(&scene, &tables, None))))),
        ("deform", median_ms(runs, || fast.pose_into(&scene, &tables, None, &mut into))),
        ("deform + fold measure", median_ms(runs, || fast.pose_into(&scene, &tables, fold, &mut into))),
    ];
    // The same vertices in a scrambled order (as a mesh from a modelling tool may hold them):
    // the layout sorts them by span and the pose places them back.
    let n = scene.bindings.len();
    let step = (n / 3..n).find(|s| gcd(*s, n) == 1).unwrap();
    let scrambled: Vec<glam::DVec3> = (0..n).map(|i| mesh.positions[i * step % n]).collect();
    let scrambled = BoundScene::bind(rig(0), scrambled).unwrap();
    let fast_scrambled = FastDeformer::new(&scrambled, &[]).unwrap();
    let mut into_scrambled = fast_scrambled.pose(&scrambled, &tables, None);
    let scrambled_ms = median_ms(runs, || fast_scrambled.pose_into(&scrambled, &tables, None, &mut into_scrambled));
    let p = fast.pose(&scene, &tables, None).positions;
    let rows_n = [
        ("deform, vertices scrambled", scrambled_ms),
        ("normals", median_ms(runs, || drop(std::hint::black_box(fast.normals(&p))))),
    ];
    println!("{} vertices, {} threads", scene.bindings.len(), rayon::current_num_threads());
    for (name, ms) in rows.iter().chain(&rows_n) {
        println!("{name:<28} {ms:>8.2} ms  {:>6.1} ns/vertex", ms * 1e6 / scene.bindings.len() as f64);
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}
