//! The legend strip under the learning curves: entries (a line sample, a band swatch for seed
//! groups, a text) flowed into rows that never cover the panels.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{BAND_ALPHA, DrawResult};

/// A legend entry: a line sample (with a band swatch for seed groups) and its text.
#[derive(Clone)]
pub(super) struct LegendEntry {
    pub(super) colour: RGBColor,
    pub(super) text: String,
    pub(super) band: bool,
    pub(super) dashed: bool,
    /// Keep this entry on one row with the next one (the two halves of the line-style key).
    pub(super) keep_with_next: bool,
}

/// Height of one legend row and the padding above and below the legend, in pixels.
pub(super) const LEGEND_ROW_HEIGHT: u32 = 22;
pub(super) const LEGEND_PADDING: u32 = 8;
/// Width of an entry's line sample, the gap after it, and the gap between entries.
pub(super) const LEGEND_SAMPLE: i32 = 34;
pub(super) const LEGEND_GAP: i32 = 8;
pub(super) const LEGEND_SPACING: i32 = 28;
/// Left margin of the legend (lines up with the left panel's plotting area), right margin.
pub(super) const LEGEND_LEFT: i32 = 80;
pub(super) const LEGEND_RIGHT: i32 = 20;

/// Where each legend entry goes: (row, x of its sample), and the number of rows.
pub(super) struct LegendLayout {
    positions: Vec<(u32, i32)>,
    pub(super) rows: u32,
}

/// Flows the legend entries into rows of at most `width` pixels; entries marked
/// `keep_with_next` start a new row together with their successor when both do not fit.
pub(super) fn legend_layout<DB: DrawingBackend>(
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

/// Draws the entries where `layout` put them: a line sample (dashed, over a band swatch where
/// asked) and its text.
pub(super) fn draw_legend<DB: DrawingBackend>(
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
