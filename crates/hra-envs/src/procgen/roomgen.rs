//! Procgen's cave generator (`roomgen.cpp`, `RoomGenerator`): a cellular automaton that smooths
//! random walls into caves, the largest 4-connected room of open cells, a breadth-first path
//! between two cells and the widening of a set of cells (jumper, caveflyer).
//!
//! It works on the game's own grid, as the C++ does through its `BasicAbstractGame *`: lookups
//! outside the grid read the engine's `out_of_bounds_object` (both games keep it at `WALL_OBJ`
//! while they generate). Sets are [`BTreeSet`]s, which iterate in ascending order like the C++
//! `std::set<int>`. The generator draws no random numbers.

use std::collections::{BTreeSet, VecDeque};

use super::engine::{Engine, SPACE, WALL_OBJ};

/// `to_grid_idx` of a cell outside the grid (`INVALID_IDX` of `object-ids.h`).
const INVALID_IDX: i32 = -2;

/// The 4-neighbours in the C++ loop order (`i`, `j` from -1 to 1 with exactly one of them 0).
const SIDE_NEIGHBOURS: [(i32, i32); 4] = [(-1, 0), (0, -1), (0, 1), (1, 0)];

fn grid_xy(eng: &Engine, idx: i32) -> (i32, i32) {
    (idx % eng.main_width, idx / eng.main_width)
}

fn grid_idx(eng: &Engine, x: i32, y: i32) -> i32 {
    eng.to_grid_idx(x, y).unwrap_or(INVALID_IDX)
}

/// Cells of `kind` in the 3 × 3 block around `idx`, the cell itself included (`count_neighbors`).
fn count_neighbours(eng: &Engine, idx: i32, kind: i32) -> usize {
    let (x, y) = grid_xy(eng, idx);
    (-1..=1)
        .flat_map(|i| (-1..=1).map(move |j| (i, j)))
        .filter(|&(i, j)| eng.get_obj(x + i, y + j) == kind)
        .count()
}

/// One step of the cave automaton (`update`): a cell becomes a wall when at least 5 of the 9
/// cells of its block are walls (outside cells count as `out_of_bounds_object`), else open.
pub(crate) fn update(eng: &mut Engine) {
    let next: Vec<i32> = (0..eng.grid_size)
        .map(|i| {
            if count_neighbours(eng, i, WALL_OBJ) >= 5 {
                WALL_OBJ
            } else {
                SPACE
            }
        })
        .collect();
    for (i, v) in (0..).zip(next) {
        eng.set_obj_index(i, v);
    }
}

/// The open cells 4-connected to `idx` (`build_room`). As in the C++, `idx` itself is only in
/// the room when a neighbour reaches back to it, so a lone open cell makes an empty room.
fn build_room(eng: &Engine, idx: i32) -> BTreeSet<i32> {
    let mut room = BTreeSet::new();
    if eng.get_obj_index(idx) != SPACE {
        return room;
    }
    let mut queue = VecDeque::from([idx]);
    while let Some(curr) = queue.pop_front() {
        if eng.get_obj_index(curr) != SPACE {
            continue;
        }
        let (x, y) = grid_xy(eng, curr);
        for (i, j) in SIDE_NEIGHBOURS {
            let next = grid_idx(eng, x + i, y + j);
            if !room.contains(&next) && eng.get_obj_index(next) == SPACE {
                queue.push_back(next);
                room.insert(next);
            }
        }
    }
    room
}

/// The cells of a shortest 4-connected open path from `src` to `dst`, both included, found
/// breadth-first with neighbours in the C++ order (`find_path`). Empty when `src` is not open
/// or `dst` cannot be reached (the C++ then reads past its search list; the games only ask
/// for cells of one room).
pub(crate) fn find_path(eng: &Engine, src: i32, dst: i32) -> Vec<i32> {
    if eng.get_obj_index(src) != SPACE {
        return Vec::new();
    }
    // like the C++, `src` is not marked as covered, so a neighbour may list it again
    let mut covered = BTreeSet::new();
    let mut expanded = vec![src];
    let mut parents = vec![-1i32];
    let mut search = 0usize;
    let mut found = false;
    while search < expanded.len() {
        let curr = expanded[search];
        if curr == dst {
            found = true;
            break;
        }
        // every listed cell is open (checked before listing), so the C++'s `continue` on a
        // closed cell, which would not advance its index, never runs
        let (x, y) = grid_xy(eng, curr);
        for (i, j) in SIDE_NEIGHBOURS {
            let next = grid_idx(eng, x + i, y + j);
            if !covered.contains(&next) && eng.get_obj_index(next) == SPACE {
                expanded.push(next);
                parents.push(search as i32);
                covered.insert(next);
            }
        }
        search += 1;
    }
    if !found {
        return Vec::new();
    }
    let mut path = Vec::new();
    let mut at = search as i32;
    while at >= 0 {
        path.push(expanded[at as usize]);
        at = parents[at as usize];
    }
    path.reverse();
    path
}

/// The largest room of open cells, the first found (in cell order) among equally large ones
/// (`find_best_room`).
pub(crate) fn find_best_room(eng: &Engine) -> BTreeSet<i32> {
    let mut all_rooms = BTreeSet::new();
    let mut best = BTreeSet::new();
    let mut best_size: i64 = -1;
    for i in 0..eng.grid_size {
        if eng.get_obj_index(i) == SPACE && !all_rooms.contains(&i) {
            let room = build_room(eng, i);
            all_rooms.extend(room.iter().copied());
            if room.len() as i64 > best_size {
                best_size = room.len() as i64;
                best = room;
            }
        }
    }
    best
}

/// Grows `set` `n` times by the open 8-neighbours of the cells added last (`expand_room`).
pub(crate) fn expand_room(eng: &Engine, set: &mut BTreeSet<i32>, n: i32) {
    let mut curr = set.clone();
    for _ in 0..n {
        let mut next = BTreeSet::new();
        for &idx in &curr {
            if eng.get_obj_index(idx) != SPACE {
                continue;
            }
            let (x, y) = grid_xy(eng, idx);
            for i in -1..=1 {
                for j in -1..=1 {
                    if i == 0 && j == 0 {
                        continue;
                    }
                    let nb = grid_idx(eng, x + i, y + j);
                    if !set.contains(&nb) && eng.get_obj_index(nb) == SPACE {
                        set.insert(nb);
                        next.insert(nb);
                    }
                }
            }
        }
        curr = next;
    }
}
