//! [`performance_profiles`]: rliable's run-score distributions of `hra report`.

use std::path::Path;

use anyhow::{Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    BAND_ALPHA, CAPTION_SIZE, DESC_SIZE, DrawResult, FONT_FAMILY, Figure, LABEL_SIZE, LEGEND_SIZE,
    PALETTE, PROFILE_SIZE, format_value, render,
};

/// One label's curve in [`performance_profiles`]: at each threshold τ, the fraction of runs
/// scoring above τ and its pointwise 95 % interval.
pub struct ProfileCurve<'a> {
    /// The label (legend entry).
    pub label: &'a str,
    /// The thresholds τ, ascending.
    pub taus: &'a [f64],
    /// The fraction of runs with a score above each τ.
    pub fraction: &'a [f64],
    /// The interval's lower ends.
    pub low: &'a [f64],
    /// The interval's upper ends.
    pub high: &'a [f64],
}

/// Writes performance profiles to `out` (`.png` or `.svg`), rliable's run-score distributions:
/// per label a line of the fraction of runs above τ against τ, over a band of its pointwise
/// 95 % interval, one colour per label. Every curve needs the same number of points in each of
/// its four series (an error otherwise).
pub fn performance_profiles(curves: &[ProfileCurve], out: &Path) -> Result<()> {
    if curves.is_empty() {
        bail!("performance profiles {}: no curves", out.display());
    }
    for c in curves {
        let n = c.taus.len();
        if n == 0 || [c.fraction.len(), c.low.len(), c.high.len()] != [n; 3] {
            bail!(
                "performance profiles {}: {}: {} thresholds, {} fractions, {} lower and {} upper ends",
                out.display(),
                c.label,
                n,
                c.fraction.len(),
                c.low.len(),
                c.high.len()
            );
        }
    }
    render(out, PROFILE_SIZE, &ProfileFigure { curves })
}

/// What [`performance_profiles`] draws.
struct ProfileFigure<'a> {
    curves: &'a [ProfileCurve<'a>],
}

impl Figure for ProfileFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (x_min, x_max) = self
            .curves
            .iter()
            .flat_map(|c| c.taus.iter().copied())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (x_min, x_max) = if x_max > x_min {
            (x_min, x_max)
        } else {
            (0.0, 1.0)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(
                "performance profiles: fraction of runs with score > τ",
                (FONT_FAMILY, CAPTION_SIZE),
            )
            .margin(10)
            .margin_right(30)
            .x_label_area_size(46)
            .y_label_area_size(70)
            .build_cartesian_2d(x_min..x_max, 0f64..1.02)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("normalized score τ")
            .y_desc("fraction of runs > τ")
            .axis_desc_style((FONT_FAMILY, DESC_SIZE))
            .label_style((FONT_FAMILY, LABEL_SIZE).into_font().color(&BLACK))
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| format_value(*v))
            .y_label_formatter(&|v| format_value(*v))
            .draw()?;
        // Bands first, so that no band covers another label's line.
        for (i, c) in self.curves.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let upper = c.taus.iter().copied().zip(c.high.iter().copied());
            let lower = c.taus.iter().copied().zip(c.low.iter().copied()).rev();
            chart.draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                colour.mix(BAND_ALPHA).filled(),
            )))?;
        }
        for (i, c) in self.curves.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let points: Vec<(f64, f64)> = c
                .taus
                .iter()
                .copied()
                .zip(c.fraction.iter().copied())
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(c.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT_FAMILY, LEGEND_SIZE).into_font().color(&BLACK))
            .draw()
    }
}
