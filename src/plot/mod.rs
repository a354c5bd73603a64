//! Plots of runs: learning curves, episode-length histograms and the interval plots of `hra
//! report` ([`aggregate_intervals`]), as PNG or SVG (plotters).
//!
//! The functions here take data that is already read and parsed ([`CurveGroup`], bin edges and
//! counts), so every command that has such data (`hra plot`, the trainer's `curves.png`, `hra
//! eval`) draws it the same way. Reading run directories is `run_dir::read_curves`'s job.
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
//! of their steps, restricted to the steps every seed reached
//! ([`seed_statistics`](curves::seed_statistics), mean and standard deviation from hra-stats);
//! seeds of one config share the grid, and then nothing is interpolated. The train split of the
//! evaluation is drawn as the mean line only (no band), to keep the panel readable.
//!
//! The legend sits in a strip below both panels, so it never covers data.
//!
//! # Files
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the shared canvas: output format, font, palette, sizes, tick formats, `render` |
//! | `curves.rs` | [`learning_curves`], the seed statistics of a group |
//! | `histogram.rs` | [`length_histogram`] (`hra eval --histogram`) |
//! | `profiles.rs` | [`performance_profiles`] (`hra report`) |
//! | `intervals.rs` | [`aggregate_intervals`] (`hra report`) |
//! | `legend.rs` | the learning curves' legend strip: entries flowed into rows |
//! | `text.rs` | the PNG text rasterizer (glyphs at their side bearings) |

mod curves;
mod histogram;
mod intervals;
mod legend;
mod profiles;
#[cfg(test)]
mod tests;
mod text;

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::InputError;

pub use curves::{CurveGroup, RunCurves, learning_curves};
pub use histogram::length_histogram;
pub use intervals::{IntervalPanel, aggregate_intervals};
pub use profiles::{ProfileCurve, performance_profiles};

/// Pixel size (width, height) of a [`learning_curves`] PNG (and the view box of its SVG).
pub const CURVES_SIZE: (u32, u32) = (1200, 500);

/// Pixel size (width, height) of a [`length_histogram`] PNG (and the view box of its SVG).
pub const HISTOGRAM_SIZE: (u32, u32) = (800, 500);

/// Pixel size (width, height) of a [`performance_profiles`] PNG (and the view box of its SVG).
const PROFILE_SIZE: (u32, u32) = (900, 600);

/// DejaVu Sans 2.37 (assets/fonts/LICENSE-DejaVu.txt), the font of every plot.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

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
            let root = text::GlyphBitmap(BitMapBackend::new(out, size)).into_drawing_area();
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
