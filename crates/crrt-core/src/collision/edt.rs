//! Euclidean distance transform (Felzenszwalb & Huttenlocher), written by hand: it is a
//! short, well-known algorithm and no maintained crate offers it on a plain bool grid.

/// For every cell, the Euclidean distance in cells from its centre to the nearest
/// occupied cell's centre (0 on obstacles, `f32::INFINITY` if there are none).
///
/// Two passes, both over rows in memory order: the vertical distance to the nearest
/// occupied cell of each column (a downward and an upward sweep, in integers), then per
/// row the lower envelope of the parabolas `g(c)² + (x − c)²` (in integers too, so each
/// distance is the square root of an exact integer).
pub fn distance_transform(width: usize, height: usize, occupied: &[bool]) -> Vec<f32> {
    const NONE: u32 = u32::MAX;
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
    // Per row, the lower envelope of the parabolas of the columns with an occupied
    // cell (`g` finite), in exact integers.
    let mut env = Envelope::with_capacity(w);
    let mut out = vec![0f32; w * h];
    for r in 0..h {
        let row = &g[r * w..(r + 1) * w];
        let cells = &mut out[r * w..(r + 1) * w];
        let finite = row.iter().enumerate().filter(|&(_, &gc)| gc != NONE);
        env.build(finite.map(|(c, &gc)| (c as i64, gc as i64 * gc as i64)));
        env.fill(cells);
    }
    out
}

/// The lower envelope of parabolas `(x − c)² + f` (c increasing) of one row, as the
/// 1D transform of Felzenszwalb & Huttenlocher with the breakpoints kept as exact
/// fractions: every value is an integer (`dx² + g²`, below 2^62 for rows and columns of
/// fewer than 2^20 cells), so the distances equal those of any exact transform.
struct Envelope {
    /// The parabolas on the envelope: (c, f).
    parabolas: Vec<(i64, i64)>,
    /// Where parabola i + 1 takes over from parabola i, as (numerator, denominator > 0).
    breaks: Vec<(i64, i64)>,
}

impl Envelope {
    fn with_capacity(n: usize) -> Self {
        Envelope {
            parabolas: Vec::with_capacity(n),
            breaks: Vec::with_capacity(n),
        }
    }

    /// The envelope of `parabolas` (in increasing c).
    fn build(&mut self, parabolas: impl Iterator<Item = (i64, i64)>) {
        self.parabolas.clear();
        self.breaks.clear();
        for (q, fq) in parabolas {
            let mut cut = (i64::MIN, 1);
            while let Some(&(p, fp)) = self.parabolas.last() {
                // Where (x − q)² + fq meets (x − p)² + fp.
                let s = ((fq + q * q) - (fp + p * p), 2 * (q - p));
                match self.breaks.last() {
                    // Parabola p is hidden if q takes over before p does.
                    Some(&z) if s.0 * z.1 <= z.0 * s.1 => {
                        self.parabolas.pop();
                        self.breaks.pop();
                    }
                    _ => {
                        cut = s;
                        break;
                    }
                }
            }
            if !self.parabolas.is_empty() {
                self.breaks.push(cut);
            }
            self.parabolas.push((q, fq));
        }
    }

    /// The envelope's square root at each cell of `out` (∞ where it has no parabola).
    fn fill(&self, out: &mut [f32]) {
        if self.parabolas.is_empty() {
            out.fill(f32::INFINITY);
            return;
        }
        let mut k = 0;
        for (x, o) in out.iter_mut().enumerate() {
            let x = x as i64;
            // Move on while the next parabola takes over before x.
            while let Some(&(num, den)) = self.breaks.get(k)
                && num < x * den
            {
                k += 1;
            }
            let (c, f) = self.parabolas[k];
            *o = (((x - c) * (x - c) + f) as f64).sqrt() as f32;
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
