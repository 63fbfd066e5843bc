//! An RGB image with a depth buffer: shaded particle discs, tool triangles blended
//! over them, rectangles, 8×8 bitmap text (the public-domain `font8x8` glyphs, so no
//! system font is needed), and PNG output.

use std::path::Path;

/// 8-bit RGB.
pub type Rgb = [u8; 3];

/// Glyph size of the bitmap font, px (before scaling).
pub const GLYPH: usize = 8;

/// The picture being drawn.
pub struct Canvas {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    rgb: Vec<Rgb>,
    /// Depth of the nearest particle surface drawn at each pixel (larger is nearer).
    depth: Vec<f32>,
    /// Depth and brightness of the nearest tool surface at each pixel.
    tool_depth: Vec<f32>,
    tool_shade: Vec<f32>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        let n = width * height;
        Self {
            width,
            height,
            rgb: vec![background; n],
            depth: vec![f32::NEG_INFINITY; n],
            tool_depth: vec![f32::NEG_INFINITY; n],
            tool_shade: vec![0.0; n],
        }
    }

    /// The colour at (x, y).
    #[cfg(test)]
    pub fn pixel(&self, x: usize, y: usize) -> Rgb {
        self.rgb[y * self.width + x]
    }

    /// Fills the rectangle [x0, x1) × [y0, y1).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.max(0)..y1.min(self.height as i64) {
            for x in x0.max(0)..x1.min(self.width as i64) {
                self.rgb[y as usize * self.width + x as usize] = c;
            }
        }
    }

    /// A sphere seen from the front: a disc of radius `r` px at (`cx`, `cy`) whose
    /// depth bulges by `depth_radius` towards the viewer at its centre, shaded
    /// brighter where it faces the viewer; drawn where it is nearer than what is there.
    pub fn sphere(&mut self, cx: f64, cy: f64, r: f64, depth: f64, depth_radius: f64, c: Rgb) {
        let x0 = (cx - r).floor().max(0.0) as i64;
        let x1 = ((cx + r).ceil() as i64).min(self.width as i64 - 1);
        let y0 = (cy - r).floor().max(0.0) as i64;
        let y1 = ((cy + r).ceil() as i64).min(self.height as i64 - 1);
        let r2 = r * r;
        for y in y0..=y1 {
            let dy = y as f64 + 0.5 - cy;
            for x in x0..=x1 {
                let dx = x as f64 + 0.5 - cx;
                let d2 = dx * dx + dy * dy;
                if d2 > r2 {
                    continue;
                }
                let nz = (1.0 - d2 / r2).sqrt();
                let z = (depth + nz * depth_radius) as f32;
                let k = y as usize * self.width + x as usize;
                if z > self.depth[k] {
                    self.depth[k] = z;
                    let s = 0.55 + 0.45 * nz;
                    self.rgb[k] = c.map(|v| (v as f64 * s).round() as u8);
                }
            }
        }
    }

    /// A triangle of a tool surface, vertices (x px, y px, depth); `shade` in 0…1.
    pub fn tool_triangle(&mut self, p: [[f64; 3]; 3], shade: f64) {
        let area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        let longest = (0..3)
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % 3]);
                ((a[0] - b[0]).hypot(a[1] - b[1]), i)
            })
            .fold((0.0, 0), |m, e| if e.0 > m.0 { e } else { m });
        if area.abs() < 0.5 * longest.0.max(1.0) {
            // Seen edge-on (a plane or a face parallel to the view): its longest
            // edge as a line, so walls and the ground still show.
            let (a, b) = (p[longest.1], p[(longest.1 + 1) % 3]);
            let steps = longest.0.ceil().max(1.0) as usize;
            for s in 0..=steps {
                let t = s as f64 / steps as f64;
                let q: [f64; 3] = std::array::from_fn(|d| a[d] + (b[d] - a[d]) * t);
                self.tool_pixel(q[0].floor() as i64, q[1].floor() as i64, q[2], 0.35);
            }
            return;
        }
        let xs = p.map(|q| q[0]);
        let ys = p.map(|q| q[1]);
        let x0 = xs
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as i64;
        let x1 = (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as i64)
            .min(self.width as i64 - 1);
        let y0 = ys
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as i64;
        let y1 = (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as i64)
            .min(self.height as i64 - 1);
        for y in y0..=y1 {
            let py = y as f64 + 0.5;
            for x in x0..=x1 {
                let px = x as f64 + 0.5;
                let w: [f64; 3] = std::array::from_fn(|i| {
                    let (a, b) = (p[(i + 1) % 3], p[(i + 2) % 3]);
                    ((b[0] - a[0]) * (py - a[1]) - (px - a[0]) * (b[1] - a[1])) / area
                });
                if w.iter().all(|&v| v >= -1e-9) {
                    let z = w[0] * p[0][2] + w[1] * p[1][2] + w[2] * p[2][2];
                    self.tool_pixel(x, y, z, shade);
                }
            }
        }
    }

    fn tool_pixel(&mut self, x: i64, y: i64, z: f64, shade: f64) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let k = y as usize * self.width + x as usize;
        if z as f32 > self.tool_depth[k] {
            self.tool_depth[k] = z as f32;
            self.tool_shade[k] = shade as f32;
        }
    }

    /// Blends the nearest tool surface (colour `c` times its shade) over every pixel
    /// where it is nearer than the particles, with opacity `alpha`.
    pub fn composite_tools(&mut self, c: Rgb, alpha: f64) {
        for k in 0..self.rgb.len() {
            if self.tool_depth[k] > self.depth[k] {
                let s = self.tool_shade[k] as f64;
                let under = self.rgb[k];
                self.rgb[k] = std::array::from_fn(|d| {
                    (under[d] as f64 * (1.0 - alpha) + c[d] as f64 * s * alpha).round() as u8
                });
            }
        }
    }

    /// Draws `text` with its top-left corner at (x, y), each font pixel `scale` px.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, c: Rgb) {
        let scale = scale.max(1) as i64;
        for (i, ch) in text.chars().enumerate() {
            let code = ch as usize;
            let glyph = if code < 128 {
                font8x8::legacy::BASIC_LEGACY[code]
            } else {
                font8x8::legacy::BASIC_LEGACY['?' as usize]
            };
            let gx = x + i as i64 * GLYPH as i64 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..GLYPH {
                    if bits >> col & 1 == 1 {
                        let px = gx + col as i64 * scale;
                        let py = y + row as i64 * scale;
                        self.fill_rect(px, py, px + scale, py + scale, c);
                    }
                }
            }
        }
    }

    /// Copies `other` with its top-left corner at (x, y).
    pub fn blit(&mut self, other: &Canvas, x: usize, y: usize) {
        for row in 0..other.height.min(self.height.saturating_sub(y)) {
            let w = other.width.min(self.width.saturating_sub(x));
            let dst = (y + row) * self.width + x;
            self.rgb[dst..dst + w].copy_from_slice(&other.rgb[row * other.width..][..w]);
        }
    }

    /// Writes the picture as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), String> {
        let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut enc = png::Encoder::new(
            std::io::BufWriter::new(file),
            self.width as u32,
            self.height as u32,
        );
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        let bytes: Vec<u8> = self.rgb.iter().flatten().copied().collect();
        enc.write_header()
            .and_then(|mut w| w.write_image_data(&bytes))
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Width in px of `text` at `scale`.
pub fn text_width(text: &str, scale: usize) -> usize {
    text.chars().count() * GLYPH * scale.max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearer_wins_and_tools_blend_only_in_front() {
        let mut c = Canvas::new(20, 10, [255; 3]);
        c.sphere(5.0, 5.0, 3.0, 0.0, 1.0, [200, 0, 0]);
        c.sphere(6.0, 5.0, 3.0, 5.0, 1.0, [0, 0, 200]);
        // The nearer (blue) disc covers the shared pixels.
        let p = c.pixel(6, 5);
        assert!(p[2] > 0 && p[0] == 0, "{p:?}");
        // A tool triangle behind the discs changes nothing there, in front it shows.
        c.tool_triangle(
            [[0.0, 0.0, -10.0], [20.0, 0.0, -10.0], [0.0, 10.0, -10.0]],
            1.0,
        );
        c.composite_tools([0, 0, 0], 0.5);
        assert_eq!(c.pixel(6, 5), p);
        assert_eq!(c.pixel(15, 1), [128; 3]);
        c.text(0, 0, "8", 1, [0; 3]);
        assert!((0..8).any(|x| c.pixel(x, 1) == [0; 3]));
    }
}
