//! [`length_histogram`]: the episode lengths of `hra eval --histogram`.

use std::path::Path;

use anyhow::{Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    CAPTION_SIZE, DESC_SIZE, DrawResult, FONT_FAMILY, Figure, HISTOGRAM_SIZE, LABEL_SIZE, PALETTE,
    fit_text, format_count, format_value, render,
};

/// Writes a histogram of episode lengths to `out` (`.png` or `.svg`): bar `i` spans
/// `edges[i]..edges[i + 1]` and is `counts[i]` episodes high.
///
/// `edges` must be strictly ascending and one longer than `counts` (an error otherwise).
pub fn length_histogram(edges: &[f64], counts: &[u64], title: &str, out: &Path) -> Result<()> {
    if counts.is_empty() || edges.len() != counts.len() + 1 {
        bail!(
            "histogram of {}: {} bin edges for {} counts (need one edge more than counts, and one count at least)",
            out.display(),
            edges.len(),
            counts.len()
        );
    }
    if edges.iter().any(|e| !e.is_finite()) || edges.windows(2).any(|w| w[0] >= w[1]) {
        bail!(
            "histogram of {}: bin edges must be finite and strictly ascending",
            out.display()
        );
    }
    render(
        out,
        HISTOGRAM_SIZE,
        &HistogramFigure {
            edges,
            counts,
            title,
        },
    )
}

/// What [`length_histogram`] draws.
struct HistogramFigure<'a> {
    edges: &'a [f64],
    counts: &'a [u64],
    title: &'a str,
}

impl Figure for HistogramFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let Self {
            edges,
            counts,
            title,
        } = *self;
        let (x_min, x_max) = (edges[0], edges[edges.len() - 1]);
        let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
        // A long title gets a smaller font, down to the tick labels' size, then is shortened.
        let max_width = root.dim_in_pixel().0.saturating_sub(40);
        let full_style = TextStyle::from((FONT_FAMILY, CAPTION_SIZE).into_font());
        let (full_width, _) = root.estimate_text_size(title, &full_style)?;
        let caption_size = if full_width > max_width {
            (CAPTION_SIZE * f64::from(max_width) / f64::from(full_width)).max(LABEL_SIZE)
        } else {
            CAPTION_SIZE
        };
        let caption_style = TextStyle::from((FONT_FAMILY, caption_size).into_font());
        let title = fit_text(root, title, &caption_style, max_width)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, caption_style)
            .margin(12)
            .margin_right(28)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(x_min..x_max, 0f64..top)?;
        let label_style = (FONT_FAMILY, LABEL_SIZE).into_font().color(&BLACK);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("episode length (steps)")
            .y_desc("episodes")
            .axis_desc_style((FONT_FAMILY, DESC_SIZE))
            .label_style(label_style)
            .x_labels(10)
            .y_labels(8)
            .x_label_formatter(&|v| format_value(*v))
            .y_label_formatter(&|v| format_count(*v))
            .draw()?;
        let colour = PALETTE[0];
        chart.draw_series(edges.windows(2).zip(counts).map(|(w, &c)| {
            Rectangle::new([(w[0], 0.0), (w[1], c as f64)], colour.mix(0.75).filled())
        }))?;
        // White outlines separate the bars, where the bars are wide enough to keep some colour.
        let plot_width = f64::from(chart.plotting_area().dim_in_pixel().0);
        let narrowest = edges
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        if narrowest / (x_max - x_min) * plot_width >= 6.0 {
            chart.draw_series(edges.windows(2).zip(counts).filter(|(_, c)| **c > 0).map(
                |(w, &c)| Rectangle::new([(w[0], 0.0), (w[1], c as f64)], WHITE.stroke_width(1)),
            ))?;
        }
        Ok(())
    }
}
