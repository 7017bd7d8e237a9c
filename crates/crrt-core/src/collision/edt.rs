//! Euclidean distance transform (Felzenszwalb & Huttenlocher), written by hand: it is a
//! short, well-known algorithm and no maintained crate offers it on a plain bool grid.

/// For every cell, the Euclidean distance in cells from its centre to the nearest
/// occupied cell's centre (0 on obstacles, `f32::INFINITY` if there are none).
///
/// Two passes, both over rows in memory order: the vertical distance to the nearest
/// occupied cell of each column (a downward and an upward sweep, in integers), then per
/// row the lower envelope of the parabolas `g(c)² + (x − c)²`.
pub fn distance_transform(width: usize, height: usize, occupied: &[bool]) -> Vec<f32> {
    const NONE: u32 = u32::MAX;
    const INF: f64 = 1e20;
    let (w, h) = (width, height);
    let mut g = vec![NONE; w * h];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            if occupied[i] {
                g[i] = 0;
            } else if r > 0 && g[i - w] != NONE {
                g[i] = g[i - w] + 1;
            }
        }
    }
    for r in (0..h.saturating_sub(1)).rev() {
        for c in 0..w {
            let i = r * w + c;
            let below = g[i + w];
            if below != NONE && below + 1 < g[i] {
                g[i] = below + 1;
            }
        }
    }
    let mut f = vec![0f64; w];
    let mut d = vec![0f64; w];
    let mut v = vec![0usize; w];
    let mut z = vec![0f64; w + 1];
    let mut out = vec![0f32; w * h];
    for r in 0..h {
        let row = &g[r * w..(r + 1) * w];
        for (fc, &gc) in f.iter_mut().zip(row) {
            *fc = if gc == NONE {
                INF
            } else {
                (gc as f64) * (gc as f64)
            };
        }
        dt1d(&f, &mut d, &mut v, &mut z);
        for (o, &dc) in out[r * w..(r + 1) * w].iter_mut().zip(d.iter()) {
            *o = if dc >= INF * 0.5 {
                f32::INFINITY
            } else {
                dc.sqrt() as f32
            };
        }
    }
    out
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
