//! The finite-time stability pieces of the paper, as pure functions.
//!
//! * Lemma 1 (eq. 2.4–2.5): if `dV/dt <= -k V^r` with `k > 0`, `0 < r < 1`, then `V` reaches 0 no
//!   later than `T(x0) = V(x0)^(1-r) / (k (1-r))` ([`settling_bound`]).
//! * Remark 2: the elasticities of `T` in `k` (eq. 2.6, always -1, [`elasticity_k`]) and in `r`
//!   (eq. 2.7, `r/(1-r) * ((r-1) ln V(x0) + 1)`, [`elasticity_r`]); Table 1 ([`table1`]).
//! * Eq. 3.1–3.4: with `V = (R - R*)^2 / 2` the condition (3.3) on an episode return, and the
//!   corrected return `R_hat` solving (3.4) ([`condition_holds`], [`corrected_return`]).
//!
//! ```
//! use ftql::finite_time::{settling_bound, corrected_return};
//! assert_eq!(settling_bound(1.0, 0.5, 1.0), 2.0);
//! // r = 0.5 has the closed form R_ref + k / sqrt(2) (towards R*).
//! let r_hat = corrected_return(-200.0, 200.0, 1.0, 0.5);
//! assert!((r_hat - (-200.0 + 1.0 / 2f64.sqrt())).abs() < 1e-12);
//! ```

/// Lemma 1's bound on the settling time, eq. (2.5).
pub fn settling_bound(v0: f64, r: f64, k: f64) -> f64 {
    v0.powf(1.0 - r) / (k * (1.0 - r))
}

/// Eq. (2.6): `(dT/T) / (dk/k) = -1`, whatever the parameters.
pub fn elasticity_k() -> f64 {
    -1.0
}

/// Eq. (2.7): `(dT/T) / (dr/r) = r/(1-r) * ((r-1) ln V(x0) + 1)`.
pub fn elasticity_r(v0: f64, r: f64) -> f64 {
    r / (1.0 - r) * ((r - 1.0) * v0.ln() + 1.0)
}

/// Remark 1's `D = dT/dr = V^(1-r) / (k (1-r)^2) * ((r-1) ln V + 1)`.
pub fn d_bound_d_r(v0: f64, r: f64, k: f64) -> f64 {
    v0.powf(1.0 - r) / (k * (1.0 - r).powi(2)) * ((r - 1.0) * v0.ln() + 1.0)
}

/// `-k V^r` with `V = e^2/2`, written as docs#algorithm-2 does: `-k |e|^(2r) / 2^r`.
#[inline]
pub fn required_decrease(e: f64, k: f64, r: f64) -> f64 {
    -k * e.abs().powf(2.0 * r) / 2f64.powf(r)
}

/// Eq. (3.2): `dV ≈ (R_t - R*)(R_t - R_ref)` over one episode.
#[inline]
pub fn dv(r_t: f64, r_ref: f64, r_star: f64) -> f64 {
    (r_t - r_star) * (r_t - r_ref)
}

/// Eq. (3.3): does the episode return `r_t` satisfy the finite-time condition?
#[inline]
pub fn condition_holds(r_t: f64, r_ref: f64, r_star: f64, k: f64, r: f64) -> bool {
    dv(r_t, r_ref, r_star) <= required_decrease(r_t - r_star, k, r)
}

/// The corrected return `R_hat` of eq. (3.4): the real root of
/// `f(R) = (R - R*)(R - R_ref) + k |R - R*|^(2r) / 2^r`
/// lying strictly between `R_ref` and `R*`, the one closest to `R_ref`; `R*` when there is none.
///
/// Writing `R = R_ref + s x` with `s = sign(R* - R_ref)`, `d = |R* - R_ref|`, `x in (0, d)`:
/// `f = (d - x) h(x)` with `h(x) = k (d - x)^(2r-1) / 2^r - x`, so the roots inside are those of `h`.
/// * `r = 1/2`: `h = k/sqrt(2) - x`, closed form `x = k/sqrt(2)` if it is below `d`.
/// * `r > 1/2`: `h` falls strictly from `h(0) > 0` to `-d`: exactly one root, found by bisection.
/// * `r < 1/2`: `h` is convex, `h(0) > 0` and `h -> +inf` at `d`: zero or two roots; the nearer one
///   lies left of the minimiser `x_m` of `h` (where `h' = 0`), found by bisection on `[0, x_m]`
///   when `h(x_m) <= 0`.
///
/// Bisection runs until the bracket cannot shrink (a fixed, deterministic number of steps).
pub fn corrected_return(r_ref: f64, r_star: f64, k: f64, r: f64) -> f64 {
    let d = (r_star - r_ref).abs();
    if d == 0.0 || !d.is_finite() {
        return r_star;
    }
    let s = (r_star - r_ref).signum();
    let two_r = 2f64.powf(r);
    let h = |x: f64| k * (d - x).powf(2.0 * r - 1.0) / two_r - x;
    let x = if r == 0.5 {
        let x = k / std::f64::consts::SQRT_2;
        (x < d).then_some(x)
    } else if r > 0.5 {
        Some(bisect(h, 0.0, d))
    } else {
        // h'(x) = k (1-2r) (d-x)^(2r-2) / 2^r - 1 = 0  =>  d - x = (2^r / (k (1-2r)))^(1/(2r-2))
        let gap = (two_r / (k * (1.0 - 2.0 * r))).powf(1.0 / (2.0 * r - 2.0));
        let x_m = d - gap;
        if x_m <= 0.0 || h(x_m) > 0.0 {
            None
        } else {
            Some(bisect(h, 0.0, x_m))
        }
    };
    match x {
        Some(x) if x > 0.0 && x < d => r_ref + s * x,
        _ => r_star,
    }
}

/// Bisection of a function positive at `lo` and non-positive at `hi`.
fn bisect(h: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if h(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // The root is in [lo, hi], adjacent floats: take the one where |h| is smaller.
    if h(lo).abs() <= h(hi).abs() { lo } else { hi }
}

/// What Table 1 varies in a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Varied {
    K,
    R,
}

/// One row of Table 1, as we compute it, beside the paper's printed values.
#[derive(Clone, Debug)]
pub struct Table1Row {
    pub block: usize,
    pub varied: Varied,
    pub k: f64,
    pub r: f64,
    pub v0: f64,
    /// T computed exactly.
    pub t: f64,
    /// T rounded to 4 decimals, as the paper prints it.
    pub t_rounded: f64,
    /// The elasticity (2.6) or (2.7), on the base row of a block.
    pub elasticity: Option<f64>,
    /// Change amplitude of T vs the block's base row, in percent, from the rounded T values (as the
    /// paper computes it); `None` on the base row.
    pub change_pct: Option<f64>,
    /// The linear estimate of the change: elasticity times the relative change of the parameter.
    pub linear_pct: Option<f64>,
    /// The paper's printed T.
    pub paper_t: f64,
    /// The paper's printed elasticity (base rows) or change amplitude (other rows), in percent for
    /// the latter, with the number of decimals it prints.
    pub paper_value: f64,
    pub paper_decimals: usize,
}

impl Table1Row {
    /// Our value at the paper's precision, to compare with [`Table1Row::paper_value`].
    pub fn ours(&self) -> f64 {
        self.change_pct.or(self.elasticity).unwrap_or(f64::NAN)
    }

    /// Whether our value, rounded as the paper rounds, equals the paper's printed one.
    pub fn matches_paper(&self) -> bool {
        round_to(self.ours(), self.paper_decimals) == self.paper_value
            && round_to(self.t, 4) == self.paper_t
    }
}

/// Round half away from zero to `d` decimals (how the paper's figures read).
pub fn round_to(x: f64, d: usize) -> f64 {
    let m = 10f64.powi(d as i32);
    (x * m).round() / m
}

/// Table 1 of the paper: three blocks, each a base row and three perturbations.
// One piece: the paper's Table 1 as data (its three blocks), then the rows computed from it.
pub fn table1() -> Vec<Table1Row> {
    // (block, varied, base (k, r, V0), [(param, paper T, paper value, decimals)])
    type Block = (
        Varied,
        (f64, f64, f64),
        f64,
        f64,
        [(f64, f64, f64, usize); 3],
    );
    let blocks: [Block; 3] = [
        (
            Varied::K,
            (1.0, 0.5, 1.0),
            2.0,
            -1.0,
            [
                (1.01, 1.9802, -0.99, 2),
                (0.99, 2.0202, 1.01, 2),
                (1.1, 1.8182, -9.09, 2),
            ],
        ),
        (
            Varied::R,
            (1.0, 0.5, 1.0),
            2.0,
            1.0,
            [
                (0.505, 2.0202, 1.01, 2),
                (0.495, 1.9802, -0.99, 2),
                (0.55, 2.2222, 11.11, 2),
            ],
        ),
        (
            Varied::R,
            (1.0, 0.5, 10.0),
            6.3246,
            -0.1513,
            [
                (0.505, 6.3153, -0.1470, 4),
                (0.495, 6.3344, 0.1513, 4),
                (0.55, 6.2631, -0.9724, 4),
            ],
        ),
    ];
    let mut rows = Vec::new();
    for (block, (varied, (k0, r0, v0), paper_t0, paper_e, perturbed)) in
        blocks.into_iter().enumerate()
    {
        let t0 = settling_bound(v0, r0, k0);
        let t0r = round_to(t0, 4);
        let e = match varied {
            Varied::K => elasticity_k(),
            Varied::R => elasticity_r(v0, r0),
        };
        rows.push(Table1Row {
            block,
            varied,
            k: k0,
            r: r0,
            v0,
            t: t0,
            t_rounded: t0r,
            elasticity: Some(e),
            change_pct: None,
            linear_pct: None,
            paper_t: paper_t0,
            paper_value: paper_e,
            paper_decimals: 4,
        });
        for (p, paper_t, paper_value, paper_decimals) in perturbed {
            let (k, r, rel) = match varied {
                Varied::K => (p, r0, (p - k0) / k0),
                Varied::R => (k0, p, (p - r0) / r0),
            };
            let t = settling_bound(v0, r, k);
            let tr = round_to(t, 4);
            rows.push(Table1Row {
                block,
                varied,
                k,
                r,
                v0,
                t,
                t_rounded: tr,
                elasticity: None,
                change_pct: Some((tr - t0r) / t0r * 100.0),
                linear_pct: Some(e * rel * 100.0),
                paper_t,
                paper_value,
                paper_decimals,
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(rr: f64, r_ref: f64, r_star: f64, k: f64, r: f64) -> f64 {
        (rr - r_star) * (rr - r_ref) + k * (rr - r_star).abs().powf(2.0 * r) / 2f64.powf(r)
    }

    #[test]
    fn closed_form_for_half() {
        let x = corrected_return(-150.0, 200.0, 10.0, 0.5);
        assert!((x - (-150.0 + 10.0 / 2f64.sqrt())).abs() < 1e-12);
        // Downwards when R* lies below R_ref.
        let x = corrected_return(50.0, -100.0, 1.0, 0.5);
        assert!((x - (50.0 - 1.0 / 2f64.sqrt())).abs() < 1e-12);
        // Capped at R*: no root strictly inside when k / sqrt 2 >= |R* - R_ref|.
        assert_eq!(corrected_return(199.5, 200.0, 10.0, 0.5), 200.0);
        assert_eq!(corrected_return(200.0, 200.0, 1.0, 0.5), 200.0);
    }

    #[test]
    fn bisection_roots_solve_eq_3_4() {
        for &r in &[0.1, 0.3, 0.45, 0.55, 0.7, 0.9, 0.99] {
            for &k in &[0.1, 1.0, 10.0] {
                for &(r_ref, r_star) in &[(-200.0, 200.0), (-199.0, 200.0), (-20.0, -110.0)] {
                    let x = corrected_return(r_ref, r_star, k, r);
                    if x == r_star {
                        continue;
                    }
                    let (lo, hi) = if r_ref < r_star {
                        (r_ref, r_star)
                    } else {
                        (r_star, r_ref)
                    };
                    assert!(
                        x > lo && x < hi,
                        "r={r} k={k} root {x} outside ({lo}, {hi})"
                    );
                    let scale = (r_star - r_ref).abs().powi(2);
                    assert!(
                        f(x, r_ref, r_star, k, r).abs() <= 1e-9 * scale,
                        "r={r} k={k}"
                    );
                }
            }
        }
    }

    #[test]
    fn r_above_half_always_has_a_root() {
        let x = corrected_return(-200.0, 200.0, 1.0, 0.75);
        assert!(x > -200.0 && x < 200.0);
    }

    #[test]
    fn r_below_half_can_have_no_root() {
        // h(x) = k (d-x)^(2r-1)/2^r - x stays positive for large k and small d.
        assert_eq!(corrected_return(-1.0, 0.0, 10.0, 0.25), 0.0);
        // ...and has the nearer of two roots otherwise: check it is the smaller x.
        let (r_ref, r_star, k, r) = (-200.0, 200.0, 1.0, 0.25);
        let x = corrected_return(r_ref, r_star, k, r);
        assert!(x > r_ref && x < r_star);
        // No sign change of f between R_ref and the root.
        let n = 1000;
        for i in 1..n {
            let y = r_ref + (x - r_ref) * (i as f64) / (n as f64);
            assert!(f(y, r_ref, r_star, k, r) > 0.0 || (y - x).abs() < 1e-6);
        }
    }

    #[test]
    fn condition_matches_hand_computation() {
        // R_t = -150, R_ref = -200, R* = 200, k = 1, r = 0.5:
        // dV = (-350)(50) = -17500; required = -1 * 350 / sqrt(2) = -247.487...: holds.
        assert!(condition_holds(-150.0, -200.0, 200.0, 1.0, 0.5));
        // R_t = -200 = R_ref: dV = 0 > -282.84: fails.
        assert!(!condition_holds(-200.0, -200.0, 200.0, 1.0, 0.5));
        assert_eq!(dv(-150.0, -200.0, 200.0), -17500.0);
        assert!((required_decrease(-350.0, 1.0, 0.5) + 350.0 / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn d_matches_elasticity() {
        let (v0, r, k) = (10.0, 0.5, 1.0);
        let t = settling_bound(v0, r, k);
        assert!((d_bound_d_r(v0, r, k) * r / t - elasticity_r(v0, r)).abs() < 1e-12);
    }
}
