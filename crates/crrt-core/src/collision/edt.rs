//! Euclidean distance transform (Felzenszwalb & Huttenlocher), written by hand: it is a
//! short, well-known algorithm and no maintained crate offers it on a plain bool grid.

/// For every cell, the Euclidean distance in cells from its centre to the nearest
/// occupied cell's centre (0 on obstacles, `f32::INFINITY` if there are none).
pub fn distance_transform(width: usize, height: usize, occupied: &[bool]) -> Vec<f32> {
    // Squared distances are stored as f32 between the passes; the parabola
    // intersections are computed in f64, where q² stays exact for any map size.
    const INF: f32 = 1e20;
    let mut grid: Vec<f32> = occupied
        .iter()
        .map(|&o| if o { 0.0 } else { INF })
        .collect();
    let n = width.max(height);
    let mut f = vec![0f64; n];
    let mut d = vec![0f64; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0f64; n + 1];
    // columns
    for c in 0..width {
        for r in 0..height {
            f[r] = grid[r * width + c] as f64;
        }
        dt1d(&f[..height], &mut d[..height], &mut v, &mut z);
        for r in 0..height {
            grid[r * width + c] = d[r] as f32;
        }
    }
    // rows
    for r in 0..height {
        let row = &mut grid[r * width..(r + 1) * width];
        for (fc, &g) in f.iter_mut().zip(row.iter()) {
            *fc = g as f64;
        }
        dt1d(&f[..width], &mut d[..width], &mut v, &mut z);
        for (g, &dc) in row.iter_mut().zip(d.iter()) {
            *g = dc as f32;
        }
    }
    for g in grid.iter_mut() {
        *g = if *g >= INF * 0.5 {
            f32::INFINITY
        } else {
            g.sqrt()
        };
    }
    grid
}

/// 1D squared distance transform of sampled function `f` into `d`.
fn dt1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s =
                ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
            } else if s <= z[k] {
                // k == 0 and s <= -inf cannot happen; keep the parabola.
                break;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f64 - p as f64;
        *dq = dx * dx + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let (w, h) = (23, 17);
        let mut s = 7u64;
        let occ: Vec<bool> = (0..w * h)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                (s >> 40).is_multiple_of(29)
            })
            .collect();
        let dt = distance_transform(w, h, &occ);
        for r in 0..h {
            for c in 0..w {
                let mut best = f32::INFINITY;
                for rr in 0..h {
                    for cc in 0..w {
                        if occ[rr * w + cc] {
                            let d = (((r as f32 - rr as f32).powi(2))
                                + ((c as f32 - cc as f32).powi(2)))
                            .sqrt();
                            best = best.min(d);
                        }
                    }
                }
                assert!(
                    (dt[r * w + c] - best).abs() < 1e-3
                        || (best.is_infinite() && dt[r * w + c].is_infinite())
                );
            }
        }
    }
}
