//! Algorithm 2 line 21, rendering: lighting the canvas from the normals of its height map
//! (thesis Fig. 5.3c), so that the painting shows the relief of its strokes.

use crate::rng::Rng;

/// A random direction towards the light: azimuth uniform, elevation uniform in 30–65°.
pub(crate) fn random_light(rng: &mut Rng) -> [f32; 3] {
    let az = rng.angle();
    let el = rng.uniform(30.0, 65.0).to_radians();
    [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
}

/// `l` normalised.
pub(crate) fn normalise(l: [f32; 3]) -> [f32; 3] {
    let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    l.map(|v| v / n)
}

/// Lambertian shading with ambient light: the normal at each pixel is
/// `normalise(−relief·∂H/∂x, −relief·∂H/∂y, 1)` (central differences, one-sided at the
/// border), and `painting = clamp(canvas · (ambient + (1 − ambient)·max(0, n·l)/l_z))`, so that
/// flat areas keep their colour and slopes facing the light brighten.
pub(crate) fn render(
    canvas: &[f32],
    height: &[f32],
    w: usize,
    h: usize,
    light: [f32; 3],
    relief: f32,
    ambient: f32,
) -> Vec<f32> {
    let l = normalise(light);
    let diffuse = (1.0 - ambient) / l[2].max(1e-3);
    let mut out = vec![0.0f32; w * h * 3];
    for y in 0..h {
        let (ya, yb) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (xa, xb) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let dx = if xb > xa {
                (height[y * w + xb] - height[y * w + xa]) / (xb - xa) as f32
            } else {
                0.0
            };
            let dy = if yb > ya {
                (height[yb * w + x] - height[ya * w + x]) / (yb - ya) as f32
            } else {
                0.0
            };
            let (nx, ny) = (-relief * dx, -relief * dy);
            let norm = (nx * nx + ny * ny + 1.0).sqrt();
            let ndl = ((nx * l[0] + ny * l[1] + l[2]) / norm).max(0.0);
            let shade = ambient + diffuse * ndl;
            let i = (y * w + x) * 3;
            for c in 0..3 {
                out[i + c] = (canvas[i + c] * shade).clamp(0.0, 1.0);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_height_keeps_the_colour() {
        let canvas = vec![0.5f32; 3 * 3 * 3];
        let flat = vec![2.0f32; 9];
        let out = render(&canvas, &flat, 3, 3, normalise([1.0, 0.0, 1.0]), 1.0, 0.2);
        assert!(out.iter().all(|v| (v - 0.5).abs() < 1e-5));
    }

    #[test]
    fn a_slope_facing_away_from_the_light_is_darker() {
        let canvas = vec![0.5f32; 3 * 3 * 3];
        // Height rising to the right faces away from a light on the right.
        let ramp: Vec<f32> = (0..9).map(|i| (i % 3) as f32).collect();
        let out = render(&canvas, &ramp, 3, 3, normalise([1.0, 0.0, 1.0]), 1.0, 0.2);
        assert!(out[3 * 4] < 0.5);
    }

    #[test]
    fn random_lights_are_unit_and_at_least_30_degrees_up() {
        let mut rng = Rng::new(3);
        for _ in 0..100 {
            let l = random_light(&mut rng);
            assert!(l[2] > 0.49 && (l.iter().map(|v| v * v).sum::<f32>() - 1.0).abs() < 1e-5);
        }
    }
}
