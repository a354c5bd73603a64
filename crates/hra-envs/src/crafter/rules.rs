//! Crafter's rules as data: actions, materials, items, achievements and the collect / place / make
//! tables (crafter.md §1, §2, §5), life-stat constants (§6), creature numbers (§7) and the balancing
//! table (§8). Every number here is read from crafter.md; the code elsewhere only interprets them.

/// World side length in cells (crafter.md §1: 64 × 64).
pub const AREA: i32 = 64;
/// Number of world cells.
pub const CELLS: usize = (AREA * AREA) as usize;
/// Player start cell (crafter.md §1: area // 2).
pub const START: (i32, i32) = (32, 32);
/// Local view in cells: 9 wide, 7 tall (crafter.md §1, §12).
pub const VIEW_W: i32 = 9;
/// Local view height in cells (the other 2 of the 9 rows are the inventory).
pub const VIEW_H: i32 = 7;
/// Objects update only when their L1 distance to the player is below this (crafter.md §1, §4).
pub const UPDATE_RADIUS: i32 = 18;
/// Balancing runs on steps that are multiples of this (crafter.md §1, §8).
pub const BALANCE_PERIOD: u32 = 10;
/// Chunk side for balancing (crafter.md §1).
pub const CHUNK: i32 = 12;
/// Chunks per axis: [0,12) … [48,60) and the 4-wide [60,64) (crafter.md §1).
pub const CHUNKS_PER_AXIS: i32 = (AREA + CHUNK - 1) / CHUNK;
/// Day length in steps (crafter.md §9).
pub const DAY_LENGTH: f64 = 300.0;
/// Episode step limit; reaching it truncates (crafter.md §1, §11).
pub const MAX_STEPS: u32 = 10_000;
/// Cap of every inventory entry (crafter.md §2).
pub const ITEM_MAX: i32 = 9;

/// The 17 actions, in Crafter's index order (crafter.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Action {
    Noop = 0,
    MoveLeft,
    MoveRight,
    MoveUp,
    MoveDown,
    Do,
    Sleep,
    PlaceStone,
    PlaceTable,
    PlaceFurnace,
    PlacePlant,
    MakeWoodPickaxe,
    MakeStonePickaxe,
    MakeIronPickaxe,
    MakeWoodSword,
    MakeStoneSword,
    MakeIronSword,
}

impl Action {
    /// All actions by index.
    pub const ALL: [Action; 17] = [
        Action::Noop,
        Action::MoveLeft,
        Action::MoveRight,
        Action::MoveUp,
        Action::MoveDown,
        Action::Do,
        Action::Sleep,
        Action::PlaceStone,
        Action::PlaceTable,
        Action::PlaceFurnace,
        Action::PlacePlant,
        Action::MakeWoodPickaxe,
        Action::MakeStonePickaxe,
        Action::MakeIronPickaxe,
        Action::MakeWoodSword,
        Action::MakeStoneSword,
        Action::MakeIronSword,
    ];
    /// Number of actions.
    pub const COUNT: usize = 17;

    /// The action of index `i`, if `i < 17`.
    pub fn from_index(i: usize) -> Option<Action> {
        Self::ALL.get(i).copied()
    }

    /// Crafter's action name.
    pub fn name(self) -> &'static str {
        ACTION_NAMES[self as usize]
    }
}

/// Crafter's action names by index (crafter.md §2).
pub const ACTION_NAMES: [&str; 17] = [
    "noop",
    "move_left",
    "move_right",
    "move_up",
    "move_down",
    "do",
    "sleep",
    "place_stone",
    "place_table",
    "place_furnace",
    "place_plant",
    "make_wood_pickaxe",
    "make_stone_pickaxe",
    "make_iron_pickaxe",
    "make_wood_sword",
    "make_stone_sword",
    "make_iron_sword",
];

/// A facing / movement direction (crafter.md §1; y grows downward).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Dir {
    Left = 0,
    Right,
    Up,
    Down,
}

impl Dir {
    /// The four directions, in the order of the move actions.
    pub const ALL: [Dir; 4] = [Dir::Left, Dir::Right, Dir::Up, Dir::Down];

    /// The (dx, dy) step of this direction.
    pub const fn delta(self) -> (i32, i32) {
        match self {
            Dir::Left => (-1, 0),
            Dir::Right => (1, 0),
            Dir::Up => (0, -1),
            Dir::Down => (0, 1),
        }
    }

    /// The direction of a unit step, `None` for (0, 0) or a non-unit vector.
    pub const fn from_delta(d: (i32, i32)) -> Option<Dir> {
        match d {
            (-1, 0) => Some(Dir::Left),
            (1, 0) => Some(Dir::Right),
            (0, -1) => Some(Dir::Up),
            (0, 1) => Some(Dir::Down),
            _ => None,
        }
    }
}

/// Materials with Crafter's ids (crafter.md §2; 0 = none / outside the world).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Material {
    None = 0,
    Water,
    Grass,
    Stone,
    Path,
    Sand,
    Tree,
    Lava,
    Coal,
    Iron,
    Diamond,
    Table,
    Furnace,
}

impl Material {
    /// All materials by id.
    pub const ALL: [Material; 13] = [
        Material::None,
        Material::Water,
        Material::Grass,
        Material::Stone,
        Material::Path,
        Material::Sand,
        Material::Tree,
        Material::Lava,
        Material::Coal,
        Material::Iron,
        Material::Diamond,
        Material::Table,
        Material::Furnace,
    ];
    /// Number of material ids (including `None`).
    pub const COUNT: usize = 13;

    /// The material of id `id`.
    pub fn from_id(id: u8) -> Option<Material> {
        Self::ALL.get(id as usize).copied()
    }

    /// Crafter's material name.
    pub fn name(self) -> &'static str {
        MATERIAL_NAMES[self as usize]
    }

    /// Walkable by the player (grass, sand, path, and lava, which kills; crafter.md §2, §3).
    pub const fn player_walkable(self) -> bool {
        matches!(
            self,
            Material::Grass | Material::Sand | Material::Path | Material::Lava
        )
    }

    /// Walkable by cows, zombies and skeletons (crafter.md §2).
    pub const fn creature_walkable(self) -> bool {
        matches!(self, Material::Grass | Material::Sand | Material::Path)
    }

    /// Arrows fly through it (crafter.md §2, §7).
    pub const fn arrow_passable(self) -> bool {
        matches!(
            self,
            Material::Grass | Material::Sand | Material::Path | Material::Water | Material::Lava
        )
    }
}

/// Material names by id (crafter.md §2).
pub const MATERIAL_NAMES: [&str; 13] = [
    "none", "water", "grass", "stone", "path", "sand", "tree", "lava", "coal", "iron", "diamond",
    "table", "furnace",
];

/// Inventory items in display order (crafter.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Item {
    Health = 0,
    Food,
    Drink,
    Energy,
    Sapling,
    Wood,
    Stone,
    Coal,
    Iron,
    Diamond,
    WoodPickaxe,
    StonePickaxe,
    IronPickaxe,
    WoodSword,
    StoneSword,
    IronSword,
}

/// Number of inventory items.
pub const ITEM_COUNT: usize = 16;

impl Item {
    /// All items in display order.
    pub const ALL: [Item; ITEM_COUNT] = [
        Item::Health,
        Item::Food,
        Item::Drink,
        Item::Energy,
        Item::Sapling,
        Item::Wood,
        Item::Stone,
        Item::Coal,
        Item::Iron,
        Item::Diamond,
        Item::WoodPickaxe,
        Item::StonePickaxe,
        Item::IronPickaxe,
        Item::WoodSword,
        Item::StoneSword,
        Item::IronSword,
    ];

    /// Crafter's item name.
    pub fn name(self) -> &'static str {
        ITEM_NAMES[self as usize]
    }
}

/// Item names in display order (crafter.md §2).
pub const ITEM_NAMES: [&str; ITEM_COUNT] = [
    "health",
    "food",
    "drink",
    "energy",
    "sapling",
    "wood",
    "stone",
    "coal",
    "iron",
    "diamond",
    "wood_pickaxe",
    "stone_pickaxe",
    "iron_pickaxe",
    "wood_sword",
    "stone_sword",
    "iron_sword",
];

/// Initial inventory (crafter.md §2: 9 health, food, drink, energy; 0 of everything else).
pub const INITIAL_INVENTORY: [i32; ITEM_COUNT] = [9, 9, 9, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];

/// The 22 achievements in alphabetical order, the order of `info["achievements"]` (crafter.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Achievement {
    CollectCoal = 0,
    CollectDiamond,
    CollectDrink,
    CollectIron,
    CollectSapling,
    CollectStone,
    CollectWood,
    DefeatSkeleton,
    DefeatZombie,
    EatCow,
    EatPlant,
    MakeIronPickaxe,
    MakeIronSword,
    MakeStonePickaxe,
    MakeStoneSword,
    MakeWoodPickaxe,
    MakeWoodSword,
    PlaceFurnace,
    PlacePlant,
    PlaceStone,
    PlaceTable,
    WakeUp,
}

/// Number of achievements.
pub const ACHIEVEMENT_COUNT: usize = 22;

impl Achievement {
    /// All achievements, alphabetical.
    pub const ALL: [Achievement; ACHIEVEMENT_COUNT] = [
        Achievement::CollectCoal,
        Achievement::CollectDiamond,
        Achievement::CollectDrink,
        Achievement::CollectIron,
        Achievement::CollectSapling,
        Achievement::CollectStone,
        Achievement::CollectWood,
        Achievement::DefeatSkeleton,
        Achievement::DefeatZombie,
        Achievement::EatCow,
        Achievement::EatPlant,
        Achievement::MakeIronPickaxe,
        Achievement::MakeIronSword,
        Achievement::MakeStonePickaxe,
        Achievement::MakeStoneSword,
        Achievement::MakeWoodPickaxe,
        Achievement::MakeWoodSword,
        Achievement::PlaceFurnace,
        Achievement::PlacePlant,
        Achievement::PlaceStone,
        Achievement::PlaceTable,
        Achievement::WakeUp,
    ];

    /// Crafter's achievement name.
    pub fn name(self) -> &'static str {
        ACHIEVEMENT_NAMES[self as usize]
    }
}

/// Achievement names, alphabetical (crafter.md §2).
pub const ACHIEVEMENT_NAMES: [&str; ACHIEVEMENT_COUNT] = [
    "collect_coal",
    "collect_diamond",
    "collect_drink",
    "collect_iron",
    "collect_sapling",
    "collect_stone",
    "collect_wood",
    "defeat_skeleton",
    "defeat_zombie",
    "eat_cow",
    "eat_plant",
    "make_iron_pickaxe",
    "make_iron_sword",
    "make_stone_pickaxe",
    "make_stone_sword",
    "make_wood_pickaxe",
    "make_wood_sword",
    "place_furnace",
    "place_plant",
    "place_stone",
    "place_table",
    "wake_up",
];

/// One collect rule: `do` facing `material` with no object on it (crafter.md §2, §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollectRule {
    /// The material faced.
    pub material: Material,
    /// A tool that must be held (not consumed), if any.
    pub requires: Option<Item>,
    /// The item received (+1).
    pub receive: Item,
    /// Probability of receiving it (one uniform draw).
    pub probability: f64,
    /// What the cell becomes ("leaves"), set before the draw.
    pub leaves: Material,
    /// The achievement counter bumped on success.
    pub achievement: Achievement,
}

/// The collect table (crafter.md §2).
pub const COLLECT: [CollectRule; 7] = [
    CollectRule {
        material: Material::Tree,
        requires: None,
        receive: Item::Wood,
        probability: 1.0,
        leaves: Material::Grass,
        achievement: Achievement::CollectWood,
    },
    CollectRule {
        material: Material::Stone,
        requires: Some(Item::WoodPickaxe),
        receive: Item::Stone,
        probability: 1.0,
        leaves: Material::Path,
        achievement: Achievement::CollectStone,
    },
    CollectRule {
        material: Material::Coal,
        requires: Some(Item::WoodPickaxe),
        receive: Item::Coal,
        probability: 1.0,
        leaves: Material::Path,
        achievement: Achievement::CollectCoal,
    },
    CollectRule {
        material: Material::Iron,
        requires: Some(Item::StonePickaxe),
        receive: Item::Iron,
        probability: 1.0,
        leaves: Material::Path,
        achievement: Achievement::CollectIron,
    },
    CollectRule {
        material: Material::Diamond,
        requires: Some(Item::IronPickaxe),
        receive: Item::Diamond,
        probability: 1.0,
        leaves: Material::Path,
        achievement: Achievement::CollectDiamond,
    },
    CollectRule {
        material: Material::Water,
        requires: None,
        receive: Item::Drink,
        probability: 1.0,
        leaves: Material::Water,
        achievement: Achievement::CollectDrink,
    },
    CollectRule {
        material: Material::Grass,
        requires: None,
        receive: Item::Sapling,
        probability: 0.1,
        leaves: Material::Grass,
        achievement: Achievement::CollectSapling,
    },
];

/// The collect rule for `material`, if it is collectable.
pub fn collect_rule(material: Material) -> Option<&'static CollectRule> {
    COLLECT.iter().find(|r| r.material == material)
}

/// What a place action produces (crafter.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaceResult {
    /// The target cell's material becomes this.
    Material(Material),
    /// A Plant object (sapling) is added on the target cell; the material stays.
    Plant,
}

/// One place rule (crafter.md §2). The target cell must hold no object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaceRule {
    /// The action.
    pub action: Action,
    /// Item and amount consumed.
    pub consumes: (Item, i32),
    /// Allowed target materials.
    pub targets: &'static [Material],
    /// The result.
    pub result: PlaceResult,
    /// The achievement bumped.
    pub achievement: Achievement,
}

/// The place table (crafter.md §2, §18.3: table 2 wood, furnace 4 stone).
pub const PLACE: [PlaceRule; 4] = [
    PlaceRule {
        action: Action::PlaceStone,
        consumes: (Item::Stone, 1),
        targets: &[
            Material::Grass,
            Material::Sand,
            Material::Path,
            Material::Water,
            Material::Lava,
        ],
        result: PlaceResult::Material(Material::Stone),
        achievement: Achievement::PlaceStone,
    },
    PlaceRule {
        action: Action::PlaceTable,
        consumes: (Item::Wood, 2),
        targets: &[Material::Grass, Material::Sand, Material::Path],
        result: PlaceResult::Material(Material::Table),
        achievement: Achievement::PlaceTable,
    },
    PlaceRule {
        action: Action::PlaceFurnace,
        consumes: (Item::Stone, 4),
        targets: &[Material::Grass, Material::Sand, Material::Path],
        result: PlaceResult::Material(Material::Furnace),
        achievement: Achievement::PlaceFurnace,
    },
    PlaceRule {
        action: Action::PlacePlant,
        consumes: (Item::Sapling, 1),
        targets: &[Material::Grass],
        result: PlaceResult::Plant,
        achievement: Achievement::PlacePlant,
    },
];

/// One make (crafting) rule (crafter.md §2): needs every station in `nearby` somewhere in the 3 × 3
/// block centred on the player.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MakeRule {
    /// The action.
    pub action: Action,
    /// Items and amounts consumed.
    pub consumes: &'static [(Item, i32)],
    /// Required stations.
    pub nearby: &'static [Material],
    /// The item made (+1).
    pub gives: Item,
    /// The achievement bumped.
    pub achievement: Achievement,
}

/// The make table (crafter.md §2).
pub const MAKE: [MakeRule; 6] = [
    MakeRule {
        action: Action::MakeWoodPickaxe,
        consumes: &[(Item::Wood, 1)],
        nearby: &[Material::Table],
        gives: Item::WoodPickaxe,
        achievement: Achievement::MakeWoodPickaxe,
    },
    MakeRule {
        action: Action::MakeStonePickaxe,
        consumes: &[(Item::Wood, 1), (Item::Stone, 1)],
        nearby: &[Material::Table],
        gives: Item::StonePickaxe,
        achievement: Achievement::MakeStonePickaxe,
    },
    MakeRule {
        action: Action::MakeIronPickaxe,
        consumes: &[(Item::Wood, 1), (Item::Coal, 1), (Item::Iron, 1)],
        nearby: &[Material::Table, Material::Furnace],
        gives: Item::IronPickaxe,
        achievement: Achievement::MakeIronPickaxe,
    },
    MakeRule {
        action: Action::MakeWoodSword,
        consumes: &[(Item::Wood, 1)],
        nearby: &[Material::Table],
        gives: Item::WoodSword,
        achievement: Achievement::MakeWoodSword,
    },
    MakeRule {
        action: Action::MakeStoneSword,
        consumes: &[(Item::Wood, 1), (Item::Stone, 1)],
        nearby: &[Material::Table],
        gives: Item::StoneSword,
        achievement: Achievement::MakeStoneSword,
    },
    MakeRule {
        action: Action::MakeIronSword,
        consumes: &[(Item::Wood, 1), (Item::Coal, 1), (Item::Iron, 1)],
        nearby: &[Material::Table, Material::Furnace],
        gives: Item::IronSword,
        achievement: Achievement::MakeIronSword,
    },
];

/// Damage of the player's `do` by the best sword held, best first (crafter.md §5); 1 without one.
pub const SWORD_DAMAGE: [(Item, i32); 3] = [
    (Item::IronSword, 5),
    (Item::StoneSword, 3),
    (Item::WoodSword, 2),
];
/// Damage without a sword (crafter.md §5).
pub const BARE_HAND_DAMAGE: i32 = 1;
/// Food from eating a cow (crafter.md §5).
pub const COW_FOOD: i32 = 6;
/// Food from eating a ripe plant (crafter.md §5).
pub const PLANT_FOOD: i32 = 4;

/// Life-stat counters (crafter.md §6): per-step increments and thresholds.
pub mod life {
    /// Hunger per step awake / asleep; food −1 when hunger > 25.
    pub const HUNGER_AWAKE: f32 = 1.0;
    /// Hunger per step asleep.
    pub const HUNGER_ASLEEP: f32 = 0.5;
    /// Strict threshold for food −1.
    pub const HUNGER_LIMIT: f32 = 25.0;
    /// Thirst per step awake.
    pub const THIRST_AWAKE: f32 = 1.0;
    /// Thirst per step asleep.
    pub const THIRST_ASLEEP: f32 = 0.5;
    /// Strict threshold for drink −1.
    pub const THIRST_LIMIT: f32 = 20.0;
    /// Fatigue per step awake (asleep: `min(fatigue − 1, 0)`).
    pub const FATIGUE_AWAKE: f32 = 1.0;
    /// Strict threshold for energy −1.
    pub const FATIGUE_LIMIT: f32 = 30.0;
    /// Strict lower threshold for energy +1 while asleep.
    pub const FATIGUE_REST_LIMIT: f32 = -10.0;
    /// Recover per step when all needs are met: awake.
    pub const RECOVER_MET_AWAKE: f32 = 1.0;
    /// Recover per step when all needs are met: asleep.
    pub const RECOVER_MET_ASLEEP: f32 = 2.0;
    /// Recover per step when a need is unmet: awake (subtracted).
    pub const RECOVER_UNMET_AWAKE: f32 = 1.0;
    /// Recover per step when a need is unmet: asleep (subtracted).
    pub const RECOVER_UNMET_ASLEEP: f32 = 0.5;
    /// Strict threshold for health +1.
    pub const RECOVER_LIMIT: f32 = 25.0;
    /// Strict lower threshold for health −1.
    pub const DEGEN_LIMIT: f32 = -15.0;
}

/// Creature numbers (crafter.md §3, §7).
pub mod creature {
    /// Cow health.
    pub const COW_HEALTH: i32 = 3;
    /// Probability that a cow makes a random move in an update.
    pub const COW_MOVE_PROB: f64 = 0.5;
    /// Zombie health.
    pub const ZOMBIE_HEALTH: i32 = 5;
    /// Zombies chase within this L1 distance.
    pub const ZOMBIE_CHASE_DIST: i32 = 8;
    /// Probability of chasing when near (else a random move).
    pub const ZOMBIE_CHASE_PROB: f64 = 0.9;
    /// Probability of the long axis when chasing.
    pub const ZOMBIE_LONG_AXIS_PROB: f64 = 0.8;
    /// Zombie damage to an awake player.
    pub const ZOMBIE_DAMAGE: i32 = 2;
    /// Zombie damage to a sleeping player.
    pub const ZOMBIE_SLEEP_DAMAGE: i32 = 7;
    /// Cooldown after an attack.
    pub const ZOMBIE_COOLDOWN: u32 = 5;
    /// Skeleton health.
    pub const SKELETON_HEALTH: i32 = 3;
    /// Skeletons retreat within this distance.
    pub const SKELETON_RETREAT_DIST: i32 = 3;
    /// Probability of the long axis when retreating or approaching.
    pub const SKELETON_LONG_AXIS_PROB: f64 = 0.6;
    /// Skeletons shoot within this distance.
    pub const SKELETON_SHOOT_DIST: i32 = 5;
    /// Probability of a shot attempt when near.
    pub const SKELETON_SHOOT_PROB: f64 = 0.5;
    /// Reload after a shot.
    pub const SKELETON_RELOAD: u32 = 4;
    /// Skeletons approach within this distance.
    pub const SKELETON_APPROACH_DIST: i32 = 8;
    /// Probability of approaching.
    pub const SKELETON_APPROACH_PROB: f64 = 0.3;
    /// Probability of a random move otherwise.
    pub const SKELETON_WANDER_PROB: f64 = 0.2;
    /// Arrow damage to any object.
    pub const ARROW_DAMAGE: i32 = 2;
    /// Plant (sapling) health.
    pub const PLANT_HEALTH: i32 = 1;
    /// A plant is ripe when `grown` exceeds this.
    pub const PLANT_RIPE: u32 = 300;
}

/// Kinds of balanced creatures (crafter.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Balanced {
    /// Zombies.
    Zombie,
    /// Skeletons.
    Skeleton,
    /// Cows.
    Cow,
}

/// One row of the balancing table (crafter.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceRule {
    /// The creature.
    pub creature: Balanced,
    /// Spawn material.
    pub material: Material,
    /// Minimum L1 distance to the player for a spawn.
    pub spawn_dist: i32,
    /// Minimum L1 distance to the player for a despawn.
    pub despawn_dist: i32,
    /// Spawn probability.
    pub spawn_prob: f64,
    /// Despawn probability.
    pub despawn_prob: f64,
    /// Fewer spawn-material cells than this in the chunk make the target minimum 0.
    pub min_space: u32,
    /// Target minimum otherwise: `min_base + min_daylight * daylight`.
    pub min_base: f64,
    /// Daylight factor of the target minimum.
    pub min_daylight: f64,
    /// Target maximum: `max_base + max_daylight * daylight`.
    pub max_base: f64,
    /// Daylight factor of the target maximum.
    pub max_daylight: f64,
}

impl BalanceRule {
    /// The (min, max) targets, truncated to integers (crafter.md §8).
    pub fn targets(&self, space: u32, daylight: f64) -> (i32, i32) {
        let min = if space < self.min_space {
            0.0
        } else {
            self.min_base + self.min_daylight * daylight
        };
        let max = self.max_base + self.max_daylight * daylight;
        // Python's int() truncates toward zero.
        (min.trunc() as i32, max.trunc() as i32)
    }
}

/// The balancing table, in Crafter's order: zombies, skeletons, cows (crafter.md §8).
pub const BALANCE: [BalanceRule; 3] = [
    BalanceRule {
        creature: Balanced::Zombie,
        material: Material::Grass,
        spawn_dist: 6,
        despawn_dist: 0,
        spawn_prob: 0.3,
        despawn_prob: 0.4,
        min_space: 50,
        min_base: 3.5,
        min_daylight: -3.0,
        max_base: 3.5,
        max_daylight: -3.0,
    },
    BalanceRule {
        creature: Balanced::Skeleton,
        material: Material::Path,
        spawn_dist: 7,
        despawn_dist: 7,
        spawn_prob: 0.1,
        despawn_prob: 0.1,
        min_space: 6,
        min_base: 1.0,
        min_daylight: 0.0,
        max_base: 2.0,
        max_daylight: 0.0,
    },
    BalanceRule {
        creature: Balanced::Cow,
        material: Material::Grass,
        spawn_dist: 5,
        despawn_dist: 5,
        spawn_prob: 0.01,
        despawn_prob: 0.1,
        min_space: 30,
        min_base: 1.0,
        min_daylight: 0.0,
        max_base: 1.5,
        max_daylight: 1.0,
    },
];

/// Daylight at step `t` (crafter.md §9): `1 − |cos(π·((t/300) mod 1 + 0.3))|³`.
pub fn daylight(step: u32) -> f64 {
    let progress = (f64::from(step) / DAY_LENGTH) % 1.0 + 0.3;
    1.0 - (std::f64::consts::PI * progress).cos().abs().powi(3)
}
