//! Flow-line (streamline) tracing through a [`FlowField`] and bilinear sampling.

use crate::etf::normalize;
use crate::field::FlowField;

/// Bilinear sample of a row-major scalar raster at `(px, py)`, clamped to the edges.
#[inline]
pub(crate) fn bilinear(data: &[f32], w: usize, h: usize, px: f32, py: f32) -> f32 {
    let (x0, x1, fx) = cell(px, w);
    let (y0, y1, fy) = cell(py, h);
    let a = data[y0 * w + x0] + fx * (data[y0 * w + x1] - data[y0 * w + x0]);
    let b = data[y1 * w + x0] + fx * (data[y1 * w + x1] - data[y1 * w + x0]);
    a + fy * (b - a)
}

/// The two grid indices around `p` and the fraction between them, clamped to `0..n`.
#[inline]
fn cell(p: f32, n: usize) -> (usize, usize, f32) {
    let max = (n - 1) as f32;
    let p = p.clamp(0.0, max);
    let i0 = p.floor();
    let f = p - i0;
    let i0 = i0 as usize;
    (i0, (i0 + 1).min(n - 1), f)
}

/// The flow direction at `(px, py)`: the bilinear blend of the four surrounding tangents,
/// each first flipped to agree with `prev` (tangents are sign-free lines), normalised.
/// `None` where the blend vanishes (no flow there).
#[inline]
fn direction(flow: &FlowField, px: f32, py: f32, prev: [f32; 2]) -> Option<[f32; 2]> {
    let w = flow.width;
    let (x0, x1, fx) = cell(px, w);
    let (y0, y1, fy) = cell(py, flow.height);
    let (mut sx, mut sy) = (0.0f32, 0.0f32);
    for (i, k) in [
        (y0 * w + x0, (1.0 - fx) * (1.0 - fy)),
        (y0 * w + x1, fx * (1.0 - fy)),
        (y1 * w + x0, (1.0 - fx) * fy),
        (y1 * w + x1, fx * fy),
    ] {
        let t = flow.tangent[i];
        let k = if t[0] * prev[0] + t[1] * prev[1] < 0.0 {
            -k
        } else {
            k
        };
        sx += k * t[0];
        sy += k * t[1];
    }
    let d = normalize([sx, sy]);
    (d != [0.0, 0.0]).then_some(d)
}

/// Follows the flow line through pixel `(x, y)` for up to `steps` steps of 1 px (Euler
/// integration; the direction at each point is the bilinear tangent lookup), in the direction
/// of `sign · t(x, y)`. Calls `visit(k, px, py)` at the `k`-th point, `k = 1..=steps`. Stops
/// early where the flow vanishes or the line leaves the image. Nothing is visited when
/// `t(x, y) = 0`.
pub(crate) fn trace(
    flow: &FlowField,
    x: usize,
    y: usize,
    sign: f32,
    steps: usize,
    mut visit: impl FnMut(usize, f32, f32),
) {
    let t = flow.tangent[y * flow.width + x];
    if t == [0.0, 0.0] {
        return;
    }
    let mut d = [sign * t[0], sign * t[1]];
    let (mut px, mut py) = (x as f32, y as f32);
    let (maxx, maxy) = ((flow.width - 1) as f32, (flow.height - 1) as f32);
    for k in 1..=steps {
        px += d[0];
        py += d[1];
        if !(0.0..=maxx).contains(&px) || !(0.0..=maxy).contains(&py) {
            return;
        }
        visit(k, px, py);
        if k < steps {
            match direction(flow, px, py, d) {
                Some(nd) => d = nd,
                None => return,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_interpolates_and_clamps() {
        let d = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(bilinear(&d, 2, 2, 0.5, 0.5), 1.5);
        assert_eq!(bilinear(&d, 2, 2, -3.0, 7.0), 2.0);
        assert_eq!(bilinear(&[4.0], 1, 1, 0.3, 0.0), 4.0);
    }

    #[test]
    fn traces_straight_lines_and_stops_at_the_border() {
        let flow = FlowField::new(5, 1, vec![[1.0, 0.0]; 5], vec![1.0; 5]).unwrap();
        let mut pts = vec![];
        trace(&flow, 1, 0, 1.0, 10, |k, x, y| pts.push((k, x, y)));
        assert_eq!(pts, [(1, 2.0, 0.0), (2, 3.0, 0.0), (3, 4.0, 0.0)]);
        pts.clear();
        trace(&flow, 1, 0, -1.0, 10, |k, x, y| pts.push((k, x, y)));
        assert_eq!(pts, [(1, 0.0, 0.0)]);
    }

    #[test]
    fn opposite_tangents_do_not_reverse_the_line() {
        // Alternating signs: the same line field; the trace must keep going right.
        let t = vec![[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]];
        let flow = FlowField::new(5, 1, t, vec![1.0; 5]).unwrap();
        let mut xs = vec![];
        trace(&flow, 0, 0, 1.0, 4, |_, x, _| xs.push(x));
        assert_eq!(xs, [1.0, 2.0, 3.0, 4.0]);
    }
}
