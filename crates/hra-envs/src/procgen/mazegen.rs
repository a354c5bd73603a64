//! Procgen's maze generator (`mazegen.cpp`): randomised Kruskal over a `maze_dim × maze_dim`
//! cell lattice inside a one-cell wall border, plus object placement and the lock-and-key layout
//! of heist.
//!
//! The order of every random draw, and of every set iteration that decides a draw's meaning
//! (`std::set<int>` iterates in ascending order, like [`BTreeSet`]), follows the C++.

use std::collections::BTreeSet;

use super::engine::{AGENT_OBJ, DOOR_OBJ, EXIT_OBJ, Grid, INVALID_OBJ, KEY_OBJ, SPACE, WALL_OBJ};
use super::rng::RandGen;

/// Offset of the maze cells inside the generator's grid (the wall border).
pub(crate) const MAZE_OFFSET: i32 = 1;

/// A maze being generated; [`MazeGen::grid`] is `(maze_dim + 2)²` with the border.
#[derive(Debug, Clone)]
pub(crate) struct MazeGen {
    pub grid: Grid,
    maze_dim: i32,
    array_dim: i32,
    num_free_cells: i32,
    /// Members of each Kruskal set. A merged-away set is emptied (the C++ keeps its stale copy,
    /// which nothing reads again).
    cell_sets: Vec<Vec<i32>>,
    cell_sets_idxs: Vec<i32>,
    is_free: Vec<bool>,
    free_cells: Vec<i32>,
}

impl MazeGen {
    pub fn new(maze_dim: i32) -> Self {
        let array_dim = maze_dim + 2;
        let n = (array_dim * array_dim) as usize;
        Self {
            grid: Grid::new(array_dim, array_dim),
            maze_dim,
            array_dim,
            num_free_cells: 0,
            cell_sets: vec![Vec::new(); n],
            cell_sets_idxs: vec![0; n],
            is_free: vec![false; n],
            free_cells: vec![0; n],
        }
    }

    fn lookup(&self, x: i32, y: i32) -> i32 {
        self.cell_sets_idxs[(self.maze_dim * y + x) as usize]
    }

    fn set_free_cell(&mut self, x: i32, y: i32) {
        self.grid.set(x + MAZE_OFFSET, y + MAZE_OFFSET, SPACE);
        let cell = self.maze_dim * y + x;
        if !self.is_free[cell as usize] {
            self.free_cells[self.num_free_cells as usize] = cell;
            self.is_free[cell as usize] = true;
            self.num_free_cells += 1;
        }
    }

    /// The id at a generator-grid index; the border reads as `INVALID_OBJ`.
    fn get_obj(&self, idx: i32) -> i32 {
        let x = idx % self.array_dim;
        let y = idx / self.array_dim;
        if x <= 0 || x >= self.array_dim - 1 || y <= 0 || y >= self.array_dim - 1 {
            return INVALID_OBJ;
        }
        self.grid.at(x, y)
    }

    /// 4-neighbours of `idx` holding `kind`, in the C++ order (-x, -y, +y, +x).
    fn neighbors(&self, idx: i32, kind: i32) -> Vec<i32> {
        let x = idx % self.array_dim;
        let y = idx / self.array_dim;
        let mut out = Vec::with_capacity(4);
        for (dx, dy) in [(-1, 0), (0, -1), (0, 1), (1, 0)] {
            let n = (y + dy) * self.array_dim + (x + dx);
            if self.get_obj(n) == kind {
                out.push(n);
            }
        }
        out
    }

    /// Breadth-first growth of `s1` through spaces from `s0` until a cell of `kind` is adjacent;
    /// returns that cell (or -1 once everything reachable is in `s1`).
    fn expand_to_type(&self, s0: &BTreeSet<i32>, s1: &mut BTreeSet<i32>, kind: i32) -> i32 {
        let mut curr = s0.clone();
        while !curr.is_empty() {
            let mut next = BTreeSet::new();
            for &elem in &curr {
                let targets = self.neighbors(elem, kind);
                for j in self.neighbors(elem, SPACE) {
                    if !s0.contains(&j) && !s1.contains(&j) {
                        next.insert(j);
                        s1.insert(j);
                    }
                }
                if let Some(&t) = targets.first() {
                    return t;
                }
            }
            curr = next;
        }
        -1
    }

    fn filter_cells(&self, kind: i32) -> Vec<i32> {
        (0..self.array_dim * self.array_dim)
            .filter(|&i| self.get_obj(i) == kind)
            .collect()
    }

    /// Kruskal's algorithm with walls removed in random order.
    pub fn generate_maze(&mut self, rng: &mut RandGen) {
        let md = self.maze_dim;
        self.grid = Grid::new(self.array_dim, self.array_dim);
        for v in 0..self.array_dim * self.array_dim {
            self.grid.set_index(v, WALL_OBJ);
        }
        // the C++ writes a literal 0 here; carving overwrites it with SPACE
        self.grid.set(MAZE_OFFSET, MAZE_OFFSET, 0);

        self.num_free_cells = 0;
        self.is_free.fill(false);
        for i in 0..md * md {
            self.cell_sets[i as usize] = vec![i];
            self.cell_sets_idxs[i as usize] = i;
        }

        let mut walls: Vec<[i32; 4]> = Vec::new();
        for i in (1..md).step_by(2) {
            for j in (0..md).step_by(2) {
                if i > 0 && i < md - 1 {
                    walls.push([i - 1, j, i + 1, j]);
                }
            }
        }
        for i in (0..md).step_by(2) {
            for j in (1..md).step_by(2) {
                if j > 0 && j < md - 1 {
                    walls.push([i, j - 1, i, j + 1]);
                }
            }
        }

        while !walls.is_empty() {
            let n = rng.randn(walls.len() as i32) as usize;
            let [x1, y1, x2, y2] = walls[n];
            let s0_idx = self.lookup(x1, y1);
            let s1_idx = self.lookup(x2, y2);
            let x0 = (x1 + x2) / 2;
            let y0 = (y1 + y2) / 2;
            let center = md * y0 + x0;
            let can_remove =
                self.grid.at(x0 + MAZE_OFFSET, y0 + MAZE_OFFSET) == WALL_OBJ && s0_idx != s1_idx;
            if can_remove {
                self.set_free_cell(x1, y1);
                self.set_free_cell(x0, y0);
                self.set_free_cell(x2, y2);
                let moved = std::mem::take(&mut self.cell_sets[s0_idx as usize]);
                let s1 = &mut self.cell_sets[s1_idx as usize];
                s1.extend(moved);
                if !s1.contains(&center) {
                    s1.push(center);
                }
                for &c in s1.iter() {
                    self.cell_sets_idxs[c as usize] = s1_idx;
                }
            }
            walls.remove(n);
        }
    }

    /// A Kruskal maze whose dead ends are opened: every carved cell with a single carved
    /// neighbour gets one random adjacent wall removed, in index order (chaser).
    pub fn generate_maze_no_dead_ends(&mut self, rng: &mut RandGen) {
        self.generate_maze(rng);
        for i in 0..self.array_dim * self.array_dim {
            if self.get_obj(i) == SPACE && self.neighbors(i, SPACE).len() == 1 {
                let walls = self.neighbors(i, WALL_OBJ);
                if !walls.is_empty() {
                    let n = rng.randn(walls.len() as i32) as usize;
                    self.grid.set_index(walls[n], SPACE);
                }
            }
        }
    }

    /// A maze with `num_doors` locked doors at forks, the agent's start, one key per door placed
    /// in the region reachable before that door, and the exit behind the last door.
    pub fn generate_maze_with_doors(&mut self, rng: &mut RandGen, num_doors: i32) {
        self.generate_maze(rng);

        let forks: Vec<i32> = (0..self.array_dim * self.array_dim)
            .filter(|&i| self.get_obj(i) == SPACE && self.neighbors(i, SPACE).len() > 2)
            .collect();
        let chosen = rng.choose_n(&forks, num_doors);
        let num_doors = chosen.len() as i32;
        for &i in &chosen {
            self.grid.set_index(i, DOOR_OBJ);
        }

        let space_cells = self.filter_cells(SPACE);
        let agent_cell = loop {
            let c = rng.choose_one(&space_cells);
            if self.neighbors(c, DOOR_OBJ).is_empty() {
                break c;
            }
        };
        self.grid.set_index(agent_cell, AGENT_OBJ);

        let mut s0 = BTreeSet::from([agent_cell]);
        for door_num in 0..=num_doors {
            let mut s1 = BTreeSet::new();
            let mut found_door = -1;
            if door_num < num_doors {
                found_door = self.expand_to_type(&s0, &mut s1, DOOR_OBJ);
                assert!(found_door >= 0, "maze door unreachable");
                self.grid.set_index(found_door, DOOR_OBJ + door_num + 1);
                s0.extend(s1.iter().copied());
            }
            self.expand_to_type(&s0, &mut s1, -999);
            let region: Vec<i32> = s1.iter().copied().collect();
            assert!(!region.is_empty(), "maze region without space for a key");
            let key_cell = rng.choose_one(&region);
            let obj = if door_num == num_doors {
                EXIT_OBJ
            } else {
                KEY_OBJ + door_num + 1
            };
            self.grid.set_index(key_cell, obj);
            s0.extend(s1);
            if found_door >= 0 {
                s0.insert(found_door);
            }
        }
    }

    /// Puts `num_objs` objects (`start_obj`, `start_obj + 1`, ...) on distinct carved cells other
    /// than cell 0 (the agent's corner).
    pub fn place_objects(&mut self, rng: &mut RandGen, start_obj: i32, num_objs: i32) {
        for j in 0..num_objs {
            let mut m = rng.randn(self.num_free_cells) as usize;
            while self.free_cells[m] == -1 || self.free_cells[m] == 0 {
                m = rng.randn(self.num_free_cells) as usize;
            }
            let cell = self.free_cells[m];
            self.free_cells[m] = -1;
            self.grid.set(
                cell % self.maze_dim + MAZE_OFFSET,
                cell / self.maze_dim + MAZE_OFFSET,
                start_obj + j,
            );
        }
    }
}
