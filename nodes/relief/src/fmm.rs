//! Fast marching (Sethian 1996) for the eikonal equation `|∇T(x)| = F(x)` on a unit pixel grid.
//!
//! `F` is the *slowness* (the reciprocal of the front speed): for a constant `F` the solution is
//! `T = F · d`, `d` the distance to the zero level set of `φ`. The pixels next to a sign change
//! of `φ` are initialised from the linearly interpolated crossing, per axis
//! `dₖ = φᵢ / (φᵢ − φⱼ)` (the nearer side), `T = F / √(Σₖ 1/dₖ²)` — as scikit-fmm does — and
//! frozen. The rest is marched outward in increasing `T` with a binary heap. Each update solves
//! the upwind discretisation
//!
//! `Σₖ aₖ (T − bₖ)² = F²`
//!
//! over the axes with a known (frozen) neighbour: first order `aₖ = 1`, `bₖ = T₁` (the smaller
//! of the two neighbours on the axis); second order, where the neighbour two steps away on the
//! same side is frozen and `T₂ ≤ T₁`, `aₖ = 9/4`, `bₖ = (4T₁ − T₂)/3` (the one-sided difference
//! `(3T − 4T₁ + T₂)/2`). Where the second-order quadratic has no root at or above its largest
//! `bₖ`, the update falls back to first order. Ties in the heap break by pixel index, so the
//! result does not depend on anything but the inputs.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Accuracy of the upwind differences.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub enum Order {
    /// First-order upwind differences.
    First,
    /// Second-order upwind differences where the stencil allows, first order elsewhere.
    #[default]
    Second,
}

/// Bad inputs to [`travel_time`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmmError {
    /// An input does not have `width · height` entries.
    #[error("{what} has {got} entries, the {width}x{height} grid needs {need}")]
    Size {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
        /// `width · height`.
        need: usize,
    },
    /// A slowness value is negative or not finite.
    #[error("slowness at pixel {0} is {1}; it must be finite and ≥ 0")]
    Slowness(usize, f64),
    /// A level-set value is not finite.
    #[error("level set φ at pixel {0} is not finite")]
    Phi(usize),
}

const FAR: u8 = 0;
const TRIAL: u8 = 1;
const KNOWN: u8 = 2;
const OUT: u8 = 3;

/// Arrival time `T` of the front starting at the zero level set of `phi`, row-major
/// `width · height`, with slowness `slowness` (`|∇T| = F`). Only pixels where `domain` is true
/// (all when `None`) are computed; the others, and pixels the front cannot reach, are
/// `f64::INFINITY`. Both sides of the level set are marched (the result is unsigned).
///
/// # Errors
/// [`FmmError`] when a slice has the wrong length or holds a non-finite or negative value.
pub fn travel_time(
    width: usize,
    height: usize,
    phi: &[f64],
    slowness: &[f64],
    domain: Option<&[bool]>,
    order: Order,
) -> Result<Vec<f64>, FmmError> {
    let n = width * height;
    let check = |what, got: usize| {
        if got == n {
            Ok(())
        } else {
            Err(FmmError::Size {
                what,
                got,
                width,
                height,
                need: n,
            })
        }
    };
    check("phi", phi.len())?;
    check("slowness", slowness.len())?;
    if let Some(d) = domain {
        check("domain", d.len())?;
    }
    if let Some(i) = phi.iter().position(|p| !p.is_finite()) {
        return Err(FmmError::Phi(i));
    }
    if let Some(i) = slowness.iter().position(|f| !(f.is_finite() && *f >= 0.0)) {
        return Err(FmmError::Slowness(i, slowness[i]));
    }
    let mut m = Marcher {
        w: width,
        h: height,
        t: vec![f64::INFINITY; n],
        state: match domain {
            Some(d) => d
                .iter()
                .map(|&inside| if inside { FAR } else { OUT })
                .collect(),
            None => vec![FAR; n],
        },
        f: slowness,
        heap: BinaryHeap::new(),
        second: order == Order::Second,
    };
    m.initialise(phi);
    m.run();
    Ok(m.t)
}

struct Marcher<'a> {
    w: usize,
    h: usize,
    t: Vec<f64>,
    state: Vec<u8>,
    f: &'a [f64],
    /// Min-heap on (bits of T ≥ 0, which order like the values, pixel index).
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    second: bool,
}

impl Marcher<'_> {
    fn initialise(&mut self, phi: &[f64]) {
        let (w, h) = (self.w, self.h);
        let mut frozen = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if self.state[i] == OUT {
                    continue;
                }
                let p = phi[i];
                if p == 0.0 {
                    self.t[i] = 0.0;
                    frozen.push(i);
                    continue;
                }
                let mut inv2 = 0.0;
                for axis in 0..2 {
                    let mut d = f64::INFINITY;
                    for j in self.axis_neighbours(x, y, axis).into_iter().flatten() {
                        let q = phi[j];
                        if (p > 0.0) != (q > 0.0) || q == 0.0 {
                            d = d.min(p / (p - q));
                        }
                    }
                    if d.is_finite() {
                        inv2 += 1.0 / (d * d);
                    }
                }
                if inv2 > 0.0 {
                    self.t[i] = self.f[i] / inv2.sqrt();
                    frozen.push(i);
                }
            }
        }
        for &i in &frozen {
            self.state[i] = KNOWN;
        }
        for &i in &frozen {
            self.push_neighbours(i);
        }
    }

    #[inline]
    fn axis_neighbours(&self, x: usize, y: usize, axis: usize) -> [Option<usize>; 2] {
        let i = y * self.w + x;
        if axis == 0 {
            [(x > 0).then(|| i - 1), (x + 1 < self.w).then(|| i + 1)]
        } else {
            [
                (y > 0).then(|| i - self.w),
                (y + 1 < self.h).then(|| i + self.w),
            ]
        }
    }

    fn push_neighbours(&mut self, i: usize) {
        let (x, y) = (i % self.w, i / self.w);
        for axis in 0..2 {
            for j in self.axis_neighbours(x, y, axis).into_iter().flatten() {
                let s = self.state[j];
                if s == FAR || s == TRIAL {
                    let t = self.update(j);
                    if t < self.t[j] {
                        self.t[j] = t;
                        self.state[j] = TRIAL;
                        self.heap.push(Reverse((t.to_bits(), j as u32)));
                    }
                }
            }
        }
    }

    fn run(&mut self) {
        while let Some(Reverse((bits, i))) = self.heap.pop() {
            let i = i as usize;
            if self.state[i] == KNOWN || f64::from_bits(bits) != self.t[i] {
                continue; // stale entry
            }
            self.state[i] = KNOWN;
            self.push_neighbours(i);
        }
    }

    /// The upwind update of pixel `i` from its frozen neighbours.
    #[inline]
    fn update(&self, i: usize) -> f64 {
        let (w, h) = (self.w as isize, self.h as isize);
        let (x, y) = ((i % self.w) as isize, (i / self.w) as isize);
        let f = self.f[i];
        // Per axis: (T₁, optional T₂).
        let mut first = [f64::INFINITY; 2];
        let mut second = [None::<f64>; 2];
        for (axis, (dx, dy)) in [(1isize, 0isize), (0, 1)].into_iter().enumerate() {
            for s in [-1isize, 1] {
                let (x1, y1) = (x + s * dx, y + s * dy);
                if x1 < 0 || y1 < 0 || x1 >= w || y1 >= h {
                    continue;
                }
                let j = (y1 * w + x1) as usize;
                if self.state[j] != KNOWN || self.t[j] >= first[axis] {
                    continue;
                }
                first[axis] = self.t[j];
                second[axis] = None;
                if self.second {
                    let (x2, y2) = (x1 + s * dx, y1 + s * dy);
                    if x2 >= 0 && y2 >= 0 && x2 < w && y2 < h {
                        let k = (y2 * w + x2) as usize;
                        if self.state[k] == KNOWN && self.t[k] <= self.t[j] {
                            second[axis] = Some(self.t[k]);
                        }
                    }
                }
            }
        }
        if self.second && (second[0].is_some() || second[1].is_some()) {
            let mut terms = [(0.0, 0.0); 2];
            let mut len = 0;
            for axis in 0..2 {
                if first[axis].is_finite() {
                    terms[len] = match second[axis] {
                        Some(t2) => (2.25, (4.0 * first[axis] - t2) / 3.0),
                        None => (1.0, first[axis]),
                    };
                    len += 1;
                }
            }
            if let Some(t) = solve_quadratic(&terms[..len], f) {
                return t;
            }
        }
        solve_first(first[0], first[1], f)
    }
}

/// Root `T ≥ max bₖ` of `Σ aₖ (T − bₖ)² = F²`, dropping the term with the largest `bₖ` when
/// the full system has none; `None` when no subset works.
fn solve_quadratic(terms: &[(f64, f64)], f: f64) -> Option<f64> {
    let solve = |terms: &[(f64, f64)]| -> Option<f64> {
        let (mut a, mut b, mut c) = (0.0, 0.0, -f * f);
        for &(ak, bk) in terms {
            a += ak;
            b += ak * bk;
            c += ak * bk * bk;
        }
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let t = (b + disc.sqrt()) / a;
        let bmax = terms.iter().map(|t| t.1).fold(f64::NEG_INFINITY, f64::max);
        (t >= bmax).then_some(t)
    };
    match terms {
        [] => None,
        [_] => solve(terms),
        [p, q] => solve(terms).or_else(|| solve(&[if p.1 <= q.1 { *p } else { *q }])),
        _ => None,
    }
}

/// First-order update from the smaller neighbours `a`, `b` of the two axes (∞ = none).
#[inline]
fn solve_first(a: f64, b: f64, f: f64) -> f64 {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    if hi - lo >= f {
        lo + f
    } else {
        0.5 * (lo + hi + (2.0 * f * f - (hi - lo) * (hi - lo)).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// φ = R − r around the grid centre, slowness `f`: inside, T = f · (R − r).
    fn disc(n: usize, radius: f64, f: f64, order: Order, inside_only: bool) -> f64 {
        let c = (n as f64 - 1.0) / 2.0;
        let phi: Vec<f64> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f64 - c, (i / n) as f64 - c);
                radius - x.hypot(y)
            })
            .collect();
        let domain: Vec<bool> = phi.iter().map(|&p| p >= 0.0).collect();
        let t = travel_time(
            n,
            n,
            &phi,
            &vec![f; n * n],
            inside_only.then_some(&domain[..]),
            order,
        )
        .unwrap();
        let mut err: f64 = 0.0;
        for (i, &p) in phi.iter().enumerate() {
            if p >= 0.0 {
                err = err.max((t[i] - f * p).abs());
            } else if inside_only {
                assert!(t[i].is_infinite());
            }
        }
        err / (f * radius)
    }

    #[test]
    fn disc_matches_the_cone_within_two_percent() {
        for order in [Order::First, Order::Second] {
            for f in [1.0, 2.5] {
                let e = disc(161, 70.0, f, order, true);
                assert!(e < 0.02, "{order:?} F={f}: L∞ error {e}");
                let e = disc(161, 70.0, f, order, false);
                assert!(e < 0.02, "{order:?} F={f} both sides: L∞ error {e}");
            }
        }
        // Second order is the more accurate.
        assert!(
            disc(161, 70.0, 1.0, Order::Second, true) < disc(161, 70.0, 1.0, Order::First, true)
        );
    }

    #[test]
    fn square_is_symmetric() {
        let n = 41;
        for order in [Order::First, Order::Second] {
            let phi: Vec<f64> = (0..n * n)
                .map(|i| {
                    let (x, y) = (i % n, i / n);
                    if (5..36).contains(&x) && (5..36).contains(&y) {
                        0.5
                    } else {
                        -0.5
                    }
                })
                .collect();
            let domain: Vec<bool> = phi.iter().map(|&p| p > 0.0).collect();
            let t = travel_time(n, n, &phi, &vec![1.0; n * n], Some(&domain), order).unwrap();
            for y in 0..n {
                for x in 0..n {
                    let v = t[y * n + x];
                    for (xx, yy) in [(n - 1 - x, y), (x, n - 1 - y), (y, x)] {
                        let u = t[yy * n + xx];
                        assert!(
                            v == u || (v - u).abs() < 1e-9,
                            "{order:?} ({x},{y}) {v} vs {u}"
                        );
                    }
                }
            }
            // Along the middle row the distance to the nearest side, from 0.5 at the edge.
            for x in 5..=15 {
                let v = t[20 * n + x];
                assert!((v - (x as f64 - 4.5)).abs() < 1e-3, "{order:?} x={x}: {v}");
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(matches!(
            travel_time(2, 2, &[1.0; 3], &[1.0; 4], None, Order::First),
            Err(FmmError::Size { .. })
        ));
        assert!(matches!(
            travel_time(
                2,
                2,
                &[1.0, -1.0, 1.0, 1.0],
                &[1.0, f64::NAN, 1.0, 1.0],
                None,
                Order::First
            ),
            Err(FmmError::Slowness(1, _))
        ));
        assert!(matches!(
            travel_time(1, 1, &[f64::INFINITY], &[1.0], None, Order::First),
            Err(FmmError::Phi(0))
        ));
        // No level set: nothing is reached.
        let t = travel_time(2, 1, &[1.0, 1.0], &[1.0, 1.0], None, Order::Second).unwrap();
        assert!(t.iter().all(|v| v.is_infinite()));
        assert!(
            travel_time(0, 0, &[], &[], None, Order::First)
                .unwrap()
                .is_empty()
        );
    }
}
