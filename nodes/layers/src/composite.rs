//! Porter–Duff "over" compositing of single-colour layers (thesis Eq. 4.1, 4.2).

/// Composites one pixel: the background colour `palette[0]` (opaque), then each layer
/// `i = 1..` with colour `palette[i]` and opacity `alpha[i-1]` over what is below:
/// `c_0 = C_0`, `c_i = α_i C_i + (1 − α_i) c_{i−1}` — which expands to Eq. 4.2,
/// `p = C_n + Σ_i (C_{i−1} − C_i) Π_{j≥i} (1 − α_j)`.
///
/// # Panics
/// When `alpha.len() + 1 != palette.len()`.
#[must_use]
pub fn composite_pixel(palette: &[[f32; 3]], alpha: &[f32]) -> [f32; 3] {
    assert_eq!(
        alpha.len() + 1,
        palette.len(),
        "one opacity per non-background layer"
    );
    let mut c = palette[0];
    for (col, &a) in palette[1..].iter().zip(alpha) {
        for k in 0..3 {
            c[k] = a * col[k] + (1.0 - a) * c[k];
        }
    }
    c
}

/// Composites every pixel; `alphas` is pixel-major (`m` values per pixel, `m = palette − 1`).
///
/// # Panics
/// When the sizes do not fit.
#[must_use]
pub fn recomposite(palette: &[[f32; 3]], alphas: &[f32]) -> Vec<[f32; 3]> {
    let m = palette.len() - 1;
    if m == 0 {
        return vec![palette[0]; alphas.len().max(1)];
    }
    alphas
        .chunks_exact(m)
        .map(|a| composite_pixel(palette, a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_eq_4_2_expanded() {
        let pal = [
            [0.1, 0.2, 0.3],
            [0.9, 0.1, 0.0],
            [0.2, 0.8, 0.4],
            [0.5, 0.5, 1.0],
        ];
        let a = [0.3f32, 0.6, 0.25];
        let got = composite_pixel(&pal, &a);
        // Eq. 4.2: p = C_n + Σ_{i=1}^n (C_{i-1} − C_i) Π_{j=i}^n (1 − α_j)
        let n = 3;
        for k in 0..3 {
            let mut p = pal[n][k];
            for i in 1..=n {
                let prod: f32 = (i..=n).map(|j| 1.0 - a[j - 1]).product();
                p += (pal[i - 1][k] - pal[i][k]) * prod;
            }
            assert!((p - got[k]).abs() < 1e-6, "{p} vs {}", got[k]);
        }
    }

    #[test]
    fn opaque_top_layer_hides_everything() {
        let pal = [[0.1, 0.2, 0.3], [0.9, 0.1, 0.0], [0.2, 0.8, 0.4]];
        assert_eq!(composite_pixel(&pal, &[0.7, 1.0]), [0.2, 0.8, 0.4]);
        assert_eq!(composite_pixel(&pal, &[0.0, 0.0]), [0.1, 0.2, 0.3]);
    }
}
