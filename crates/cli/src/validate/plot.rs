//! SVG plots (plotters): named curves on linear or log–log axes.

use plotters::prelude::*;

use super::Plot;

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(p: &Plot, axis: usize) -> (f64, f64) {
    let vals = p
        .curves
        .iter()
        .flat_map(|c| c.1.iter())
        .map(|q| if axis == 0 { q.0 } else { q.1 })
        .filter(|v| v.is_finite() && (!p.log || *v > 0.0));
    let (mut lo, mut hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if p.log {
        lo /= 1.5;
        hi *= 1.5;
    } else {
        let pad = 0.05 * (hi - lo).max(1e-12 * hi.abs().max(1e-300));
        lo -= pad;
        hi += pad;
    }
    (lo, hi)
}

/// Writes `plot` to `path` as SVG.
pub fn write_svg(
    plot: &Plot,
    path: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let root = SVGBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (x0, x1) = range(plot, 0);
    let (y0, y1) = range(plot, 1);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(plot.x_label.as_str())
                .y_desc(plot.y_label.as_str())
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (name, pts, line)) in plot.curves.iter().enumerate() {
                let col = COLOURS[i % COLOURS.len()];
                let pts: Vec<(f64, f64)> = pts
                    .iter()
                    .cloned()
                    .filter(|(x, y)| {
                        x.is_finite() && y.is_finite() && (!plot.log || (*x > 0.0 && *y > 0.0))
                    })
                    .collect();
                if *line {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
                        .map_err(|e| e.to_string())?
                        .label(name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
                    if plot.log {
                        chart
                            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, col.filled())))
                            .map_err(|e| e.to_string())?;
                    }
                } else {
                    chart
                        .draw_series(pts.iter().map(|p| Circle::new(*p, 2, col.filled())))
                        .map_err(|e| e.to_string())?
                        .label(name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, col.filled()));
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(plot.title.as_str(), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70);
    if plot.log {
        draw!(builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?);
    } else {
        draw!(builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?);
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
