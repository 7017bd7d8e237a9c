//! The collision checker (rectangles in a BVH, closed-form narrow phase) agrees with a
//! brute-force check over every occupied cell, on random maps and 1-cell walls.

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::map::GridMap;
use crrt_core::rng::Rng64;
use crrt_suite::capsule_clear;

fn random_map(rng: &mut Rng64, w: usize, h: usize, density: f64, res: f64) -> GridMap {
    let occ = (0..w * h).map(|_| rng.uniform() < density).collect();
    GridMap::new(
        w,
        h,
        res,
        [rng.range(-50.0, 50.0), rng.range(-50.0, 50.0)],
        occ,
    )
    .unwrap()
}

#[test]
fn checker_agrees_with_brute_force_on_random_maps() {
    let mut rng = Rng64::new(11);
    let mut disagreements = 0;
    let mut collisions = 0;
    for k in 0..30 {
        let res = [1.0, 2.5, 0.7][k % 3];
        let map = random_map(&mut rng, 24 + k, 20 + k / 2, [0.02, 0.08, 0.2][k % 3], res);
        let checker = CollisionChecker::new(&map);
        let (lo, hi) = map.bounds();
        for _ in 0..150 {
            let a = v2(
                rng.range(lo.x - 2.0, hi.x + 2.0),
                rng.range(lo.y - 2.0, hi.y + 2.0),
            );
            let b = if rng.uniform() < 0.1 {
                a
            } else {
                v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y))
            };
            let r = [0.0, 0.3, 1.0, 3.0][(rng.next_u64() % 4) as usize] * res;
            let want = capsule_clear(&map, a, b, r);
            let got = checker.segment_free(a, b, r);
            collisions += (!want) as usize;
            if got != want {
                disagreements += 1;
                eprintln!("map {k}: a={a:?} b={b:?} r={r} brute={want} checker={got}");
            }
        }
    }
    assert_eq!(disagreements, 0);
    assert!(
        collisions > 100,
        "the test must exercise colliding cases too ({collisions})"
    );
}

#[test]
fn one_cell_walls_block_segments_at_every_angle() {
    // A one-cell-thick wall through the middle of the map, as a straight line at many
    // angles (rasterised by cell centres), crossed by segments at many angles.
    let n = 61;
    for wall_deg in (0..180).step_by(7) {
        let t = (wall_deg as f64).to_radians();
        let (c, s) = (t.cos(), t.sin());
        let mut occ = vec![false; n * n];
        for row in 0..n {
            for col in 0..n {
                let p = v2(col as f64 + 0.5 - 30.5, (n - 1 - row) as f64 + 0.5 - 30.5);
                // distance of the cell centre from the wall line through the centre
                if (-s * p.x + c * p.y).abs() <= 0.5 {
                    occ[row * n + col] = true;
                }
            }
        }
        let map = GridMap::new(n, n, 1.0, [0.0, 0.0], occ).unwrap();
        let checker = CollisionChecker::new(&map);
        for seg_deg in (0..360).step_by(11) {
            let u = (seg_deg as f64).to_radians();
            let dir = v2(u.cos(), u.sin());
            let centre = v2(30.5, 30.5);
            let (a, b) = (centre - dir * 25.0, centre + dir * 25.0);
            let want = capsule_clear(&map, a, b, 0.0);
            assert_eq!(
                checker.segment_free(a, b, 0.0),
                want,
                "wall {wall_deg}°, segment {seg_deg}°"
            );
            // A segment through the centre always crosses the wall unless nearly parallel
            // to it and inside it — either way it touches the wall's cells.
            assert!(!want, "wall {wall_deg}°, segment {seg_deg}° must collide");
        }
    }
}

#[test]
fn capsules_near_obstacle_corners() {
    let mut occ = vec![false; 40 * 40];
    occ[20 * 40 + 20] = true;
    let map = GridMap::new(40, 40, 1.0, [0.0, 0.0], occ).unwrap();
    let checker = CollisionChecker::new(&map);
    // The cell spans x in [20, 21], y in [19, 20]; its corner (21, 20).
    let corner = v2(21.0, 20.0);
    let d = v2(1.0, 1.0).normalize();
    let a = corner + d * 5.0 + v2(-1.0, 1.0).normalize() * 10.0;
    let b = corner + d * 5.0 - v2(-1.0, 1.0).normalize() * 10.0;
    assert!(checker.segment_free(a, b, 4.99));
    assert!(!checker.segment_free(a, b, 5.01));
    assert_eq!(
        checker.segment_free(a, b, 4.99),
        capsule_clear(&map, a, b, 4.99)
    );
}
