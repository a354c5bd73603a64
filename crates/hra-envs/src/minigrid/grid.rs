//! The MiniGrid grid (minigrid.md §2): a `width × height` array of cells, `None` = empty.

use super::objects::{CODE_OUTSIDE, Color, ContentsId, Obj, code};

/// `DIR_TO_VEC` (§4): the unit step `(dx, dy)` of each agent direction (0 right, 1 down, 2 left,
/// 3 up) in grid coordinates.
pub(super) const DIR_TO_VEC: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// Border of out-of-grid cells kept around the grid in the packed code array, so that every
/// cell of a 7×7 view around an in-grid agent can be read without a bounds check (§6.2).
pub(crate) const PAD: i32 = 6;

/// A grid of cells. `(x, y)`: x is the column (grows right), y the row (grows down).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grid {
    width: i32,
    height: i32,
    /// `cells[y * width + x]`.
    cells: Vec<Option<Obj>>,
    /// Packed codes (`objects::code`) with a `PAD`-wide border of grey walls,
    /// `codes[(y + PAD) * stride + x + PAD]`.
    codes: Vec<u32>,
    /// Box contents (boxes refer to them by [`ContentsId`]).
    contents: Vec<Option<Obj>>,
}

impl Grid {
    /// An empty grid.
    pub fn new(width: i32, height: i32) -> Self {
        let mut g = Self {
            width: 0,
            height: 0,
            cells: Vec::new(),
            codes: Vec::new(),
            contents: Vec::new(),
        };
        g.clear(width, height);
        g
    }

    /// Empties the grid in place and resizes it (no allocation when the size is unchanged).
    pub fn clear(&mut self, width: i32, height: i32) {
        assert!(width > 0 && height > 0, "grid size must be positive");
        self.width = width;
        self.height = height;
        self.cells.clear();
        self.cells.resize((width * height) as usize, None);
        let stride = width + 2 * PAD;
        self.codes.clear();
        self.codes
            .resize((stride * (height + 2 * PAD)) as usize, CODE_OUTSIDE);
        for y in 0..height {
            let row = ((y + PAD) * stride + PAD) as usize;
            self.codes[row..row + width as usize].fill(code(None));
        }
        self.contents.clear();
    }

    /// Width in cells.
    pub fn width(&self) -> i32 {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> i32 {
        self.height
    }

    /// Whether `(x, y)` is inside the grid.
    #[inline]
    pub fn in_bounds(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.width && y < self.height
    }

    /// The cell at `(x, y)`; `None` when empty.
    ///
    /// # Panics
    /// If `(x, y)` is outside the grid (Python asserts too).
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> Option<Obj> {
        assert!(self.in_bounds(x, y), "cell ({x}, {y}) is outside the grid");
        self.cells[(y * self.width + x) as usize]
    }

    /// Sets the cell at `(x, y)`.
    ///
    /// # Panics
    /// If `(x, y)` is outside the grid.
    #[inline]
    pub fn set(&mut self, x: i32, y: i32, cell: Option<Obj>) {
        assert!(self.in_bounds(x, y), "cell ({x}, {y}) is outside the grid");
        self.cells[(y * self.width + x) as usize] = cell;
        let i = self.code_index(x, y);
        self.codes[i] = code(cell);
    }

    /// Stores `obj` as a box's contents and returns its handle.
    pub fn store(&mut self, obj: Option<Obj>) -> ContentsId {
        self.contents.push(obj);
        ContentsId(self.contents.len() as u32 - 1)
    }

    /// The contents stored under `id`.
    pub fn contents(&self, id: ContentsId) -> Option<Obj> {
        self.contents[id.0 as usize]
    }

    /// `horz_wall(x, y, length)`: grey walls from `(x, y)` to the right.
    pub fn horz_wall(&mut self, x: i32, y: i32, length: i32) {
        for i in 0..length {
            self.set(x + i, y, Some(Obj::Wall(Color::Grey)));
        }
    }

    /// `vert_wall(x, y, length)`: grey walls from `(x, y)` down.
    pub fn vert_wall(&mut self, x: i32, y: i32, length: i32) {
        for j in 0..length {
            self.set(x, y + j, Some(Obj::Wall(Color::Grey)));
        }
    }

    /// `wall_rect(x, y, w, h)`: the border of a rectangle.
    pub fn wall_rect(&mut self, x: i32, y: i32, w: i32, h: i32) {
        self.horz_wall(x, y, w);
        self.horz_wall(x, y + h - 1, w);
        self.vert_wall(x, y, h);
        self.vert_wall(x + w - 1, y, h);
    }

    /// `Grid.encode()` flattened: `out[(x * height + y) * 3 + c]`, empty = `(1, 0, 0)` (§2).
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity((self.width * self.height * 3) as usize);
        for x in 0..self.width {
            for y in 0..self.height {
                out.extend_from_slice(&match self.get(x, y) {
                    None => [1, 0, 0],
                    Some(o) => o.encode(),
                });
            }
        }
        out
    }

    /// Row stride of the packed code array.
    #[inline]
    pub(crate) fn stride(&self) -> i32 {
        self.width + 2 * PAD
    }

    /// Index of `(x, y)` in the packed code array (valid for `-PAD <= x < width + PAD`, etc.).
    #[inline]
    pub(crate) fn code_index(&self, x: i32, y: i32) -> usize {
        ((y + PAD) * self.stride() + x + PAD) as usize
    }

    /// The packed code array.
    #[inline]
    pub(crate) fn codes(&self) -> &[u32] {
        &self.codes
    }
}
