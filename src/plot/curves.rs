//! [`learning_curves`]: training and held-out test return against steps, one colour per
//! group, a group's seeds as mean ± std ([`seed_statistics`]); see the [module docs](super).

use std::path::Path;

use anyhow::Result;
use hra_stats::sample_stats::{mean, std_dev};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::legend::{
    LEGEND_GAP, LEGEND_LEFT, LEGEND_PADDING, LEGEND_RIGHT, LEGEND_ROW_HEIGHT, LEGEND_SAMPLE,
    LegendEntry, draw_legend, legend_layout,
};
use super::{
    BAND_ALPHA, CAPTION_SIZE, CURVES_SIZE, DESC_SIZE, DrawResult, FONT_FAMILY, Figure, GREY,
    LABEL_SIZE, LEGEND_SIZE, PALETTE, fit_text, format_steps, format_value, render,
};

/// One run's curves, read from its `metrics.csv` and `eval.csv`. Every curve is a list of
/// `(global_step, value)` points in ascending step order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunCurves {
    /// The run's seed (shown in the legend of a single-run group).
    pub seed: u64,
    /// `metrics.csv`: `episode_return` (the running mean of recent training episodes); rows
    /// before the first finished episode are left out.
    pub train_return: Vec<(f64, f64)>,
    /// `eval.csv`, `split = test`: `return_mean` on held-out levels.
    pub test_return: Vec<(f64, f64)>,
    /// `eval.csv`, `split = train`: `return_mean` on the training levels.
    pub eval_train_return: Vec<(f64, f64)>,
}

/// Runs drawn as one experiment: one colour, one legend entry; several runs (seeds) are drawn
/// as their mean and a ± std band.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurveGroup {
    /// What the legend calls the group (e.g. the config's name); the seed count is appended.
    pub label: String,
    /// The runs, at least one.
    pub runs: Vec<RunCurves>,
}

/// The statistics of several seeds' curves at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedStatistic {
    /// The step (x).
    pub step: f64,
    /// Mean over seeds.
    pub mean: f64,
    /// Population standard deviation over seeds (0 for one seed).
    pub std: f64,
}

/// Writes the learning curves of `groups` to `out` (`.png` or `.svg`): training return and
/// held-out test return against environment steps, one colour per group, seeds of a group as
/// mean ± std (see the module documentation).
pub fn learning_curves(groups: &[CurveGroup], out: &Path) -> Result<()> {
    render(out, CURVES_SIZE, &CurvesFigure::new(groups))
}

/// `curve`'s value at `step` by linear interpolation between its neighbouring points; `None`
/// outside the curve's step range. `curve` is in ascending step order.
pub(super) fn interpolate(curve: &[(f64, f64)], step: f64) -> Option<f64> {
    let (first, last) = (curve.first()?, curve.last()?);
    if step < first.0 || step > last.0 {
        return None;
    }
    let i = curve.partition_point(|p| p.0 < step);
    let (x1, y1) = curve[i];
    if x1 == step || i == 0 {
        return Some(y1);
    }
    let (x0, y0) = curve[i - 1];
    Some(y0 + (y1 - y0) * (step - x0) / (x1 - x0))
}

/// Mean and population standard deviation of several seeds' curves at each step of the union of
/// their steps, restricted to the range every curve covers (from the latest first step to the
/// earliest last step); between a curve's own points its value is linearly interpolated.
///
/// Empty curves are left out (a seed that has no data yet). No overlap, or no curve with points,
/// gives an empty result. Curves need not be sorted.
pub fn seed_statistics(curves: &[&[(f64, f64)]]) -> Vec<SeedStatistic> {
    let sorted: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .filter(|c| !c.is_empty())
        .map(|c| {
            let mut c = c.to_vec();
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
            c
        })
        .collect();
    if sorted.is_empty() {
        return Vec::new();
    }
    let from = sorted.iter().map(|c| c[0].0).fold(f64::MIN, f64::max);
    let to = sorted
        .iter()
        .map(|c| c[c.len() - 1].0)
        .fold(f64::MAX, f64::min);
    let mut grid: Vec<f64> = sorted
        .iter()
        .flatten()
        .map(|p| p.0)
        .filter(|x| (from..=to).contains(x))
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    grid.into_iter()
        .filter_map(|step| {
            let values: Vec<f64> = sorted
                .iter()
                .map(|c| interpolate(c, step))
                .collect::<Option<_>>()?;
            Some(SeedStatistic {
                step,
                mean: mean(&values),
                std: std_dev(&values),
            })
        })
        .collect()
}

/// The legend text of a group: its label and what its line and band are.
pub fn legend_label(group: &CurveGroup) -> String {
    match group.runs.as_slice() {
        [] => group.label.clone(),
        [run] => format!("{} (seed {})", group.label, run.seed),
        runs => {
            let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            let what = if seeds.len() == runs.len() {
                "seeds"
            } else {
                "runs"
            };
            format!("{} ({} {what}, mean ± std)", group.label, runs.len())
        }
    }
}

/// One line of a panel: a group's mean (or single run) and, for several runs, its band.
struct Line {
    colour: RGBColor,
    points: Vec<SeedStatistic>,
    /// Draw the ± std band (several runs, and the curve asks for it).
    band: bool,
    dashed: bool,
    markers: bool,
}

/// What a panel shows.
pub(super) struct Panel {
    caption: &'static str,
    y_desc: &'static str,
    lines: Vec<Line>,
    /// Shown in the middle of an empty panel.
    empty_message: &'static str,
}

impl Panel {
    /// The y range covering every line and band: from 0 (or below, for negative data) to a
    /// little above the highest value.
    pub(super) fn y_range(&self) -> (f64, f64) {
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for line in &self.lines {
            for p in &line.points {
                let spread = if line.band { p.std } else { 0.0 };
                low = low.min(p.mean - spread);
                high = high.max(p.mean + spread);
            }
        }
        if !low.is_finite() || !high.is_finite() {
            return (0.0, 1.0);
        }
        let span = high - low;
        if low >= 0.0 {
            low = 0.0;
        } else {
            low -= 0.05 * span.max(1e-9);
        }
        if high - low < 1e-9 {
            high = low + low.abs().max(1.0);
        }
        (low, high + 0.05 * (high - low))
    }
}

/// Everything [`learning_curves`] draws, computed once for either backend.
pub(super) struct CurvesFigure {
    pub(super) panels: [Panel; 2],
    pub(super) legend: Vec<LegendEntry>,
    pub(super) x_max: f64,
}

impl CurvesFigure {
    pub(super) fn new(groups: &[CurveGroup]) -> Self {
        let mut train = Vec::new();
        let mut test = Vec::new();
        let mut legend = Vec::new();
        let mut any_eval = false;
        for (i, group) in groups.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let several = group.runs.len() > 1;
            let stats = |pick: fn(&RunCurves) -> &Vec<(f64, f64)>| {
                let curves: Vec<&[(f64, f64)]> =
                    group.runs.iter().map(|r| pick(r).as_slice()).collect();
                seed_statistics(&curves)
            };
            let line = |points, band, dashed, markers| Line {
                colour,
                points,
                band: band && several,
                dashed,
                markers,
            };
            let train_points = stats(|r| &r.train_return);
            let few = train_points.len() < 25;
            train.push(line(train_points, true, false, few));
            let test_points = stats(|r| &r.test_return);
            let eval_train_points = stats(|r| &r.eval_train_return);
            any_eval |= !test_points.is_empty() || !eval_train_points.is_empty();
            test.push(line(eval_train_points, false, true, false));
            test.push(line(test_points, true, false, true));
            legend.push(LegendEntry {
                colour,
                text: legend_label(group),
                band: several,
                dashed: false,
                keep_with_next: false,
            });
        }
        if any_eval {
            legend.push(LegendEntry {
                colour: GREY,
                text: "evaluation on test levels".into(),
                band: false,
                dashed: false,
                keep_with_next: true,
            });
            legend.push(LegendEntry {
                colour: GREY,
                text: "evaluation on training levels".into(),
                band: false,
                dashed: true,
                keep_with_next: false,
            });
        }
        let x_max = train
            .iter()
            .chain(&test)
            .flat_map(|l| l.points.last())
            .map(|p| p.step)
            .fold(0.0, f64::max);
        Self {
            panels: [
                Panel {
                    caption: "training return",
                    y_desc: "episode return (running mean)",
                    lines: train,
                    empty_message: "no finished training episode yet",
                },
                Panel {
                    caption: "held-out test return",
                    y_desc: "mean evaluation return",
                    lines: test,
                    empty_message: "no evaluation yet (eval.csv is absent or empty)",
                },
            ],
            legend,
            // 2 % room on the right, so the last point's marker is not cut in half.
            x_max: if x_max > 0.0 { x_max * 1.02 } else { 1.0 },
        }
    }
}

impl Figure for CurvesFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (width, height) = root.dim_in_pixel();
        let legend_style = (FONT_FAMILY, LEGEND_SIZE).into_font().color(&BLACK);
        // An entry never grows wider than a legend row: a longer label is shortened.
        let longest_text =
            width.saturating_sub((LEGEND_LEFT + LEGEND_SAMPLE + LEGEND_GAP + LEGEND_RIGHT) as u32);
        let legend = self
            .legend
            .iter()
            .map(|e| {
                Ok(LegendEntry {
                    text: fit_text(root, &e.text, &legend_style, longest_text)?,
                    ..e.clone()
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let layout = legend_layout(root, &legend, &legend_style, width)?;
        let legend_height = layout.rows * LEGEND_ROW_HEIGHT + 2 * LEGEND_PADDING;
        let (charts, legend_area) =
            root.split_vertically(height.saturating_sub(legend_height) as i32);
        let panel_areas = charts.split_evenly((1, 2));
        for (panel, area) in self.panels.iter().zip(&panel_areas) {
            self.draw_panel(panel, area)?;
        }
        draw_legend(&legend_area, &legend, &layout, &legend_style)
    }
}

impl CurvesFigure {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        area: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let (y_low, y_high) = panel.y_range();
        let mut chart = ChartBuilder::on(area)
            .caption(panel.caption, (FONT_FAMILY, CAPTION_SIZE))
            .margin(10)
            .margin_right(30)
            .x_label_area_size(46)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..self.x_max, y_low..y_high)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("environment steps")
            .y_desc(panel.y_desc)
            .axis_desc_style((FONT_FAMILY, DESC_SIZE))
            .label_style((FONT_FAMILY, LABEL_SIZE).into_font().color(&BLACK))
            .x_labels(7)
            .y_labels(7)
            .x_label_formatter(&|v| format_steps(*v))
            .y_label_formatter(&|v| format_value(*v))
            .draw()?;
        // Bands first, so that no band covers another group's line.
        for line in panel.lines.iter().filter(|l| l.band && l.points.len() > 1) {
            let upper = line.points.iter().map(|p| (p.step, p.mean + p.std));
            let lower = line.points.iter().rev().map(|p| (p.step, p.mean - p.std));
            chart.draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                line.colour.mix(BAND_ALPHA).filled(),
            )))?;
        }
        for line in &panel.lines {
            let points: Vec<(f64, f64)> = line.points.iter().map(|p| (p.step, p.mean)).collect();
            let style = line.colour.stroke_width(2);
            if line.dashed {
                chart.draw_series(DashedLineSeries::new(points.clone(), 7, 5, style))?;
            } else {
                chart.draw_series(LineSeries::new(points.clone(), style))?;
            }
            if line.markers || points.len() == 1 {
                chart.draw_series(
                    points
                        .iter()
                        .map(|&p| Circle::new(p, 3, line.colour.filled())),
                )?;
            }
        }
        if panel.lines.iter().all(|l| l.points.is_empty()) {
            let style = (FONT_FAMILY, DESC_SIZE)
                .into_font()
                .color(&GREY)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let middle = (self.x_max / 2.0, (y_low + y_high) / 2.0);
            chart.draw_series(std::iter::once(Text::new(
                panel.empty_message,
                middle,
                style,
            )))?;
        }
        Ok(())
    }
}
