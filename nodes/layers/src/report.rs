//! Pictures and tables of a decomposition: the layer contact sheet `layers.save` writes and
//! thesis Table 4.1 as `layers.coherent_rmse` reports it.

use crate::coherent::CoherentRmse;
use crate::stack::LayerStack;
use relievo_nodes_image::srgb::eotf;
use relievo_types::Image;
use std::fmt::Write as _;

/// Every layer over a light checkerboard, side by side with a 4-pixel gap (linear RGB).
#[must_use]
pub fn contact_sheet(stack: &LayerStack) -> Image {
    let (w, h, n) = (stack.width, stack.height, stack.len());
    let gap = 4;
    let sw = n * w + (n.saturating_sub(1)) * gap;
    let mut data = vec![1.0f32; sw * h * 3];
    for i in 0..n {
        let col = stack.palette[i].map(eotf);
        let a = stack.alpha(i);
        for y in 0..h {
            for x in 0..w {
                let check = if ((x / 8) + (y / 8)) % 2 == 0 {
                    0.8
                } else {
                    0.55
                };
                let al = a[y * w + x];
                let o = (y * sw + i * (w + gap) + x) * 3;
                for c in 0..3 {
                    data[o + c] = al * col[c] + (1.0 - al) * check;
                }
            }
        }
    }
    Image::from_vec(sw, h, 3, data).expect("sizes agree")
}

/// The CSV and the readable text of thesis Table 4.1 for one painting of `n` layers: per
/// layer (background excluded) the coherent-line opacity RMSE of `a` (column `label`) and, with
/// a baseline `b` (column `base`), the baseline's, and how many layers `a` is lower on.
#[must_use]
pub fn table_4_1(
    painting: &str,
    label: &str,
    base: &str,
    n: usize,
    a: &CoherentRmse,
    b: Option<&CoherentRmse>,
) -> (String, String) {
    let mut csv = String::from("painting,layers,layer");
    let mut table = format!(
        "Opacity RMSE of coherent lines on layers ({} lines, {} pixels)\n\n",
        a.lines, a.line_pixels
    );
    let _ = write!(table, "{:<20} {:>6} {:>5}", "painting", "layers", "layer");
    if b.is_some() {
        let _ = write!(csv, ",{base}");
        let _ = write!(table, " {base:>12}");
    }
    let _ = writeln!(csv, ",{label}");
    let _ = writeln!(table, " {label:>12}");
    let mut lower = 0;
    for (i, va) in a.per_layer.iter().enumerate() {
        let _ = write!(csv, "{painting},{n},{}", i + 1);
        let _ = write!(table, "{painting:<20} {n:>6} {:>5}", i + 1);
        if let Some(b) = b {
            let vb = b.per_layer[i];
            lower += usize::from(*va < vb);
            let _ = write!(csv, ",{vb:.4}");
            let _ = write!(table, " {vb:>12.4}");
        }
        let _ = writeln!(csv, ",{va:.4}");
        let _ = writeln!(table, " {va:>12.4}");
    }
    if b.is_some() {
        let _ = writeln!(
            table,
            "\n{label} is lower than {base} on {lower} of {} layers",
            a.per_layer.len()
        );
    }
    (csv, table)
}
