//! MiniGrid's objects, colours and encodings as typed tables (minigrid.md §3).

/// `OBJECT_TO_IDX` (minigrid.md §3).
pub mod object_idx {
    /// Outside the agent's view.
    pub const UNSEEN: u8 = 0;
    /// An empty cell.
    pub const EMPTY: u8 = 1;
    /// Wall.
    pub const WALL: u8 = 2;
    /// Floor tile.
    pub const FLOOR: u8 = 3;
    /// Door.
    pub const DOOR: u8 = 4;
    /// Key.
    pub const KEY: u8 = 5;
    /// Ball.
    pub const BALL: u8 = 6;
    /// Box.
    pub const BOX: u8 = 7;
    /// Goal.
    pub const GOAL: u8 = 8;
    /// Lava.
    pub const LAVA: u8 = 9;
    /// The agent (never in an observation of these envs).
    pub const AGENT: u8 = 10;
}

/// `STATE_TO_IDX` for doors (minigrid.md §3).
pub mod state_idx {
    /// Open door.
    pub const OPEN: u8 = 0;
    /// Closed, unlocked door.
    pub const CLOSED: u8 = 1;
    /// Locked door.
    pub const LOCKED: u8 = 2;
}

/// The six MiniGrid colours; the discriminant is `COLOR_TO_IDX` (minigrid.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Color {
    /// `(255, 0, 0)`
    Red = 0,
    /// `(0, 255, 0)`
    Green = 1,
    /// `(0, 0, 255)`
    Blue = 2,
    /// `(112, 39, 195)`
    Purple = 3,
    /// `(255, 255, 0)`
    Yellow = 4,
    /// `(100, 100, 100)`
    Grey = 5,
}

impl Color {
    /// All colours by index.
    pub const ALL: [Color; 6] = [
        Color::Red,
        Color::Green,
        Color::Blue,
        Color::Purple,
        Color::Yellow,
        Color::Grey,
    ];

    /// `COLOR_NAMES = sorted(COLORS)`: the order the generators pick from (minigrid.md §3, §12.10).
    pub const SORTED_BY_NAME: [Color; 6] = [
        Color::Blue,
        Color::Green,
        Color::Grey,
        Color::Purple,
        Color::Red,
        Color::Yellow,
    ];

    /// The colour of `COLOR_TO_IDX` index `idx`.
    pub fn from_idx(idx: u8) -> Option<Color> {
        Self::ALL.get(usize::from(idx)).copied()
    }

    /// `COLOR_TO_IDX`.
    pub fn idx(self) -> u8 {
        self as u8
    }

    /// `COLORS[name]`.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Color::Red => [255, 0, 0],
            Color::Green => [0, 255, 0],
            Color::Blue => [0, 0, 255],
            Color::Purple => [112, 39, 195],
            Color::Yellow => [255, 255, 0],
            Color::Grey => [100, 100, 100],
        }
    }

    /// The colour's name, as in Python.
    pub fn name(self) -> &'static str {
        match self {
            Color::Red => "red",
            Color::Green => "green",
            Color::Blue => "blue",
            Color::Purple => "purple",
            Color::Yellow => "yellow",
            Color::Grey => "grey",
        }
    }
}

/// Index of a box's contents in its grid's content store ([`super::Grid::store`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ContentsId(pub(crate) u32);

/// A world object (a non-empty cell). Semantics per minigrid.md §3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Obj {
    /// Opaque, impassable.
    Wall(Color),
    /// Walkable coloured floor.
    Floor(Color),
    /// A door: passable and transparent iff open; toggled per §3 (`Door.toggle`).
    Door {
        /// Colour (a locked door opens with a key of this colour).
        color: Color,
        /// `is_open`.
        open: bool,
        /// `is_locked`.
        locked: bool,
    },
    /// Can be picked up; opens locked doors of its colour (not consumed).
    Key(Color),
    /// Can be picked up.
    Ball(Color),
    /// Can be picked up; toggling it replaces it with its contents (possibly nothing).
    Box {
        /// Colour.
        color: Color,
        /// What toggling reveals.
        contents: Option<ContentsId>,
    },
    /// Reaching it terminates with reward `1 - 0.9 * step_count / max_steps`. Always green (§3:
    /// `Goal()` ignores any colour when decoded).
    Goal,
    /// Stepping on it terminates with reward 0. Always red.
    Lava,
}

impl Obj {
    /// A closed, unlocked door (`Door(color)`), as MultiRoom creates them.
    pub fn closed_door(color: Color) -> Obj {
        Obj::Door {
            color,
            open: false,
            locked: false,
        }
    }

    /// `(type_idx, color_idx, state)` (minigrid.md §3).
    pub fn encode(self) -> [u8; 3] {
        use object_idx as o;
        match self {
            Obj::Wall(c) => [o::WALL, c.idx(), 0],
            Obj::Floor(c) => [o::FLOOR, c.idx(), 0],
            Obj::Door {
                color,
                open,
                locked,
                ..
            } => {
                let state = if open {
                    state_idx::OPEN
                } else if locked {
                    state_idx::LOCKED
                } else {
                    state_idx::CLOSED
                };
                [o::DOOR, color.idx(), state]
            }
            Obj::Key(c) => [o::KEY, c.idx(), 0],
            Obj::Ball(c) => [o::BALL, c.idx(), 0],
            Obj::Box { color, .. } => [o::BOX, color.idx(), 0],
            Obj::Goal => [o::GOAL, Color::Green.idx(), 0],
            Obj::Lava => [o::LAVA, Color::Red.idx(), 0],
        }
    }

    /// `WorldObj.decode`: `None` for empty/unseen, an error for unknown indices. A box decodes
    /// empty (its contents are not in the encoding); a goal is always green (§3).
    pub fn decode(enc: [u8; 3]) -> Result<Option<Obj>, String> {
        use object_idx as o;
        let [t, c, s] = enc;
        if t == o::EMPTY || t == o::UNSEEN {
            return Ok(None);
        }
        let color = Color::from_idx(c).ok_or_else(|| format!("unknown colour index {c}"))?;
        let obj = match t {
            o::WALL => Obj::Wall(color),
            o::FLOOR => Obj::Floor(color),
            o::DOOR => {
                if s > state_idx::LOCKED {
                    return Err(format!("unknown door state {s}"));
                }
                Obj::Door {
                    color,
                    open: s == state_idx::OPEN,
                    locked: s == state_idx::LOCKED,
                }
            }
            o::KEY => Obj::Key(color),
            o::BALL => Obj::Ball(color),
            o::BOX => Obj::Box {
                color,
                contents: None,
            },
            o::GOAL => Obj::Goal,
            o::LAVA => Obj::Lava,
            other => return Err(format!("object index {other} cannot be placed in a grid")),
        };
        Ok(Some(obj))
    }

    /// `can_overlap`: the agent may stand on it.
    pub fn can_overlap(self) -> bool {
        match self {
            Obj::Door { open, .. } => open,
            Obj::Floor(_) | Obj::Goal | Obj::Lava => true,
            Obj::Wall(_) | Obj::Key(_) | Obj::Ball(_) | Obj::Box { .. } => false,
        }
    }

    /// `see_behind`: it does not occlude.
    pub fn see_behind(self) -> bool {
        match self {
            Obj::Wall(_) => false,
            Obj::Door { open, .. } => open,
            _ => true,
        }
    }

    /// `can_pickup`.
    pub fn can_pickup(self) -> bool {
        matches!(self, Obj::Key(_) | Obj::Ball(_) | Obj::Box { .. })
    }
}

/// Packed cell code used on the hot path: bytes 0..3 are the encoding, bit 24 marks an occluder.
pub(crate) const OPAQUE: u32 = 1 << 24;
/// Code of an empty cell `(1, 0, 0)`.
pub(crate) const CODE_EMPTY: u32 = object_idx::EMPTY as u32;
/// Code of the grey wall used for out-of-grid view cells (minigrid.md §6.2).
pub(crate) const CODE_OUTSIDE: u32 = object_idx::WALL as u32 | (5 << 8) | OPAQUE;

/// The packed code of a cell.
#[inline]
pub(crate) fn code(cell: Option<Obj>) -> u32 {
    match cell {
        None => CODE_EMPTY,
        Some(obj) => {
            let [t, c, s] = obj.encode();
            let opaque = if obj.see_behind() { 0 } else { OPAQUE };
            u32::from(t) | (u32::from(c) << 8) | (u32::from(s) << 16) | opaque
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_decode_roundtrip_and_door_states() {
        for color in Color::ALL {
            for obj in [
                Obj::Wall(color),
                Obj::Floor(color),
                Obj::Key(color),
                Obj::Ball(color),
                Obj::closed_door(color),
                Obj::Door {
                    color,
                    open: true,
                    locked: false,
                },
                Obj::Door {
                    color,
                    open: false,
                    locked: true,
                },
            ] {
                assert_eq!(Obj::decode(obj.encode()), Ok(Some(obj)));
            }
        }
        assert_eq!(Obj::closed_door(Color::Blue).encode(), [4, 2, 1]);
        assert_eq!(code(None), 1);
        assert_eq!(CODE_OUTSIDE & 0xFF_FFFF, 2 | (5 << 8));
        // The goal decode quirk: always green.
        assert_eq!(Obj::decode([8, 3, 0]), Ok(Some(Obj::Goal)));
        assert_eq!(Obj::Goal.encode(), [8, 1, 0]);
        assert!(Obj::decode([4, 0, 3]).is_err());
        assert!(Obj::decode([10, 0, 0]).is_err());
    }

    #[test]
    fn sorted_names_are_sorted() {
        let names: Vec<_> = Color::SORTED_BY_NAME.iter().map(|c| c.name()).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        assert_eq!(names, sorted);
    }
}
