//! The text rendering of a MiniGrid state: `pprint_grid()` / `str(env)` (docs/minigrid.md §10,
//! `ascii`), two characters per cell.

use super::level::State;
use super::objects::{Color, Obj};

/// Key to [`MiniGrid::ascii`](super::MiniGrid::ascii) (`pprint_grid`): two characters per cell.
pub const ASCII_LEGEND: &str = "legend: two characters per cell, kind then colour initial \
(R red, G green/grey, B blue, P purple, Y yellow); W wall, D closed door, L locked door, \
__ open door, G goal, K key, A ball, B box, F floor, V lava; >> VV << ^^ agent facing \
right/down/left/up; blank = empty";

/// `pprint_grid()` / `str(env)` of `st`: two characters per cell, rows joined by `\n` (§10
/// `ascii`).
pub(super) fn grid_text(st: &State) -> String {
    let (w, h) = (st.grid.width(), st.grid.height());
    let mut out = String::with_capacity(((2 * w + 1) * h) as usize);
    for y in 0..h {
        for x in 0..w {
            if (x, y) == st.agent_pos {
                let c = ['>', 'V', '<', '^'][usize::from(st.agent_dir)];
                out.push(c);
                out.push(c);
                continue;
            }
            let Some(obj) = st.grid.get(x, y) else {
                out.push_str("  ");
                continue;
            };
            let (kind, color) = match obj {
                Obj::Door { open: true, .. } => ('_', '_'),
                Obj::Door {
                    locked: true,
                    color,
                    ..
                } => ('L', initial(color)),
                Obj::Door { color, .. } => ('D', initial(color)),
                Obj::Wall(c) => ('W', initial(c)),
                Obj::Floor(c) => ('F', initial(c)),
                Obj::Key(c) => ('K', initial(c)),
                Obj::Ball(c) => ('A', initial(c)),
                Obj::Box { color, .. } => ('B', initial(color)),
                Obj::Goal => ('G', 'G'),
                Obj::Lava => ('V', 'R'),
            };
            out.push(kind);
            out.push(color);
        }
        if y + 1 < h {
            out.push('\n');
        }
    }
    out
}

fn initial(c: Color) -> char {
    c.name()
        .chars()
        .next()
        .map_or('?', |ch| ch.to_ascii_uppercase())
}
