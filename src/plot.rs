//! Plots of runs: learning curves, episode-length histograms and the interval plots of `hra
//! report` ([`aggregate_intervals`]), as PNG or SVG (plotters).
//!
//! The functions here take data that is already read and parsed ([`CurveGroup`], bin edges and
//! counts), so every command that has such data (`hra plot`, the trainer's `curves.png`, `hra
//! eval`) draws it the same way. Reading run directories is `commands::plot`'s job.
//!
//! Conventions of every figure:
//!
//! - The output format follows the file name: `.png` (a bitmap of [`CURVES_SIZE`] or
//!   [`HISTOGRAM_SIZE`] pixels) or `.svg`; any other name is an [`InputError`] naming `--out`.
//! - Text is drawn with the DejaVu Sans font compiled into the binary (`assets/fonts`), so the
//!   output looks the same on every machine and needs no system font library.
//! - Step axes are labelled 0, 50k, 1.5M…; white background; colours from the Okabe–Ito
//!   palette (distinguishable with the common colour-vision deficiencies), reused after seven.
//!
//! # Learning curves
//!
//! [`learning_curves`] draws two panels side by side:
//!
//! - **training return**: `metrics.csv`'s `episode_return` against `global_step`. That column is
//!   already the running mean over the last `log.episode_window` training episodes, so it is
//!   drawn as it is, without further smoothing.
//! - **held-out test return**: `eval.csv`'s `return_mean` of `split = test` (solid, with dots at
//!   the evaluations) and of `split = train` (dashed, same colour): the vertical distance between
//!   a group's dashed and solid line is its generalization gap.
//!
//! A group of several seeds is drawn as the mean over seeds and a shaded band of ± one standard
//! deviation across seeds (population standard deviation, so with two seeds the band runs
//! exactly from one seed to the other); the legend says so, e.g. `hra-avg (3 seeds, mean ±
//! std)`. Seeds whose curves have different step grids are linearly interpolated onto the union
//! of their steps, restricted to the steps every seed reached ([`seed_statistics`]); seeds of one
//! config share the grid, and then nothing is interpolated. The train split of the evaluation
//! is drawn as the mean line only (no band), to keep the panel readable.
//!
//! The legend sits in a strip below both panels, so it never covers data.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::InputError;

/// Pixel size (width, height) of a [`learning_curves`] PNG (and the view box of its SVG).
pub const CURVES_SIZE: (u32, u32) = (1200, 500);

/// Pixel size (width, height) of a [`length_histogram`] PNG (and the view box of its SVG).
pub const HISTOGRAM_SIZE: (u32, u32) = (800, 500);

/// DejaVu Sans 2.37 (assets/fonts/LICENSE-DejaVu.txt), the font of every plot.
static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The family name the font is registered under: plotters' default family, so every text of a
/// chart (also the ones we do not style ourselves) finds it.
const FONT_FAMILY: &str = "sans-serif";

/// The Okabe–Ito palette without its yellow (too light on white), in the order used for groups.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// Grey of the legend's line-style key, the grid and secondary text.
const GREY: RGBColor = RGBColor(90, 90, 90);

/// Opacity of a seed band's fill.
const BAND_ALPHA: f64 = 0.18;

/// Font sizes in pixels.
const CAPTION_SIZE: f64 = 20.0;
const LABEL_SIZE: f64 = 14.0;
const DESC_SIZE: f64 = 15.0;
const LEGEND_SIZE: f64 = 14.0;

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

/// The image formats a plot can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// A bitmap, PNG-encoded.
    Png,
    /// Scalable vector graphics.
    Svg,
}

impl ImageFormat {
    /// The format named by `path`'s extension (`.png` or `.svg`, any case); any other is an
    /// [`InputError`] naming `--out` and the fix.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            Some(other) => Err(InputError::new(format!(
                "--out {}: cannot write .{other} images; name the file .png or .svg",
                path.display()
            ))),
            None => Err(InputError::new(format!(
                "--out {}: no file extension; name the file .png or .svg",
                path.display()
            ))),
        }
    }
}

/// Registers the bundled font with plotters (once per process).
fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the bundled font assets/fonts/DejaVuSans.ttf does not parse (rebuild hra)")
    }
}

/// Creates `out`'s parent directory if needed.
fn create_parent(out: &Path) -> Result<()> {
    match out.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the directory of {}", out.display())),
        _ => Ok(()),
    }
}

/// Turns a plotters error into an error naming the file being drawn.
fn drawing_error<E: std::error::Error + Send + Sync>(
    out: &Path,
) -> impl FnOnce(DrawingAreaErrorKind<E>) -> anyhow::Error + '_ {
    move |e| anyhow!("drawing {}: {e}", out.display())
}

/// A figure that can draw itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Draws `figure` onto a white canvas of `size` pixels and writes it to `out` in the format of
/// its extension.
fn render(out: &Path, size: (u32, u32), figure: &impl Figure) -> Result<()> {
    let format = ImageFormat::from_path(out)?;
    register_font()?;
    create_parent(out)?;
    match format {
        ImageFormat::Png => {
            let root = glyph_bitmap::GlyphBitmap(BitMapBackend::new(out, size)).into_drawing_area();
            root.fill(&WHITE).map_err(drawing_error(out))?;
            figure.draw(&root).map_err(drawing_error(out))?;
            root.present().map_err(drawing_error(out))?;
        }
        ImageFormat::Svg => {
            let root = SVGBackend::new(out, size).into_drawing_area();
            root.fill(&WHITE).map_err(drawing_error(out))?;
            figure.draw(&root).map_err(drawing_error(out))?;
            root.present().map_err(drawing_error(out))?;
        }
    }
    Ok(())
}

/// What drawing on a backend returns.
type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Writes the learning curves of `groups` to `out` (`.png` or `.svg`): training return and
/// held-out test return against environment steps, one colour per group, seeds of a group as
/// mean ± std (see the module documentation).
pub fn learning_curves(groups: &[CurveGroup], out: &Path) -> Result<()> {
    render(out, CURVES_SIZE, &CurvesFigure::new(groups))
}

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

/// Size of a performance-profile figure in pixels.
const PROFILE_SIZE: (u32, u32) = (900, 600);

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

/// Environment steps for people to read: `0`, `750`, `12.5k`, `100k`, `1.25M`.
pub fn format_steps(steps: f64) -> String {
    let magnitude = steps.abs();
    if magnitude < 1e3 {
        trim_decimals(format!("{steps:.0}"))
    } else if magnitude < 1e6 {
        format!("{}k", trim_decimals(format!("{:.2}", steps / 1e3)))
    } else if magnitude < 1e9 {
        format!("{}M", trim_decimals(format!("{:.2}", steps / 1e6)))
    } else {
        format!("{}G", trim_decimals(format!("{:.2}", steps / 1e9)))
    }
}

/// A tick value for people to read: at most four decimals, no trailing zeros, no `-0`; values
/// from 10 000 on as [`format_steps`] writes them (`25k`).
pub fn format_value(v: f64) -> String {
    if v.abs() >= 1e4 {
        return format_steps(v);
    }
    let s = trim_decimals(format!("{v:.4}"));
    if s == "-0" { "0".into() } else { s }
}

/// A count axis tick: whole numbers only (a fractional tick position gets no label).
fn format_count(v: f64) -> String {
    if (v - v.round()).abs() > 1e-9 {
        String::new()
    } else {
        format_value(v.round())
    }
}

/// `"1.500"` → `"1.5"`, `"2.00"` → `"2"`; strings without a decimal point stay as they are.
fn trim_decimals(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `curve`'s value at `step` by linear interpolation between its neighbouring points; `None`
/// outside the curve's step range. `curve` is in ascending step order.
fn interpolate(curve: &[(f64, f64)], step: f64) -> Option<f64> {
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
    let n = sorted.len() as f64;
    grid.into_iter()
        .filter_map(|step| {
            let values: Vec<f64> = sorted
                .iter()
                .map(|c| interpolate(c, step))
                .collect::<Option<_>>()?;
            let mean = values.iter().sum::<f64>() / n;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            Some(SeedStatistic {
                step,
                mean,
                std: var.sqrt(),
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
struct Panel {
    caption: &'static str,
    y_desc: &'static str,
    lines: Vec<Line>,
    /// Shown in the middle of an empty panel.
    empty_message: &'static str,
}

impl Panel {
    /// The y range covering every line and band: from 0 (or below, for negative data) to a
    /// little above the highest value.
    fn y_range(&self) -> (f64, f64) {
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

/// A legend entry: a line sample (with a band swatch for seed groups) and its text.
#[derive(Clone)]
struct LegendEntry {
    colour: RGBColor,
    text: String,
    band: bool,
    dashed: bool,
    /// Keep this entry on one row with the next one (the two halves of the line-style key).
    keep_with_next: bool,
}

/// Everything [`learning_curves`] draws, computed once for either backend.
struct CurvesFigure {
    panels: [Panel; 2],
    legend: Vec<LegendEntry>,
    x_max: f64,
}

impl CurvesFigure {
    fn new(groups: &[CurveGroup]) -> Self {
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

/// Height of one legend row and the padding above and below the legend, in pixels.
const LEGEND_ROW_HEIGHT: u32 = 22;
const LEGEND_PADDING: u32 = 8;
/// Width of an entry's line sample, the gap after it, and the gap between entries.
const LEGEND_SAMPLE: i32 = 34;
const LEGEND_GAP: i32 = 8;
const LEGEND_SPACING: i32 = 28;
/// Left margin of the legend (lines up with the left panel's plotting area), right margin.
const LEGEND_LEFT: i32 = 80;
const LEGEND_RIGHT: i32 = 20;

/// `text`, shortened with `…` at the end if needed to be at most `max_width` pixels wide in
/// `style`.
fn fit_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    max_width: u32,
) -> Result<String, DrawingAreaErrorKind<DB::ErrorType>> {
    if root.estimate_text_size(text, style)?.0 <= max_width {
        return Ok(text.to_string());
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let shortened = format!("{}…", chars.iter().collect::<String>().trim_end());
        if root.estimate_text_size(&shortened, style)?.0 <= max_width {
            return Ok(shortened);
        }
    }
    Ok("…".into())
}

/// Where each legend entry goes: (row, x of its sample), and the number of rows.
struct LegendLayout {
    positions: Vec<(u32, i32)>,
    rows: u32,
}

/// Flows the legend entries into rows of at most `width` pixels; entries marked
/// `keep_with_next` start a new row together with their successor when both do not fit.
fn legend_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    style: &TextStyle<'_>,
    width: u32,
) -> Result<LegendLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let right = width as i32 - LEGEND_RIGHT;
    let widths = entries
        .iter()
        .map(|e| {
            let (text_width, _) = root.estimate_text_size(&e.text, style)?;
            Ok(LEGEND_SAMPLE + LEGEND_GAP + text_width as i32)
        })
        .collect::<Result<Vec<i32>, _>>()?;
    let (mut row, mut x) = (0u32, LEGEND_LEFT);
    let mut positions = Vec::with_capacity(entries.len());
    for (i, entry_width) in widths.iter().enumerate() {
        // The width this entry needs on its row: itself and the entries kept with it.
        let kept = entries[i..].iter().take_while(|e| e.keep_with_next).count();
        let needed = widths[i..=(i + kept).min(widths.len() - 1)]
            .iter()
            .sum::<i32>()
            + kept as i32 * LEGEND_SPACING;
        let continues_block = i > 0 && entries[i - 1].keep_with_next;
        if x > LEGEND_LEFT && !continues_block && x + needed > right {
            row += 1;
            x = LEGEND_LEFT;
        }
        positions.push((row, x));
        x += entry_width + LEGEND_SPACING;
    }
    Ok(LegendLayout {
        positions,
        rows: if entries.is_empty() { 0 } else { row + 1 },
    })
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    layout: &LegendLayout,
    style: &TextStyle<'_>,
) -> DrawResult<DB> {
    let text_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (entry, &(row, x)) in entries.iter().zip(&layout.positions) {
        let y = (LEGEND_PADDING + row * LEGEND_ROW_HEIGHT + LEGEND_ROW_HEIGHT / 2) as i32;
        if entry.band {
            area.draw(&Rectangle::new(
                [(x, y - 7), (x + LEGEND_SAMPLE, y + 7)],
                entry.colour.mix(BAND_ALPHA).filled(),
            ))?;
        }
        let style = entry.colour.stroke_width(2);
        if entry.dashed {
            for start in (x..x + LEGEND_SAMPLE).step_by(12) {
                let end = (start + 7).min(x + LEGEND_SAMPLE);
                area.draw(&PathElement::new(vec![(start, y), (end, y)], style))?;
            }
        } else {
            area.draw(&PathElement::new(
                vec![(x, y), (x + LEGEND_SAMPLE, y)],
                style,
            ))?;
        }
        area.draw_text(
            &entry.text,
            &text_style,
            (x + LEGEND_SAMPLE + LEGEND_GAP, y),
        )?;
    }
    Ok(())
}

/// `GlyphBitmap`, in a module of its own: the backend traits it implements have methods named
/// like the chart-side style methods used above (`stroke_width`).
mod glyph_bitmap {
    use std::sync::OnceLock;

    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, VPos};
    use plotters_backend::{
        BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
    };

    use super::FONT_BYTES;

    /// A [`BitMapBackend`] whose text is rasterized here with ab_glyph, glyph by glyph at its own
    /// side bearing and on a common baseline. (plotters 0.3.7 places each glyph's bitmap at the pen
    /// position without its side bearing, which spaces the letters of bitmap text unevenly.) The
    /// layout box, anchors and rotations are the ones plotters computes, so text lands where the
    /// chart expects it. Everything else is drawn by the wrapped backend.
    pub(super) struct GlyphBitmap<'a>(pub(super) BitMapBackend<'a>);

    /// The bundled font, parsed once for [`GlyphBitmap`].
    fn glyph_font() -> Option<&'static ab_glyph::FontRef<'static>> {
        static FONT: OnceLock<Option<ab_glyph::FontRef<'static>>> = OnceLock::new();
        FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(FONT_BYTES).ok())
            .as_ref()
    }

    impl DrawingBackend for GlyphBitmap<'_> {
        type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }

        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.ensure_prepared()
        }

        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.present()
        }

        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_pixel(point, color)
        }

        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_line(from, to, style)
        }

        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }

        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.blit_bitmap(pos, size, src)
        }

        fn draw_text<TStyle: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &TStyle,
            pos: BackendCoord,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            use ab_glyph::{Font, ScaleFont};
            let color = style.color();
            if color.alpha == 0.0 {
                return Ok(());
            }
            let Some(font) = glyph_font() else {
                return self.0.draw_text(text, style, pos);
            };
            // The box plotters laid the text out in (its width is the sum of the advances).
            let ((min_x, min_y), (max_x, max_y)) = style
                .layout_box(text)
                .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
            let (width, height) = (max_x - min_x, max_y - min_y);
            let dx = match style.anchor().h_pos {
                HPos::Left => 0,
                HPos::Right => -width,
                HPos::Center => -width / 2,
            };
            let dy = match style.anchor().v_pos {
                VPos::Top => 0,
                VPos::Center => -height / 2,
                VPos::Bottom => -height,
            };
            let scaled = font.as_scaled(style.size() as f32);
            // The baseline centres the capitals in the box.
            let cap_height = scaled
                .outline_glyph(scaled.scaled_glyph('H'))
                .map_or(scaled.ascent(), |g| -g.px_bounds().min.y);
            let baseline = (height as f32 + cap_height) / 2.0;
            let transform = style.transform();
            let mut pen = 0f32;
            let mut previous = None;
            for c in text.chars() {
                let id = scaled.glyph_id(c);
                if let Some(p) = previous {
                    pen += scaled.kern(p, id);
                }
                previous = Some(id);
                let glyph =
                    id.with_scale_and_position(scaled.scale(), ab_glyph::point(pen, baseline));
                pen += scaled.h_advance(id);
                let Some(outline) = scaled.outline_glyph(glyph) else {
                    continue;
                };
                let bounds = outline.px_bounds();
                let mut pixels = Vec::new();
                outline.draw(|x, y, coverage| {
                    if coverage > 0.0 {
                        pixels.push((
                            bounds.min.x as i32 + x as i32,
                            bounds.min.y as i32 + y as i32,
                            coverage,
                        ));
                    }
                });
                for (x, y, coverage) in pixels {
                    let (x, y) = transform.transform(x + dx, y + dy);
                    let ink = color.mix(f64::from(coverage.min(1.0)));
                    self.0.draw_pixel((pos.0 + x, pos.1 + y), ink)?;
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch directory, or `$HRA_PLOT_SAMPLES/NAME` (kept) to look at the images.
    fn temp_dir(name: &str) -> std::path::PathBuf {
        let dir = match std::env::var_os("HRA_PLOT_SAMPLES") {
            Some(samples) => std::path::PathBuf::from(samples).join(name),
            None => {
                std::env::temp_dir().join(format!("hra-plot-unit-{}-{name}", std::process::id()))
            }
        };
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    /// Removes a scratch directory unless it is a kept sample directory.
    fn clean_up(dir: &Path) {
        if std::env::var_os("HRA_PLOT_SAMPLES").is_none() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    /// Width and height from a PNG's IHDR chunk, after checking the signature.
    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let word = |at: usize| {
            u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
        };
        (word(16), word(20))
    }

    fn run(seed: u64, scale: f64) -> RunCurves {
        RunCurves {
            seed,
            train_return: (1..=40)
                .map(|i| (i as f64 * 2048.0, scale * (i as f64 / 40.0)))
                .collect(),
            test_return: (0..=8)
                .map(|i| (i as f64 * 10240.0, scale * 0.7 * i as f64 / 8.0))
                .collect(),
            eval_train_return: (0..=8)
                .map(|i| (i as f64 * 10240.0, scale * 0.9 * i as f64 / 8.0))
                .collect(),
        }
    }

    #[test]
    fn statistics_of_seeds_on_one_grid_are_mean_and_population_std() {
        let a = [(0.0, 1.0), (10.0, 2.0), (20.0, 3.0)];
        let b = [(0.0, 3.0), (10.0, 2.0), (20.0, 7.0)];
        let s = seed_statistics(&[&a, &b]);
        let expect = [(0.0, 2.0, 1.0), (10.0, 2.0, 0.0), (20.0, 5.0, 2.0)];
        assert_eq!(s.len(), 3);
        for (got, (step, mean, std)) in s.iter().zip(expect) {
            assert_eq!((got.step, got.mean, got.std), (step, mean, std));
        }
    }

    #[test]
    fn seeds_on_different_grids_are_interpolated_on_the_shared_range() {
        // a: steps 0, 10, 20, 30; b: steps 5, 25 (covers 5..=25 only).
        let a = [(0.0, 0.0), (10.0, 10.0), (20.0, 20.0), (30.0, 30.0)];
        let b = [(25.0, 0.0), (5.0, 0.0)]; // unsorted on purpose
        let s = seed_statistics(&[&a, &b]);
        let steps: Vec<f64> = s.iter().map(|p| p.step).collect();
        assert_eq!(steps, [5.0, 10.0, 20.0, 25.0]);
        // At 5, a is interpolated to 5 and b is 0: mean 2.5, std 2.5.
        assert_eq!((s[0].mean, s[0].std), (2.5, 2.5));
        assert_eq!((s[3].mean, s[3].std), (12.5, 12.5));
    }

    #[test]
    fn statistics_skip_empty_curves_and_handle_no_overlap() {
        let a = [(0.0, 1.0), (10.0, 3.0)];
        let s = seed_statistics(&[&a, &[]]);
        assert_eq!(s.len(), 2);
        assert_eq!((s[1].mean, s[1].std), (3.0, 0.0));
        assert!(seed_statistics(&[&[], &[]]).is_empty());
        let late = [(20.0, 1.0), (30.0, 1.0)];
        assert!(seed_statistics(&[&a, &late]).is_empty(), "disjoint ranges");
    }

    #[test]
    fn interpolation_is_linear_and_none_outside() {
        let c = [(0.0, 0.0), (10.0, 1.0)];
        assert_eq!(interpolate(&c, 2.5), Some(0.25));
        assert_eq!(interpolate(&c, 0.0), Some(0.0));
        assert_eq!(interpolate(&c, 10.0), Some(1.0));
        assert_eq!(interpolate(&c, 10.5), None);
        assert_eq!(interpolate(&c, -1.0), None);
        assert_eq!(interpolate(&[], 0.0), None);
    }

    #[test]
    fn step_ticks_read_as_k_and_m() {
        let cases = [
            (0.0, "0"),
            (750.0, "750"),
            (1000.0, "1k"),
            (12_500.0, "12.5k"),
            (100_000.0, "100k"),
            (1_000_000.0, "1M"),
            (1_250_000.0, "1.25M"),
            (3e9, "3G"),
        ];
        for (v, want) in cases {
            assert_eq!(format_steps(v), want, "{v}");
        }
        assert_eq!(format_value(0.30000000000000004), "0.3");
        assert_eq!(format_value(-0.0), "0");
        assert_eq!(format_value(0.25), "0.25");
        assert_eq!(format_value(-1.5), "-1.5");
        assert_eq!(format_value(20_000.0), "20k");
        assert_eq!(format_count(3.0), "3");
        assert_eq!(format_count(2.5), "");
    }

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.png")).ok(),
            Some(ImageFormat::Png)
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("b.SVG")).ok(),
            Some(ImageFormat::Svg)
        );
        for bad in ["x.bmp", "curves"] {
            let err = ImageFormat::from_path(Path::new(bad)).expect_err(bad);
            assert!(
                err.downcast_ref::<InputError>().is_some(),
                "{bad}: exit code 2"
            );
            let msg = err.to_string();
            assert!(
                msg.contains("--out") && msg.contains(".png or .svg"),
                "{msg}"
            );
        }
    }

    #[test]
    fn legend_names_the_seed_count_and_the_band() {
        let one = CurveGroup {
            label: "ppo".into(),
            runs: vec![run(3, 1.0)],
        };
        assert_eq!(legend_label(&one), "ppo (seed 3)");
        let three = CurveGroup {
            label: "hra-avg".into(),
            runs: vec![run(1, 1.0), run(2, 0.5), run(3, 0.8)],
        };
        assert_eq!(legend_label(&three), "hra-avg (3 seeds, mean ± std)");
        let same_seed = CurveGroup {
            label: "x".into(),
            runs: vec![run(1, 1.0), run(1, 1.0)],
        };
        assert_eq!(legend_label(&same_seed), "x (2 runs, mean ± std)");
    }

    #[test]
    fn y_range_starts_at_zero_for_returns_and_covers_bands() {
        let figure = CurvesFigure::new(&[CurveGroup {
            label: "g".into(),
            runs: vec![run(1, 1.0), run(2, 0.5)],
        }]);
        let (low, high) = figure.panels[0].y_range();
        assert_eq!(low, 0.0);
        assert!(
            high >= 1.0,
            "{high}: the band's top (1.0 at the last step) is inside"
        );
        assert_eq!(figure.x_max, 81920.0 * 1.02);
        let empty = CurvesFigure::new(&[CurveGroup {
            label: "e".into(),
            runs: vec![RunCurves::default()],
        }]);
        assert_eq!(empty.panels[1].y_range(), (0.0, 1.0));
        assert_eq!(
            empty.legend.len(),
            1,
            "no line-style key without evaluations"
        );
    }

    #[test]
    fn curves_write_png_of_the_set_size_and_svg_with_the_legend() {
        let dir = temp_dir("curves");
        let groups = [
            CurveGroup {
                label: "hra-avg".into(),
                runs: vec![run(1, 1.0), run(2, 0.6)],
            },
            CurveGroup {
                label: "ppo".into(),
                runs: vec![run(1, 0.4)],
            },
            CurveGroup {
                label: "empty".into(),
                runs: vec![RunCurves::default()],
            },
        ];
        let png = dir.join("curves.png");
        learning_curves(&groups, &png).expect("png");
        let bytes = std::fs::read(&png).expect("read png");
        assert_eq!(png_size(&bytes), CURVES_SIZE);
        let svg = dir.join("sub/curves.svg");
        learning_curves(&groups, &svg).expect("svg, creating its directory");
        let text = std::fs::read_to_string(&svg).expect("read svg");
        assert!(text.starts_with("<svg"), "{}", &text[..40.min(text.len())]);
        assert!(
            text.contains("hra-avg (2 seeds, mean ± std)"),
            "legend label in the SVG"
        );
        assert!(text.contains("ppo (seed 1)"));
        let bad = learning_curves(&groups, &dir.join("curves.jpg")).expect_err("jpg");
        assert!(bad.downcast_ref::<InputError>().is_some());
        assert!(!dir.join("curves.jpg").exists());
        clean_up(&dir);
    }

    #[test]
    fn text_is_shortened_to_fit() {
        register_font().expect("font");
        let mut buffer = vec![0u8; 300 * 40 * 3];
        let root = BitMapBackend::with_buffer(&mut buffer, (300, 40)).into_drawing_area();
        let style = TextStyle::from((FONT_FAMILY, LEGEND_SIZE).into_font());
        assert_eq!(fit_text(&root, "short", &style, 200).expect("fit"), "short");
        let long = "a label far too long for two hundred pixels of legend";
        let fitted = fit_text(&root, long, &style, 200).expect("fit");
        assert!(
            fitted.ends_with('…') && fitted.len() < long.len(),
            "{fitted}"
        );
        assert!(root.estimate_text_size(&fitted, &style).expect("size").0 <= 200);
        assert!(long.starts_with(fitted.trim_end_matches('…')));
    }

    #[test]
    fn many_groups_wrap_the_legend_and_keep_the_image_size() {
        let dir = temp_dir("many");
        let groups: Vec<CurveGroup> = (0..9u32)
            .map(|g| CurveGroup {
                label: if g == 8 {
                    "a label much too long for one legend row, ".repeat(5)
                } else {
                    format!("MiniGrid-MultiRoom-N4-S5-v0 hra-hyp variant {g}")
                },
                runs: (1..=3)
                    .map(|seed| RunCurves {
                        seed,
                        // 2.5M steps, returns below zero for some groups.
                        train_return: (0..200)
                            .map(|i| {
                                let x = f64::from(i) * 12_500.0;
                                let y = (f64::from(i) / 200.0) * f64::from(g) / 4.0 - 0.5
                                    + 0.05 * ((seed * u64::from(i + g)) as f64).sin();
                                (x, y)
                            })
                            .collect(),
                        ..RunCurves::default()
                    })
                    .collect(),
            })
            .collect();
        let out = dir.join("many.png");
        learning_curves(&groups, &out).expect("png");
        let bytes = std::fs::read(&out).expect("read png");
        assert_eq!(png_size(&bytes), CURVES_SIZE);
        clean_up(&dir);
    }

    #[test]
    fn histogram_writes_png_and_rejects_mismatched_bins() {
        let dir = temp_dir("hist");
        let out = dir.join("lengths.png");
        let edges: Vec<f64> = (0..=10).map(|i| f64::from(i) * 10.0).collect();
        let counts = [0, 3, 9, 14, 11, 6, 4, 2, 0, 1];
        length_histogram(&edges, &counts, "episode lengths", &out).expect("histogram");
        let bytes = std::fs::read(&out).expect("read png");
        assert_eq!(png_size(&bytes), HISTOGRAM_SIZE);
        let long_title = format!(
            "MiniGrid-MultiRoom-N4-S5-v0: {}",
            "episode lengths, ".repeat(8)
        );
        let long = dir.join("long-title.svg");
        length_histogram(&edges, &counts, &long_title, &long).expect("long title");
        let svg = std::fs::read_to_string(&long).expect("read svg");
        assert!(
            svg.contains("MiniGrid-MultiRoom-N4-S5-v0: episode lengths"),
            "title kept"
        );
        assert!(
            svg.contains('…'),
            "a title too long for the width is shortened"
        );
        assert!(length_histogram(&edges[..5], &counts, "t", &out).is_err());
        assert!(length_histogram(&[0.0, 0.0], &[1], "t", &out).is_err());
        assert!(length_histogram(&[0.0], &[], "t", &out).is_err());
        clean_up(&dir);
    }

    #[test]
    fn performance_profiles_write_png_and_reject_mismatched_series() {
        let dir = temp_dir("profiles");
        let out = dir.join("profiles.png");
        let taus = [0.0, 0.5, 1.0];
        let curve = |label| ProfileCurve {
            label,
            taus: &taus,
            fraction: &[1.0, 0.6, 0.0],
            low: &[1.0, 0.4, 0.0],
            high: &[1.0, 0.8, 0.0],
        };
        performance_profiles(&[curve("ppo"), curve("hra-avg")], &out).expect("profiles");
        let bytes = std::fs::read(&out).expect("read png");
        assert_eq!(png_size(&bytes), PROFILE_SIZE);
        let svg = dir.join("profiles.svg");
        performance_profiles(&[curve("ppo"), curve("hra-avg")], &svg).expect("svg");
        let text = std::fs::read_to_string(&svg).expect("read svg");
        assert!(
            text.contains("hra-avg") && text.contains("fraction of runs"),
            "legend and axis"
        );
        let short = ProfileCurve {
            fraction: &[1.0],
            ..curve("bad")
        };
        assert!(performance_profiles(&[short], &out).is_err());
        assert!(performance_profiles(&[], &out).is_err());
        clean_up(&dir);
    }
}
