//! [`aggregate_intervals`]: `hra report`'s point estimates with their intervals, one panel per
//! statistic.

use std::path::Path;

use anyhow::{Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    CAPTION_SIZE, DrawResult, FONT_FAMILY, Figure, LABEL_SIZE, PALETTE, format_value, render,
};

/// One statistic's panel of [`aggregate_intervals`]: its name and, per label, `(point, low, high)`.
pub struct IntervalPanel<'a> {
    /// The statistic's name, the panel's caption (e.g. `IQM`).
    pub name: &'a str,
    /// Per label (in the labels' order): the point estimate and its interval's ends.
    pub estimates: Vec<(f64, f64, f64)>,
}

/// Writes an interval plot to `out` (`.png` or `.svg`): one panel per statistic side by side,
/// one row per label (the first on top), a dot at the point estimate and a horizontal bar over
/// its interval, one colour per label. Every panel needs one estimate per label.
pub fn aggregate_intervals(labels: &[String], panels: &[IntervalPanel], out: &Path) -> Result<()> {
    if labels.is_empty() || panels.is_empty() {
        bail!(
            "interval plot {}: no labels or no statistics",
            out.display()
        );
    }
    if let Some(p) = panels.iter().find(|p| p.estimates.len() != labels.len()) {
        bail!(
            "interval plot {}: {} estimates of {} for {} labels",
            out.display(),
            p.estimates.len(),
            p.name,
            labels.len()
        );
    }
    let height = 110 + 46 * labels.len() as u32;
    render(out, (1200, height), &IntervalFigure { labels, panels })
}

/// What [`aggregate_intervals`] draws.
struct IntervalFigure<'a> {
    labels: &'a [String],
    panels: &'a [IntervalPanel<'a>],
}

impl Figure for IntervalFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let label_font = (FONT_FAMILY, LABEL_SIZE).into_font();
        let label_text = TextStyle::from(label_font.clone());
        let mut label_width = 0;
        for l in self.labels {
            label_width = label_width.max(root.estimate_text_size(l, &label_text)?.0);
        }
        let (width, _) = root.dim_in_pixel();
        let label_area = (label_width + 16).min(width / 3);
        let panel_width = (width - label_area) / self.panels.len() as u32;
        let n = self.labels.len();
        for (i, panel) in self.panels.iter().enumerate() {
            let left = if i == 0 {
                0
            } else {
                label_area + panel_width * i as u32
            };
            let right = label_area + panel_width * (i as u32 + 1);
            let area = root
                .clone()
                .shrink((left, 0), (right - left, root.dim_in_pixel().1));
            let (mut lo, mut hi) = panel
                .estimates
                .iter()
                .flat_map(|&(p, l, h)| [p, l, h])
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            }
            let pad = if hi > lo { (hi - lo) * 0.08 } else { 0.5 };
            let mut chart = ChartBuilder::on(&area)
                .caption(panel.name, (FONT_FAMILY, CAPTION_SIZE))
                .margin(10)
                .margin_right(20)
                .x_label_area_size(40)
                .y_label_area_size(if i == 0 { label_area } else { 0 })
                .build_cartesian_2d(lo - pad..hi + pad, (0..(n - 1).max(1)).into_segmented())?;
            let labels = self.labels;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .light_line_style(TRANSPARENT)
                .bold_line_style(RGBColor(225, 225, 225))
                .label_style(label_font.clone().color(&BLACK))
                .x_labels(5)
                .y_labels(n)
                .x_label_formatter(&|v| format_value(*v))
                .y_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(r) if *r < n => labels[n - 1 - r].clone(),
                    _ => String::new(),
                })
                .draw()?;
            for (j, &(point, low, high)) in panel.estimates.iter().enumerate() {
                let colour = PALETTE[j % PALETTE.len()];
                let row = SegmentValue::CenterOf(n - 1 - j);
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(low, row.clone()), (high, row.clone())],
                    colour.mix(0.6).stroke_width(8),
                )))?;
                chart.draw_series(std::iter::once(Circle::new(
                    (point, row),
                    6,
                    colour.filled(),
                )))?;
            }
        }
        Ok(())
    }
}
