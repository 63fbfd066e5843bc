//! One picture of a frame: a title line (label and time), the particles as shaded
//! spheres coloured by the field, the tools blended over them where they are in front,
//! and a colour bar with the scale's ends and middle.
//!
//! Every frame of a render shares one [`Layout`] — the same camera box, particle size
//! and colour range — so the pictures can be compared and played as a film.

use std::collections::HashMap;

use super::canvas::{text_width, Canvas, Rgb, GLYPH};
use super::colormap::{viridis, Range};
use super::frames::Frame;
use super::view::View;

const BACKGROUND: Rgb = [255, 255, 255];
const INK: Rgb = [20, 20, 20];
const TOOL: Rgb = [95, 105, 125];
const TOOL_ALPHA: f64 = 0.6;
/// Particle colour when no field is drawn.
const PLAIN: Rgb = [60, 120, 190];

/// What every picture of one render shares.
pub struct Layout {
    /// Camera direction.
    pub view: View,
    /// The projected box shown: (horizontal min, max), (vertical min, max), m.
    pub window: ([f64; 2], [f64; 2]),
    /// Particle radius, m.
    pub radius: f64,
    /// The colour scale and its label, when a field is drawn.
    pub scale: Option<(Range, String)>,
}

impl Layout {
    /// Fits the camera to the particles of all `frames` (with a margin; tools
    /// count where they are near the material), sizes the particles from their
    /// spacing in the first frame, and sets the colour range over all frames.
    pub fn fit(view: View, frames: &[Frame], label: Option<String>) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for f in frames {
            for p in &f.positions {
                let q = view.project(*p);
                for d in 0..2 {
                    lo[d] = lo[d].min(q[d]);
                    hi[d] = hi[d].max(q[d]);
                }
            }
        }
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            (lo, hi) = ([-1.0; 2], [1.0; 2]);
        }
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
        // Tool vertices within half the material's size of it widen the window.
        let near =
            |q: [f64; 3]| (0..2).all(|d| q[d] >= lo[d] - 0.5 * size && q[d] <= hi[d] + 0.5 * size);
        let (mut tlo, mut thi) = (lo, hi);
        for f in frames {
            for t in &f.tools {
                for p in t {
                    let q = view.project(*p);
                    if near(q) {
                        for d in 0..2 {
                            tlo[d] = tlo[d].min(q[d]);
                            thi[d] = thi[d].max(q[d]);
                        }
                    }
                }
            }
        }
        let spacing = frames
            .first()
            .map_or(0.01 * size, |f| spacing(&f.positions));
        let pad = 0.06 * (thi[0] - tlo[0]).max(thi[1] - tlo[1]).max(size) + spacing;
        let scale = label.map(|l| {
            (
                Range::of(frames.iter().flat_map(|f| f.values.iter().copied())),
                l,
            )
        });
        Self {
            view,
            window: ([tlo[0] - pad, thi[0] + pad], [tlo[1] - pad, thi[1] + pad]),
            radius: 0.6 * spacing,
            scale,
        }
    }
}

/// The median distance from a particle to its nearest neighbour (from up to 1000
/// particles spread over the list), m: the lattice spacing of a freshly sampled body.
pub fn spacing(points: &[[f64; 3]]) -> f64 {
    let n = points.len();
    if n < 2 {
        return 0.01;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    // Cells of twice the spacing a box filled evenly would have.
    let volume: f64 = (0..3).map(|d| (hi[d] - lo[d]).max(1e-9)).product();
    let cell = 2.0 * (volume / n as f64).cbrt();
    let key = |p: &[f64; 3]| -> [i64; 3] {
        std::array::from_fn(|d| ((p[d] - lo[d]) / cell).floor() as i64)
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i as u32);
    }
    let stride = (n / 1000).max(1);
    let mut nearest: Vec<f64> = Vec::new();
    for i in (0..n).step_by(stride) {
        let p = points[i];
        let k = key(&p);
        let mut best = f64::INFINITY;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &j in list {
                            if j as usize != i {
                                let q = points[j as usize];
                                let d2: f64 = (0..3).map(|d| (p[d] - q[d]).powi(2)).sum();
                                if d2 > 0.0 {
                                    best = best.min(d2);
                                }
                            }
                        }
                    }
                }
            }
        }
        if best.is_finite() {
            nearest.push(best.sqrt());
        }
    }
    if nearest.is_empty() {
        return cell;
    }
    nearest.sort_by(f64::total_cmp);
    nearest[nearest.len() / 2]
}

/// A number in at most about 8 characters.
pub fn short(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i64).clamp(0, 6) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.2e}")
    }
}

/// Pixel scale of the text for a picture `width` px wide.
pub fn text_scale(width: usize) -> usize {
    if width >= 640 {
        2
    } else {
        1
    }
}

/// Draws `frame` into a `width` × `height` picture titled `title`; the colour bar
/// only if `colour_bar`.
pub fn draw(
    frame: &Frame,
    layout: &Layout,
    width: usize,
    height: usize,
    title: &str,
    colour_bar: bool,
) -> Canvas {
    let mut c = Canvas::new(width, height, BACKGROUND);
    let s = text_scale(width);
    let line = (GLYPH * s) as i64;
    let margin = 4 * s as i64;
    let top = line + 2 * margin;
    let bar_width = if colour_bar && layout.scale.is_some() {
        (GLYPH * s * 10) as i64
    } else {
        0
    };
    // The plot area and the world → pixel map (one scale for both axes).
    let (x0, y0) = (margin, top);
    let (x1, y1) = (width as i64 - margin - bar_width, height as i64 - margin);
    let (pw, ph) = ((x1 - x0).max(1) as f64, (y1 - y0).max(1) as f64);
    let ([u0, u1], [v0, v1]) = layout.window;
    let px_per_m = (pw / (u1 - u0)).min(ph / (v1 - v0));
    let cu = 0.5 * (u0 + u1);
    let cv = 0.5 * (v0 + v1);
    let cx = x0 as f64 + 0.5 * pw;
    let cy = y0 as f64 + 0.5 * ph;
    let to_px = |q: [f64; 3]| -> [f64; 3] {
        [
            cx + (q[0] - cu) * px_per_m,
            cy - (q[1] - cv) * px_per_m,
            q[2],
        ]
    };
    let r_px = (layout.radius * px_per_m).max(1.0);
    for (i, p) in frame.positions.iter().enumerate() {
        let q = to_px(layout.view.project(*p));
        let colour = match (&layout.scale, frame.values.get(i)) {
            (Some((range, _)), Some(&v)) => viridis(range.unit(v)),
            _ => PLAIN,
        };
        c.sphere(q[0], q[1], r_px, q[2], layout.radius, colour);
    }
    let toward = layout.view.basis()[2];
    for t in &frame.tools {
        let e1: [f64; 3] = std::array::from_fn(|d| t[1][d] - t[0][d]);
        let e2: [f64; 3] = std::array::from_fn(|d| t[2][d] - t[0][d]);
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let facing = if len > 0.0 {
            ((n[0] * toward[0] + n[1] * toward[1] + n[2] * toward[2]) / len).abs()
        } else {
            0.0
        };
        let shade = 0.45 + 0.55 * facing;
        c.tool_triangle(t.map(|p| to_px(layout.view.project(p))), shade);
    }
    c.composite_tools(TOOL, TOOL_ALPHA);
    // Keep the title and the bar clear of particles drawn past the plot area.
    c.fill_rect(0, 0, width as i64, top, BACKGROUND);
    c.fill_rect(x1, top, width as i64, height as i64, BACKGROUND);
    c.text(margin, margin, title, s, INK);
    if let (true, Some((range, label))) = (colour_bar, &layout.scale) {
        let bx = x1 + margin;
        let bw = (GLYPH * s) as i64 * 3 / 2;
        let (by0, by1) = (top + line + margin, y1 - line / 2);
        let name = if text_width(label, s) as i64 > bar_width - margin {
            label
                .chars()
                .take(((bar_width - margin) / line) as usize)
                .collect()
        } else {
            label.clone()
        };
        c.text(bx, top, &name, s, INK);
        for y in by0..by1 {
            let t = (by1 - 1 - y) as f64 / (by1 - by0 - 1).max(1) as f64;
            c.fill_rect(bx, y, bx + bw, y + 1, viridis(t));
        }
        let tx = bx + bw + margin;
        let mid = 0.5 * (range.min + range.max);
        for (v, y) in [
            (range.max, by0),
            (mid, (by0 + by1) / 2 - line / 2),
            (range.min, by1 - line),
        ] {
            c.text(tx, y, &short(v), s, INK);
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_a_lattice_and_short_numbers() {
        let mut pts = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                for k in 0..4 {
                    pts.push([i as f64 * 0.01, j as f64 * 0.01, k as f64 * 0.01]);
                }
            }
        }
        assert!((spacing(&pts) - 0.01).abs() < 1e-12);
        assert_eq!(short(0.05), "0.05");
        assert_eq!(short(1234.4), "1234");
        assert_eq!(short(2.5e6), "2.50e6");
        assert_eq!(short(-0.12346), "-0.1235");
    }
}
