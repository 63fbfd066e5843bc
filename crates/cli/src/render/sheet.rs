//! The contact sheet: up to [`MAX_TILES`] of the rendered frames (the first, the last
//! and evenly spaced ones between) as small pictures in rows of [`COLUMNS`], under a
//! header that names the run, the view and the colour scale.

use super::canvas::{Canvas, GLYPH};
use super::frames::Frame;
use super::picture::{draw, short, Layout};

/// Most frames on a sheet.
pub const MAX_TILES: usize = 16;
/// Pictures per row.
pub const COLUMNS: usize = 4;
/// Size of one picture, px.
pub const TILE: (usize, usize) = (320, 240);

/// Which of `n` frames go on the sheet (indices in order, first and last included).
pub fn pick(n: usize) -> Vec<usize> {
    if n <= MAX_TILES {
        return (0..n).collect();
    }
    let mut k: Vec<usize> = (0..MAX_TILES)
        .map(|i| (i * (n - 1) + (MAX_TILES - 1) / 2) / (MAX_TILES - 1))
        .collect();
    k.dedup();
    k
}

/// The sheet of `frames` (the ones picked), titled `name`.
pub fn contact_sheet(frames: &[&Frame], layout: &Layout, name: &str) -> Canvas {
    let cols = COLUMNS.min(frames.len()).max(1);
    let rows = frames.len().div_ceil(cols).max(1);
    let header = GLYPH + 8;
    let (tw, th) = TILE;
    let mut sheet = Canvas::new(cols * tw, header + rows * th, [255; 3]);
    let mut title = format!("{name}  view {}", layout.view.name());
    if let Some((range, label)) = &layout.scale {
        title.push_str(&format!(
            "  {label} from {} (dark) to {} (bright)",
            short(range.min),
            short(range.max)
        ));
    }
    sheet.text(4, 4, &title, 1, [20; 3]);
    for (i, f) in frames.iter().enumerate() {
        let tile = draw(
            f,
            layout,
            tw,
            th,
            &format!("t = {} s", short(f.time)),
            false,
        );
        let (x, y) = ((i % cols) * tw, header + (i / cols) * th);
        sheet.blit(&tile, x, y);
        // A thin frame between the pictures.
        sheet.fill_rect(x as i64, y as i64, (x + tw) as i64, y as i64 + 1, [200; 3]);
        sheet.fill_rect(x as i64, y as i64, x as i64 + 1, (y + th) as i64, [200; 3]);
    }
    sheet
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_first_last_and_spread() {
        assert_eq!(pick(3), vec![0, 1, 2]);
        let k = pick(41);
        assert_eq!(k.len(), MAX_TILES);
        assert_eq!((k[0], k[MAX_TILES - 1]), (0, 40));
        assert!(k.windows(2).all(|w| w[1] > w[0]));
    }
}
