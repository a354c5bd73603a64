//! The world state: 64 × 64 materials, the objects in a slab with a position index, registered
//! balancing chunks, the player's inventory and hidden counters, the step counter and daylight
//! (crafter.md §1–§4, §8, §9). The rules that change it live in `dynamics.rs`.

use super::rng::Rng;
use super::rules::{
    ACHIEVEMENT_COUNT, AREA, Achievement, CELLS, CHUNK, CHUNKS_PER_AXIS, Dir, INITIAL_INVENTORY,
    ITEM_COUNT, Item, Material, START, creature, daylight,
};

/// Number of balancing chunks (6 × 6; crafter.md §1).
pub const CHUNK_COUNT: usize = (CHUNKS_PER_AXIS * CHUNKS_PER_AXIS) as usize;

/// The kinds of objects (crafter.md §3), with their `semantic` ids minus 13 (§11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ObjectKind {
    /// The player (always slot 0).
    Player = 0,
    /// A cow (3 HP, random walk).
    Cow,
    /// A zombie (5 HP, chases and attacks).
    Zombie,
    /// A skeleton (3 HP, lives in tunnels, shoots arrows).
    Skeleton,
    /// An arrow in flight.
    Arrow,
    /// A placed sapling.
    Plant,
}

impl ObjectKind {
    /// Crafter's class name in lower case.
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Player => "player",
            ObjectKind::Cow => "cow",
            ObjectKind::Zombie => "zombie",
            ObjectKind::Skeleton => "skeleton",
            ObjectKind::Arrow => "arrow",
            ObjectKind::Plant => "plant",
        }
    }

    /// Whether this kind may stand on `m` (crafter.md §2, §3): the fuzz invariant.
    pub fn may_stand_on(self, m: Material) -> bool {
        match self {
            ObjectKind::Player => m.player_walkable(),
            ObjectKind::Cow | ObjectKind::Zombie | ObjectKind::Skeleton => m.creature_walkable(),
            ObjectKind::Arrow => m.arrow_passable(),
            ObjectKind::Plant => m == Material::Grass,
        }
    }
}

/// One object (crafter.md §3). The player's health lives in its inventory; `health` is unused for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Kind.
    pub kind: ObjectKind,
    /// Cell (x, y).
    pub pos: (i32, i32),
    /// Health (creatures and plants).
    pub health: i32,
    /// Zombie `cooldown`, skeleton `reload` or plant `grown`; 0 for others.
    pub counter: u32,
    /// Facing (player and arrows; `Down` for others).
    pub facing: Dir,
}

impl Object {
    /// A fresh object of `kind` at `pos` with the initial state of crafter.md §3.
    pub fn new(kind: ObjectKind, pos: (i32, i32)) -> Self {
        let health = match kind {
            ObjectKind::Player => 0,
            ObjectKind::Cow => creature::COW_HEALTH,
            ObjectKind::Zombie => creature::ZOMBIE_HEALTH,
            ObjectKind::Skeleton => creature::SKELETON_HEALTH,
            ObjectKind::Arrow => 0,
            ObjectKind::Plant => creature::PLANT_HEALTH,
        };
        Self {
            kind,
            pos,
            health,
            counter: 0,
            facing: Dir::Down,
        }
    }

    /// A plant is ripe after more than 300 updates (crafter.md §3, §7).
    pub fn ripe(&self) -> bool {
        self.kind == ObjectKind::Plant && self.counter > creature::PLANT_RIPE
    }
}

/// The player's non-positional state (crafter.md §3, §5, §6).
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerState {
    /// Inventory in display order (health, food, drink, energy first), each in [0, 9].
    pub inventory: [i32; ITEM_COUNT],
    /// Achievement counters (alphabetical); unlocked means ≥ 1.
    pub achievements: [u32; ACHIEVEMENT_COUNT],
    /// Sleeping flag.
    pub sleeping: bool,
    /// Hidden hunger counter.
    pub hunger: f32,
    /// Hidden thirst counter.
    pub thirst: f32,
    /// Hidden fatigue counter.
    pub fatigue: f32,
    /// Hidden recover counter.
    pub recover: f32,
    /// Health at the end of the previous player update (for waking when hurt, §5.7).
    pub last_health: i32,
}

impl Default for PlayerState {
    fn default() -> Self {
        Self {
            inventory: INITIAL_INVENTORY,
            achievements: [0; ACHIEVEMENT_COUNT],
            sleeping: false,
            hunger: 0.0,
            thirst: 0.0,
            fatigue: 0.0,
            recover: 0.0,
            last_health: INITIAL_INVENTORY[Item::Health as usize],
        }
    }
}

impl PlayerState {
    /// The count of `item`.
    pub fn get(&self, item: Item) -> i32 {
        self.inventory[item as usize]
    }

    /// A mutable reference to the count of `item` (clamped at the end of the player update).
    pub fn get_mut(&mut self, item: Item) -> &mut i32 {
        &mut self.inventory[item as usize]
    }

    /// Health.
    pub fn health(&self) -> i32 {
        self.get(Item::Health)
    }

    /// Sets health, clamped at 0 from below (crafter.md §3).
    pub fn set_health(&mut self, value: i32) {
        self.inventory[Item::Health as usize] = value.max(0);
    }

    /// Bumps an achievement counter.
    pub fn achieve(&mut self, a: Achievement) {
        self.achievements[a as usize] += 1;
    }
}

/// Chunk index of a cell (crafter.md §1: 12 × 12 chunks, the last row/column 4 wide).
#[inline]
pub fn chunk_of(pos: (i32, i32)) -> usize {
    ((pos.0 / CHUNK) * CHUNKS_PER_AXIS + pos.1 / CHUNK) as usize
}

/// The cell range `[x0, x1) × [y0, y1)` of chunk `c`.
pub fn chunk_bounds(c: usize) -> (i32, i32, i32, i32) {
    let cx = c as i32 / CHUNKS_PER_AXIS;
    let cy = c as i32 % CHUNKS_PER_AXIS;
    let x0 = cx * CHUNK;
    let y0 = cy * CHUNK;
    (x0, (x0 + CHUNK).min(AREA), y0, (y0 + CHUNK).min(AREA))
}

/// L1 distance (crafter.md §7: all distances are L1).
#[inline]
pub fn l1(a: (i32, i32), b: (i32, i32)) -> i32 {
    (a.0 - b.0).abs() + (a.1 - b.1).abs()
}

#[inline]
fn in_bounds(pos: (i32, i32)) -> bool {
    (0..AREA).contains(&pos.0) && (0..AREA).contains(&pos.1)
}

#[inline]
fn cell(pos: (i32, i32)) -> usize {
    // Row-major by y so that a world row is an image row (crafter.md §1: image row = y).
    (pos.1 * AREA + pos.0) as usize
}

/// The whole game state of one episode.
#[derive(Debug, Clone)]
pub struct World {
    materials: Box<[Material; CELLS]>,
    /// Slab slot + 1 of the object on each cell (0 = none).
    obj_map: Box<[u32; CELLS]>,
    /// Objects in creation order; a removed object's slot stays `None` until compaction.
    objects: Vec<Option<Object>>,
    live_objects: usize,
    /// Cells of each material per chunk, kept up to date by `set_material`.
    chunk_material_counts: [[u16; 13]; CHUNK_COUNT],
    chunk_registered: [bool; CHUNK_COUNT],
    /// Registered chunks in registration order (Python's dict order).
    chunk_order: Vec<u8>,
    /// The player's state.
    pub player: PlayerState,
    /// The single random stream of the episode (crafter.md §13).
    pub rng: Rng,
    /// Step counter (0 after reset).
    pub step: u32,
    /// Daylight of the current step (crafter.md §9).
    pub daylight: f64,
}

impl World {
    /// A world of `fill` everywhere with the player at the start cell, facing down, and nothing
    /// else; the random stream is seeded from `seed`. World generation starts from this.
    pub fn blank(seed: u64, fill: Material) -> Self {
        let mut w = Self {
            materials: Box::new([fill; CELLS]),
            obj_map: Box::new([0; CELLS]),
            objects: Vec::with_capacity(128),
            live_objects: 0,
            chunk_material_counts: [[0; 13]; CHUNK_COUNT],
            chunk_registered: [false; CHUNK_COUNT],
            chunk_order: Vec::with_capacity(CHUNK_COUNT),
            player: PlayerState::default(),
            rng: Rng::new(seed),
            step: 0,
            daylight: daylight(0),
        };
        for c in 0..CHUNK_COUNT {
            let (x0, x1, y0, y1) = chunk_bounds(c);
            w.chunk_material_counts[c][fill as usize] = ((x1 - x0) * (y1 - y0)) as u16;
        }
        // The player is added before world generation, so it is always first (crafter.md §3).
        w.add(Object::new(ObjectKind::Player, START));
        w
    }

    /// Material at `pos`; `Material::None` outside the world.
    #[inline]
    pub fn material(&self, pos: (i32, i32)) -> Material {
        if in_bounds(pos) {
            self.materials[cell(pos)]
        } else {
            Material::None
        }
    }

    /// Sets the material of an in-world cell (ignored outside).
    pub fn set_material(&mut self, pos: (i32, i32), m: Material) {
        if !in_bounds(pos) {
            return;
        }
        let i = cell(pos);
        let c = chunk_of(pos);
        let old = self.materials[i];
        self.chunk_material_counts[c][old as usize] -= 1;
        self.chunk_material_counts[c][m as usize] += 1;
        self.materials[i] = m;
    }

    /// The materials, row-major by y (index `y * 64 + x`).
    pub fn materials(&self) -> &[Material; CELLS] {
        &self.materials
    }

    /// Slot of the object on `pos`, if any.
    #[inline]
    pub fn object_at(&self, pos: (i32, i32)) -> Option<usize> {
        if !in_bounds(pos) {
            return None;
        }
        match self.obj_map[cell(pos)] {
            0 => None,
            s => Some(s as usize - 1),
        }
    }

    /// The object in `slot`, if it is alive.
    #[inline]
    pub fn object(&self, slot: usize) -> Option<&Object> {
        self.objects.get(slot).and_then(|o| o.as_ref())
    }

    /// Mutable access to the object in `slot`.
    #[inline]
    pub fn object_mut(&mut self, slot: usize) -> Option<&mut Object> {
        self.objects.get_mut(slot).and_then(|o| o.as_mut())
    }

    /// Number of slab slots (live and removed), i.e. the length of the update snapshot.
    pub fn slot_count(&self) -> usize {
        self.objects.len()
    }

    /// Live objects in creation order, with their slots.
    pub fn objects(&self) -> impl Iterator<Item = (usize, &Object)> {
        self.objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.as_ref().map(|o| (i, o)))
    }

    /// Number of live objects, the player included.
    pub fn object_count(&self) -> usize {
        self.live_objects
    }

    /// Number of live objects of `kind`.
    pub fn count(&self, kind: ObjectKind) -> usize {
        self.objects().filter(|(_, o)| o.kind == kind).count()
    }

    /// The player's cell.
    #[inline]
    pub fn player_pos(&self) -> (i32, i32) {
        self.objects[0].as_ref().map_or(START, |o| o.pos)
    }

    /// The player's facing.
    pub fn player_facing(&self) -> Dir {
        self.objects[0].as_ref().map_or(Dir::Down, |o| o.facing)
    }

    /// Sets the player's facing (for scripted tests).
    pub fn set_player_facing(&mut self, d: Dir) {
        if let Some(p) = self.objects[0].as_mut() {
            p.facing = d;
        }
    }

    /// True if `pos` is in the world, holds no object, and its material passes `walkable`.
    #[inline]
    pub fn is_free(&self, pos: (i32, i32), walkable: fn(Material) -> bool) -> bool {
        in_bounds(pos) && self.obj_map[cell(pos)] == 0 && walkable(self.materials[cell(pos)])
    }

    fn register_chunk(&mut self, c: usize) {
        if !self.chunk_registered[c] {
            self.chunk_registered[c] = true;
            self.chunk_order.push(c as u8);
        }
    }

    /// Registered chunks in registration order (crafter.md §8).
    pub fn registered_chunks(&self) -> &[u8] {
        &self.chunk_order
    }

    /// Cells of material `m` in chunk `c`.
    pub fn chunk_material_count(&self, c: usize, m: Material) -> u32 {
        u32::from(self.chunk_material_counts[c][m as usize])
    }

    /// Adds an object on a free in-world cell and registers its chunk; returns its slot, or `None`
    /// (nothing added) if the cell is outside the world or occupied.
    pub fn add(&mut self, obj: Object) -> Option<usize> {
        if !in_bounds(obj.pos) || self.obj_map[cell(obj.pos)] != 0 {
            return None;
        }
        let slot = self.objects.len();
        self.obj_map[cell(obj.pos)] = slot as u32 + 1;
        self.register_chunk(chunk_of(obj.pos));
        self.objects.push(Some(obj));
        self.live_objects += 1;
        Some(slot)
    }

    /// Removes the object in `slot` (no-op if already removed). The player is never removed.
    pub fn remove(&mut self, slot: usize) {
        if slot == 0 {
            return;
        }
        if let Some(obj) = self.objects.get_mut(slot).and_then(Option::take) {
            self.obj_map[cell(obj.pos)] = 0;
            self.live_objects -= 1;
        }
    }

    /// Moves the object in `slot` by `d` if the target is free for `walkable`; returns whether it
    /// moved. A removed object never moves (crafter.md §3, self-removal quirk).
    pub fn try_move(&mut self, slot: usize, d: (i32, i32), walkable: fn(Material) -> bool) -> bool {
        let Some(pos) = self.object(slot).map(|o| o.pos) else {
            return false;
        };
        let target = (pos.0 + d.0, pos.1 + d.1);
        if !self.is_free(target, walkable) {
            return false;
        }
        self.obj_map[cell(pos)] = 0;
        self.obj_map[cell(target)] = slot as u32 + 1;
        if let Some(o) = self.object_mut(slot) {
            o.pos = target;
        }
        self.register_chunk(chunk_of(target));
        true
    }

    /// Drops removed slots while keeping creation order (a no-op for the rules: only the order of
    /// live objects matters). Called between steps, never during the update loop.
    pub fn compact(&mut self) {
        if self.objects.len() < 2 * self.live_objects + 64 {
            return;
        }
        self.objects.retain(Option::is_some);
        self.obj_map.fill(0);
        for (slot, obj) in self.objects.iter().enumerate() {
            if let Some(o) = obj {
                self.obj_map[cell(o.pos)] = slot as u32 + 1;
            }
        }
    }

    /// Removes every object except the player (used by the scripted scenarios of the fixture).
    pub fn clear_creatures(&mut self) {
        for slot in 1..self.objects.len() {
            self.remove(slot);
        }
    }

    /// The `semantic` map of crafter.md §11: material ids 0..12, overwritten by object ids
    /// 13 (player) … 18 (plant); row-major by y.
    pub fn semantic(&self) -> Vec<u8> {
        let mut out: Vec<u8> = self.materials.iter().map(|&m| m as u8).collect();
        for (_, o) in self.objects() {
            out[cell(o.pos)] = 13 + o.kind as u8;
        }
        out
    }

    /// Panics with a message if an internal invariant is broken (used by the fuzz tests):
    /// the index matches the slab, objects stand on cells they may stand on, inventory in [0, 9].
    pub fn check_invariants(&self) {
        let mut seen = 0usize;
        for (slot, o) in self.objects() {
            seen += 1;
            assert!(in_bounds(o.pos), "object {slot} out of the world: {o:?}");
            assert_eq!(
                self.obj_map[cell(o.pos)] as usize,
                slot + 1,
                "index mismatch for {o:?}"
            );
            let m = self.material(o.pos);
            let ok = o.kind.may_stand_on(m)
                || (o.kind == ObjectKind::Player && self.player.health() == 0);
            assert!(ok, "{o:?} stands on {m:?}");
            assert!(
                self.chunk_registered[chunk_of(o.pos)],
                "chunk of {o:?} not registered"
            );
        }
        assert_eq!(seen, self.live_objects);
        let indexed = self.obj_map.iter().filter(|&&s| s != 0).count();
        assert_eq!(indexed, seen, "index holds stale entries");
        for (i, &v) in self.player.inventory.iter().enumerate() {
            assert!((0..=9).contains(&v), "inventory[{i}] = {v}");
        }
        for c in 0..CHUNK_COUNT {
            let (x0, x1, y0, y1) = chunk_bounds(c);
            let total: u32 = (0..13)
                .map(|m| u32::from(self.chunk_material_counts[c][m]))
                .sum();
            assert_eq!(total as i32, (x1 - x0) * (y1 - y0));
        }
    }
}
