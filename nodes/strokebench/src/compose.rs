//! A benchmark painting as its parts: a background (paper or canvas) and strokes in paint
//! order, each a colour and a full (amodal) soft opacity. Everything else — the painting, the
//! label map, each stroke's visible share, the true stroke set — is derived from them, so the
//! truth is exact by construction.

use relievo_nodes_synth::srgb_to_linear;
use relievo_types::{Image, Stroke, StrokeSet};

/// A stroke's opacity must be above this for a pixel to be in its (amodal) region; the label
/// map gives a pixel to the topmost stroke above it there.
pub const HARD_ALPHA: f32 = relievo_nodes_metrics::HARD_ALPHA;

/// A painting's parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Layered {
    /// The background, linear RGB: paper or canvas; never a stroke.
    pub background: Image,
    /// The strokes in paint order (later over earlier); ids `1..` in that order.
    pub strokes: Vec<Stroke>,
}

/// `alpha` quantised to a multiple of 1/255 (so 8- and 16-bit files hold it exactly).
#[must_use]
pub fn quantise(alpha: f32) -> f32 {
    ((alpha.clamp(0.0, 1.0) * 255.0).round() / 255.0).clamp(0.0, 1.0)
}

impl Layered {
    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> usize {
        self.background.width()
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> usize {
        self.background.height()
    }

    /// The painting: each stroke composited over the background in paint order, in linear
    /// light, `C = α · colour + (1 − α) · C`.
    #[must_use]
    pub fn render(&self) -> Image {
        composite(&self.background, &self.strokes)
    }

    /// The label map: at each pixel the id of the topmost stroke with opacity above
    /// [`HARD_ALPHA`] there, 0 where none.
    #[must_use]
    pub fn labels(&self) -> Vec<u32> {
        let w = self.width();
        let mut labels = vec![0u32; w * self.height()];
        for s in &self.strokes {
            for_each_hard(s, |x, y| labels[y * w + x] = s.id);
        }
        labels
    }

    /// Per stroke (in order), the share of its amodal region (opacity above [`HARD_ALPHA`])
    /// that the label map gives it: 1 for a stroke nothing covers, 0 for a hidden one or one
    /// with no region.
    #[must_use]
    pub fn visibility(&self) -> Vec<f64> {
        let labels = self.labels();
        let w = self.width();
        self.strokes
            .iter()
            .map(|s| {
                let (mut all, mut seen) = (0u64, 0u64);
                for_each_hard(s, |x, y| {
                    all += 1;
                    seen += u64::from(labels[y * w + x] == s.id);
                });
                if all == 0 {
                    0.0
                } else {
                    seen as f64 / all as f64
                }
            })
            .collect()
    }

    /// Drops strokes less than `min_share` visible (see [`Layered::visibility`]) until every
    /// stroke left is at least that visible, then renumbers ids `1..` in paint order. Returns
    /// the positions (in the strokes before) of the strokes kept.
    ///
    /// Dropping a stroke can only uncover others, so the least visible go first, a quarter
    /// of the failing ones per round, and the shares are measured again.
    pub fn drop_hidden(&mut self, min_share: f64) -> Vec<usize> {
        let mut kept: Vec<usize> = (0..self.strokes.len()).collect();
        loop {
            let vis = self.visibility();
            let mut low: Vec<usize> = (0..vis.len()).filter(|&i| vis[i] < min_share).collect();
            if low.is_empty() {
                break;
            }
            low.sort_by(|&a, &b| vis[a].total_cmp(&vis[b]).then(a.cmp(&b)));
            low.truncate(low.len().div_ceil(4));
            let drop: std::collections::HashSet<usize> = low.into_iter().collect();
            let keep: Vec<bool> = (0..vis.len()).map(|i| !drop.contains(&i)).collect();
            let mut k = keep.iter();
            self.strokes.retain(|_| *k.next().unwrap_or(&true));
            let mut k = keep.iter();
            kept.retain(|_| *k.next().unwrap_or(&true));
        }
        for (i, s) in self.strokes.iter_mut().enumerate() {
            s.id = i as u32 + 1;
        }
        kept
    }

    /// The true stroke set: the strokes with their full soft opacities, the label map and
    /// the painting.
    #[must_use]
    pub fn truth(&self) -> StrokeSet {
        StrokeSet {
            width: self.width() as u32,
            height: self.height() as u32,
            strokes: self.strokes.clone(),
            labels: self.labels(),
            painting: self.render(),
        }
    }
}

fn for_each_hard(s: &Stroke, mut f: impl FnMut(usize, usize)) {
    let [x0, y0, _, _] = s.bbox;
    for (r, row) in s.alpha.chunks_exact(s.width()).enumerate() {
        for (dx, &a) in row.iter().enumerate() {
            if a > HARD_ALPHA {
                f(x0 as usize + dx, y0 as usize + r);
            }
        }
    }
}

/// `strokes` composited in order over `background` (linear RGB), in linear light.
#[must_use]
pub fn composite(background: &Image, strokes: &[Stroke]) -> Image {
    let (w, h) = (background.width(), background.height());
    let mut px = crate::paper::to_rgb(background).as_slice().to_vec();
    for s in strokes {
        let col = s.color.map(srgb_to_linear);
        let [x0, y0, _, _] = s.bbox;
        for (r, row) in s.alpha.chunks_exact(s.width()).enumerate() {
            let y = y0 as usize + r;
            if y >= h {
                continue;
            }
            for (dx, &a) in row.iter().enumerate() {
                let x = x0 as usize + dx;
                if a <= 0.0 || x >= w {
                    continue;
                }
                let p = &mut px[(y * w + x) * 3..(y * w + x) * 3 + 3];
                for c in 0..3 {
                    p[c] = a * col[c] + (1.0 - a) * p[c];
                }
            }
        }
    }
    Image::from_vec(w, h, 3, px).expect("same size as the background")
}

/// A stroke from an opacity buffer of width `w` whose pixel `(0, 0)` lies at painting pixel
/// `origin`, cropped to its non-zero part and quantised ([`quantise`]); `None` when no
/// opacity is left above 0.
#[must_use]
pub fn crop_stroke(
    id: u32,
    layer: u32,
    color: [u8; 3],
    origin: [usize; 2],
    w: usize,
    alpha: &[f32],
) -> Option<Stroke> {
    let h = alpha.len() / w.max(1);
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (i, &a) in alpha.iter().enumerate() {
        if quantise(a) > 0.0 {
            let (x, y) = (i % w, i / w);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
    }
    if x0 >= x1 {
        return None;
    }
    let mut out = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        out.extend(alpha[y * w + x0..y * w + x1].iter().map(|&a| quantise(a)));
    }
    let [ox, oy] = origin;
    Some(Stroke {
        id,
        layer,
        color,
        bbox: [
            (ox + x0) as u32,
            (oy + y0) as u32,
            (ox + x1) as u32,
            (oy + y1) as u32,
        ],
        alpha: out,
    })
}
