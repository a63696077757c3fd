//! SVG line charts with plotters, rendered into a string so that the caller can write them atomically.

use anyhow::{Result, anyhow};
use plotters::prelude::*;

/// One named curve of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend label.
    pub label: String,
    /// The points, in increasing x.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, axis labels and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The caption above the panel.
    pub title: String,
    /// The x-axis label.
    pub x_label: String,
    /// The y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// The colours of successive curves; five are enough for Fig. 2 (L and four S laws).
const COLOURS: [RGBColor; 5] = [BLACK, RED, BLUE, GREEN, MAGENTA];

/// Renders panels stacked vertically into one SVG document.
pub fn render(panels: &[Panel], width: u32, panel_height: u32) -> Result<String> {
    let mut svg = String::new();
    {
        let height = panel_height * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let areas = root.split_evenly((panels.len(), 1));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    Ok(svg)
}

/// Draws one panel with a margin around the data range, so that flat curves stay visible.
fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
) -> Result<()> {
    let all = panel.series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return Err(anyhow!("plot {}: no points", panel.title));
    }
    let pad = ((y1 - y0) * 0.05).max(1e-12);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| anyhow!("plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    for (i, s) in panel.series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                colour.stroke_width(1),
            ))
            .map_err(|e| anyhow!("plot: {e}"))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}
