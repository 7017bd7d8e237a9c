//! Euclidean distance transform (Felzenszwalb & Huttenlocher), written by hand: it is a
//! short, well-known algorithm and no maintained crate offers it on a plain bool grid.

use rayon::prelude::*;

/// Rows per task of the row pass (the rows are independent).
const ROWS_PER_TASK: usize = 32;

/// For every cell, the Euclidean distance in cells from its centre to the nearest
/// occupied cell's centre (0 on obstacles, `f32::INFINITY` if there are none).
///
/// Two passes, both over rows in memory order: the vertical distance to the nearest
/// occupied cell of each column (a downward and an upward sweep, in integers), then per
/// row the lower envelope of the parabolas `g(c)² + (x − c)²` (in integers too, so each
/// distance is the square root of an exact integer). The row pass runs on rayon's
/// threads, blocks of rows at a time; the values do not depend on how many.
pub fn distance_transform(width: usize, height: usize, occupied: &[bool]) -> Vec<f32> {
    let (w, h) = (width, height);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let g = column_distances(w, h, occupied);
    let mut out = vec![0f32; w * h];
    let block = w * ROWS_PER_TASK;
    out.par_chunks_mut(block)
        .zip(g.par_chunks(block))
        .for_each(|(out, g)| {
            let mut envelope = Envelope::new(w);
            for (row, cells) in g.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
                envelope.fill_row(row, cells);
            }
        });
    out
}

/// No occupied cell in the column (above or below).
const NONE: u32 = u32::MAX;

/// Per cell, the number of cells to the nearest occupied cell of its column
/// ([`NONE`] if there is none): a downward sweep, then an upward one, each a row at a
/// time (`NONE` saturates, so it stays `NONE`).
fn column_distances(w: usize, h: usize, occupied: &[bool]) -> Vec<u32> {
    let mut g = vec![NONE; w * h];
    for (gc, &o) in g[..w].iter_mut().zip(&occupied[..w]) {
        *gc = if o { 0 } else { NONE };
    }
    for r in 1..h {
        let (above, rest) = g.split_at_mut(r * w);
        let above = &above[(r - 1) * w..];
        let occupied = &occupied[r * w..(r + 1) * w];
        for ((gc, &a), &o) in rest[..w].iter_mut().zip(above).zip(occupied) {
            *gc = if o { 0 } else { a.saturating_add(1) };
        }
    }
    for r in (0..h - 1).rev() {
        let (head, below) = g.split_at_mut((r + 1) * w);
        for (gc, &b) in head[r * w..].iter_mut().zip(&below[..w]) {
            *gc = (*gc).min(b.saturating_add(1));
        }
    }
    g
}

/// The lower envelope of the parabolas `(x − c)² + f` of one row (the 1D transform of
/// Felzenszwalb & Huttenlocher) with the breakpoints kept as exact fractions: every
/// value is an integer (`dx² + g²`, below 2^62 for rows and columns of fewer than 2^20
/// cells), so the distances equal those of any exact transform. Buffers for one row
/// of `w` cells, reused row after row.
struct Envelope {
    /// Column of each parabola on the envelope.
    c: Vec<i64>,
    /// `f + c²` of each: the intersection's numerator is a difference of two of them.
    key: Vec<i64>,
    /// Where parabola k takes over from parabola k − 1: at x > `num[k] / den[k]`
    /// (den > 0; k = 0 unused).
    num: Vec<i64>,
    den: Vec<i64>,
    /// Each cell's squared distance, before the square roots.
    squared: Vec<f64>,
}

impl Envelope {
    fn new(w: usize) -> Self {
        Envelope {
            c: vec![0; w],
            key: vec![0; w],
            num: vec![0; w],
            den: vec![1; w],
            squared: vec![0.0; w],
        }
    }

    /// The distances of the row whose column distances are `g` into `out`.
    fn fill_row(&mut self, g: &[u32], out: &mut [f32]) {
        let w = g.len();
        let (c, key) = (&mut self.c[..w], &mut self.key[..w]);
        let (num, den) = (&mut self.num[..w], &mut self.den[..w]);
        let mut finite = g.iter().enumerate().filter(|&(_, &gc)| gc != NONE);
        let Some((q0, &g0)) = finite.next() else {
            out.fill(f32::INFINITY);
            return;
        };
        let q0 = q0 as i64;
        (c[0], key[0]) = (q0, g0 as i64 * g0 as i64 + q0 * q0);
        let mut n = 1;
        for (q, &gq) in finite {
            let q = q as i64;
            let kq = gq as i64 * gq as i64 + q * q;
            loop {
                // Where (x − q)² + fq meets the last parabola; that one is hidden if
                // q takes over before it does.
                let k = n - 1;
                let (sn, sd) = (kq - key[k], 2 * (q - c[k]));
                if k > 0 && sn * den[k] <= num[k] * sd {
                    n = k;
                } else {
                    (num[n], den[n]) = (sn, sd);
                    break;
                }
            }
            (c[n], key[n]) = (q, kq);
            n += 1;
        }
        let mut k = 0;
        for (x, d) in self.squared[..w].iter_mut().enumerate() {
            let x = x as i64;
            // Move on while the next parabola takes over before x.
            while k + 1 < n && num[k + 1] < x * den[k + 1] {
                k += 1;
            }
            *d = ((x - c[k]) * (x - c[k]) + key[k] - c[k] * c[k]) as f64;
        }
        for (o, &d) in out.iter_mut().zip(&self.squared[..w]) {
            *o = d.sqrt() as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The transform as it was before the integer envelope (the row pass in f64 with
    /// divisions), to compare with bit for bit.
    fn reference(w: usize, h: usize, occupied: &[bool]) -> Vec<f32> {
        const NONE: u32 = u32::MAX;
        const INF: f64 = 1e20;
        // Per column, the cells since the last occupied one, down and then up.
        let mut g = vec![NONE; w * h];
        let step = |run: u32, i: usize| match (occupied[i], run) {
            (true, _) => 0,
            (false, NONE) => NONE,
            (false, n) => n + 1,
        };
        for c in 0..w {
            let mut run = NONE;
            for r in 0..h {
                run = step(run, r * w + c);
                g[r * w + c] = run;
            }
            run = NONE;
            for r in (0..h).rev() {
                run = step(run, r * w + c);
                g[r * w + c] = g[r * w + c].min(run);
            }
        }
        let mut out = vec![0f32; w * h];
        let (mut v, mut z) = (vec![0usize; w], vec![0f64; w + 1]);
        for r in 0..h {
            let f: Vec<f64> = g[r * w..(r + 1) * w]
                .iter()
                .map(|&x| {
                    if x == NONE {
                        INF
                    } else {
                        (x as f64) * (x as f64)
                    }
                })
                .collect();
            let mut k = 0usize;
            v[0] = 0;
            z[0] = f64::NEG_INFINITY;
            z[1] = f64::INFINITY;
            for q in 1..w {
                loop {
                    let p = v[k];
                    let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64))
                        / (2.0 * (q as f64 - p as f64));
                    if s <= z[k] && k > 0 {
                        k -= 1;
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
            for q in 0..w {
                while z[k + 1] < q as f64 {
                    k += 1;
                }
                let p = v[k];
                let d = (q as f64 - p as f64).powi(2) + f[p];
                out[r * w + q] = if d >= INF * 0.5 {
                    f32::INFINITY
                } else {
                    d.sqrt() as f32
                };
            }
        }
        out
    }

    #[test]
    fn equals_the_float_transform_bit_for_bit() {
        let mut rng = crate::rng::Rng64::new(11);
        // Sparse and dense grids, thin and wide ones, grids with empty rows and
        // columns, one with no obstacle at all.
        for (w, h, per_mille) in [
            (1, 1, 500),
            (1, 40, 100),
            (40, 1, 100),
            (64, 48, 0),
            (64, 48, 2),
            (97, 61, 20),
            (200, 150, 300),
            (300, 7, 5),
            (128, 128, 900),
        ] {
            let occ: Vec<bool> = (0..w * h)
                .map(|_| rng.next_u64() % 1000 < per_mille)
                .collect();
            let got = distance_transform(w, h, &occ);
            let want = reference(w, h, &occ);
            for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "{w} x {h}, cell {i}: {a} vs {b}");
            }
        }
    }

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
