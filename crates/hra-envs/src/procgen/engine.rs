//! The game engine shared by the ported games: procgen's `Game` (episode bookkeeping, level
//! seeds, time limit) and `BasicAbstractGame` (grid, entities, movement and collisions).
//!
//! Arithmetic follows the C++ types: entity state is `f32`; where the C++ mixes a `float` with a
//! `double` literal or a `double`-returning helper (`0.9 * vx`, `sign(..) * r`), the expression is
//! evaluated in `f64` and rounded to `f32` at the same point the C++ assignment does.

use super::DistributionMode;
use super::draw::{self, Frame};
use super::painter::RectF;
use super::rng::RandGen;
use super::seeding::LevelSeeder;

/// Object id of "no object" (also what an out-of-bounds lookup returns in most games).
pub const INVALID_OBJ: i32 = -1;
/// Entity type of the agent.
pub const PLAYER: i32 = 0;
/// Grid id of an empty cell.
pub const SPACE: i32 = 100;
/// Grid id of a wall.
pub const WALL_OBJ: i32 = 51;
/// Maze generator id of the exit cell.
pub const EXIT_OBJ: i32 = 52;
/// Maze generator id of the agent's start cell.
pub const AGENT_OBJ: i32 = 53;
/// Entity type of an explosion (first of five animation frames).
pub const EXPLOSION: i32 = 54;
/// Last explosion animation frame.
pub const EXPLOSION5: i32 = 58;
/// Entity type of a trail particle.
pub const TRAIL: i32 = 59;
/// Maze generator id of a door (`DOOR_OBJ + k` is the door of key `k`).
pub const DOOR_OBJ: i32 = 200;
/// Maze generator id of a key (`KEY_OBJ + k` is key `k`).
pub const KEY_OBJ: i32 = 300;

/// Image index stride between themes of one type (`MAX_ASSETS` in the C++).
const MAX_ASSETS: i32 = 100;
const PI: f32 = std::f32::consts::PI;
const MAXVTHETA: f32 = 15.0 * PI / 180.0;
const MIXRATEROT: f32 = 0.5;
/// Collision slack; negative, so touching objects do not collide.
const POS_EPS: f32 = -0.001;
/// Index of the agent in the entity list (the C++ pushes it first after every `entities.clear()`).
pub(crate) const AGENT: usize = 0;

/// A PNG asset a game draws: path in procgen's `data/assets`, pixel width and height. Only the
/// size enters the game logic (aspect ratios, theme counts).
pub(crate) type Asset = (&'static str, u32, u32);

// The background sets of `resources.cpp` (`images_load`): each game draws one picture of its set
// per level (`background_index`, one `randn(len)` draw); paths are under procgen's `data/assets`.
/// `topdown_backgrounds` (maze, heist, …).
pub(crate) const TOPDOWN_BACKGROUNDS: &[&str] = &[
    "topdown_backgrounds/floortiles.png",
    "topdown_backgrounds/backgrounddetailed1.png",
    "topdown_backgrounds/backgrounddetailed2.png",
    "topdown_backgrounds/backgrounddetailed3.png",
    "topdown_backgrounds/backgrounddetailed4.png",
    "topdown_backgrounds/backgrounddetailed5.png",
    "topdown_backgrounds/backgrounddetailed6.png",
    "topdown_backgrounds/backgrounddetailed7.png",
    "topdown_backgrounds/backgrounddetailed8.png",
];
/// `water_backgrounds` (bigfish).
pub(crate) const WATER_BACKGROUNDS: &[&str] = &[
    "water_backgrounds/water1.png",
    "water_backgrounds/water2.png",
    "water_backgrounds/water3.png",
    "water_backgrounds/water4.png",
    "water_backgrounds/underwater1.png",
    "water_backgrounds/underwater2.png",
    "water_backgrounds/underwater3.png",
];
/// The 49 images of `platform_backgrounds` before `images_load` appends the space backgrounds.
const PLATFORM_OWN_BACKGROUNDS: [&str; 49] = [
    "platform_backgrounds/alien_bg.png",
    "platform_backgrounds/another_world_bg.png",
    "platform_backgrounds/back_cave.png",
    "platform_backgrounds/caverns.png",
    "platform_backgrounds/cyberpunk_bg.png",
    "platform_backgrounds/parallax_forest.png",
    "platform_backgrounds/scifi_bg.png",
    "platform_backgrounds/scifi2_bg.png",
    "platform_backgrounds/living_tissue_bg.png",
    "platform_backgrounds/airadventurelevel1.png",
    "platform_backgrounds/airadventurelevel2.png",
    "platform_backgrounds/airadventurelevel3.png",
    "platform_backgrounds/airadventurelevel4.png",
    "platform_backgrounds/cave_background.png",
    "platform_backgrounds/blue_desert.png",
    "platform_backgrounds/blue_grass.png",
    "platform_backgrounds/blue_land.png",
    "platform_backgrounds/blue_shroom.png",
    "platform_backgrounds/colored_desert.png",
    "platform_backgrounds/colored_grass.png",
    "platform_backgrounds/colored_land.png",
    "platform_backgrounds/colored_shroom.png",
    "platform_backgrounds/landscape1.png",
    "platform_backgrounds/landscape2.png",
    "platform_backgrounds/landscape3.png",
    "platform_backgrounds/landscape4.png",
    "platform_backgrounds/battleback1.png",
    "platform_backgrounds/battleback2.png",
    "platform_backgrounds/battleback3.png",
    "platform_backgrounds/battleback4.png",
    "platform_backgrounds/battleback5.png",
    "platform_backgrounds/battleback6.png",
    "platform_backgrounds/battleback7.png",
    "platform_backgrounds/battleback8.png",
    "platform_backgrounds/battleback9.png",
    "platform_backgrounds/battleback10.png",
    "platform_backgrounds/sunrise.png",
    "platform_backgrounds_2/beach1.png",
    "platform_backgrounds_2/beach2.png",
    "platform_backgrounds_2/beach3.png",
    "platform_backgrounds_2/beach4.png",
    "platform_backgrounds_2/fantasy1.png",
    "platform_backgrounds_2/fantasy2.png",
    "platform_backgrounds_2/fantasy3.png",
    "platform_backgrounds_2/fantasy4.png",
    "platform_backgrounds_2/candy1.png",
    "platform_backgrounds_2/candy2.png",
    "platform_backgrounds_2/candy3.png",
    "platform_backgrounds_2/candy4.png",
];
/// `space_backgrounds` (bossfight, caveflyer, starpilot).
pub(crate) const SPACE_BACKGROUNDS: &[&str] = &SPACE_BACKGROUND_IMAGES;
const SPACE_BACKGROUND_IMAGES: [&str; 13] = [
    "space_backgrounds/deep_space_01.png",
    "space_backgrounds/spacegen_01.png",
    "space_backgrounds/milky_way_01.png",
    "space_backgrounds/ez_space_lite_01.png",
    "space_backgrounds/meyespace_v1_01.png",
    "space_backgrounds/eye_nebula_01.png",
    "space_backgrounds/deep_sky_01.png",
    "space_backgrounds/space_nebula_01.png",
    "space_backgrounds/Background-1.png",
    "space_backgrounds/Background-2.png",
    "space_backgrounds/Background-3.png",
    "space_backgrounds/Background-4.png",
    "space_backgrounds/parallax-space-backgound.png",
];
/// `platform_backgrounds` (miner, coinrun, …): 49 platform images followed by the 13 space
/// backgrounds (`images_load` appends them).
pub(crate) const PLATFORM_BACKGROUNDS: &[&str] =
    &concat_backgrounds::<49, 13, 62>(PLATFORM_OWN_BACKGROUNDS, SPACE_BACKGROUND_IMAGES);
/// `water_surface_backgrounds` (plunder): the first four water images.
pub(crate) const WATER_SURFACE_BACKGROUNDS: &[&str] = WATER_BACKGROUNDS.split_at(4).0;
/// `topdown_simple_backgrounds` (chaser): the first top-down image.
pub(crate) const TOPDOWN_SIMPLE_BACKGROUNDS: &[&str] = TOPDOWN_BACKGROUNDS.split_at(1).0;

/// `a` followed by `b` (`C = A + B`), in a constant.
const fn concat_backgrounds<const A: usize, const B: usize, const C: usize>(
    a: [&'static str; A],
    b: [&'static str; B],
) -> [&'static str; C] {
    assert!(A + B == C);
    let mut out = [""; C];
    let mut i = 0;
    while i < A {
        out[i] = a[i];
        i += 1;
    }
    while i < C {
        out[i] = b[i - A];
        i += 1;
    }
    out
}

/// A rectangular grid of object ids, row-major (`index = y * width + x`), y growing upwards.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Grid {
    w: i32,
    h: i32,
    data: Vec<i32>,
}

impl Grid {
    /// A `w × h` grid of zeros.
    pub fn new(w: i32, h: i32) -> Self {
        Self {
            w,
            h,
            data: vec![0; (w.max(0) * h.max(0)) as usize],
        }
    }

    /// Width in cells.
    pub fn width(&self) -> i32 {
        self.w
    }

    /// Height in cells.
    pub fn height(&self) -> i32 {
        self.h
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[i32] {
        &self.data
    }

    /// Whether `(x, y)` lies inside the grid.
    pub fn contains(&self, x: i32, y: i32) -> bool {
        0 <= y && y < self.h && 0 <= x && x < self.w
    }

    /// The id at `(x, y)`, `None` outside.
    pub fn get(&self, x: i32, y: i32) -> Option<i32> {
        self.contains(x, y)
            .then(|| self.data[(y * self.w + x) as usize])
    }

    pub(crate) fn at(&self, x: i32, y: i32) -> i32 {
        assert!(self.contains(x, y), "grid cell ({x}, {y}) outside the grid");
        self.data[(y * self.w + x) as usize]
    }

    pub(crate) fn set(&mut self, x: i32, y: i32, v: i32) {
        assert!(self.contains(x, y), "grid cell ({x}, {y}) outside the grid");
        self.data[(y * self.w + x) as usize] = v;
    }

    pub(crate) fn set_index(&mut self, i: i32, v: i32) {
        self.data[i as usize] = v;
    }
}

/// One moving or static object of a game, in world units (the agent is entity 0).
///
/// `(x, y)` is the centre, `(rx, ry)` the half extents; `image_type`/`image_theme` pick the
/// sprite, `is_reflected`, `rotation`, `alpha`, `render_z` and `use_abs_coords` say how to draw it.
#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    /// Centre, x (world units, growing to the right).
    pub x: f32,
    /// Centre, y (world units, growing upwards).
    pub y: f32,
    /// Velocity, x (world units per step).
    pub vx: f32,
    /// Velocity, y.
    pub vy: f32,
    /// Half width.
    pub rx: f32,
    /// Half height.
    pub ry: f32,
    /// Game-specific entity type (`PLAYER` = 0 for the agent).
    pub kind: i32,
    /// Sprite type (usually `kind`).
    pub image_type: i32,
    /// Sprite variant of the type.
    pub image_theme: i32,
    /// 1: drawn above other entities, 0: normal, -1: below grid objects.
    pub render_z: i32,
    /// Removed at the end of the step.
    pub will_erase: bool,
    /// Gets entity-entity collision callbacks.
    pub collides_with_entities: bool,
    /// Extra margin of its collision tests.
    pub collision_margin: f32,
    /// Sprite rotation in radians.
    pub rotation: f32,
    /// Rotation speed.
    pub vrot: f32,
    /// Sprite mirrored horizontally.
    pub is_reflected: bool,
    /// Game-specific timer (-1: unset).
    pub fire_time: i32,
    /// Game-specific timer (-1: unset).
    pub spawn_time: i32,
    /// Steps lived.
    pub life_time: i32,
    /// Erased once `life_time` exceeds it (if positive).
    pub expire_time: i32,
    /// Coordinates are fractions of the screen, not world units (HUD items).
    pub use_abs_coords: bool,
    /// Velocity factor per step.
    pub friction: f32,
    /// Moved by the engine's collision-aware stepping rather than `x += vx`.
    pub smart_step: bool,
    /// Ignored by spawn collision checks.
    pub avoids_collisions: bool,
    /// Erased once out of the world.
    pub auto_erase: bool,
    /// Opacity.
    pub alpha: f32,
    /// Game-specific hit points.
    pub health: f32,
    /// Game-specific heading.
    pub theta: f32,
    /// Radius factor per step.
    pub grow_rate: f32,
    /// Opacity factor per step.
    pub alpha_decay: f32,
    /// Climber: the x an enemy spawned at, the centre of its patrol.
    pub climber_spawn_x: f32,
}

impl Entity {
    /// An entity as the C++ `Entity(x, y, vx, vy, rx, ry, type)` constructor makes it.
    pub fn new(x: f32, y: f32, vx: f32, vy: f32, rx: f32, ry: f32, kind: i32) -> Self {
        let (grow_rate, expire_time, alpha_decay) = match kind {
            EXPLOSION => (1.4, 4, 1.0),
            TRAIL => (1.05, -1, 0.8),
            _ => (1.0, -1, 1.0),
        };
        Self {
            x,
            y,
            vx,
            vy,
            rx,
            ry,
            kind,
            image_type: kind,
            image_theme: 0,
            render_z: 0,
            will_erase: false,
            collides_with_entities: false,
            collision_margin: 0.0,
            rotation: 0.0,
            vrot: 0.0,
            is_reflected: false,
            fire_time: -1,
            spawn_time: -1,
            life_time: 0,
            expire_time,
            use_abs_coords: false,
            friction: 1.0,
            smart_step: false,
            avoids_collisions: false,
            auto_erase: true,
            alpha: 1.0,
            health: 1.0,
            theta: -100.0,
            grow_rate,
            alpha_decay,
            climber_spawn_x: 0.0,
        }
    }

    /// The per-step update every entity gets after movement (`Entity::step`).
    fn step(&mut self) {
        if !self.smart_step {
            self.x += self.vx;
            self.y += self.vy;
        }
        self.rotation += self.vrot;
        self.vx *= self.friction;
        self.vy *= self.friction;
        self.life_time += 1;
        if self.expire_time > 0 && self.life_time > self.expire_time {
            self.will_erase = true;
        }
        if self.kind == EXPLOSION && self.image_type < EXPLOSION5 {
            self.image_type += 1;
        }
        self.rx *= self.grow_rate;
        self.ry *= self.grow_rate;
        self.alpha *= self.alpha_decay;
    }

    /// Turns the sprite towards `(dx, dy)` unless both are zero. `entity.cpp` includes
    /// `<math.h>`, whose libstdc++ wrapper brings `std::atan2(float, float)` into the global
    /// namespace: procgen 0.10.7's `libenv.so` calls `atan2f` here, as `f32::atan2` does.
    pub(crate) fn face_direction(&mut self, dx: f32, dy: f32, rotation_offset: f32) {
        if dx != 0.0 || dy != 0.0 {
            self.rotation = -dy.atan2(dx) + rotation_offset;
        }
    }
}

/// `floor` of an `f32` without the libm call that x86-64's baseline instruction set needs (it has
/// no rounding instruction before SSE4.1): the value of `f32::floor` for every `x` (a negative
/// zero comes back as `+0.0`, which no caller can tell apart).
#[inline]
pub(crate) fn floor_f32(x: f32) -> f32 {
    // |x| ≥ 2^23 is integral already
    if x.is_nan() || x.abs() >= 8_388_608.0 {
        return x.floor();
    }
    let t = x as i32 as f32;
    if t > x { t - 1.0 } else { t }
}

/// `ceil` of an `f32`, as [`floor_f32`] for `floor`.
#[inline]
pub(crate) fn ceil_f32(x: f32) -> f32 {
    if x.is_nan() || x.abs() >= 8_388_608.0 {
        return x.ceil();
    }
    let t = x as i32 as f32;
    if t < x { t + 1.0 } else { t }
}

/// Gives the box the aspect ratio `ar` (width / height), keeping its width (`match_width`) or
/// its height.
fn set_aspect_ratio(e: &mut Entity, ar: f32, match_width: bool) {
    if match_width {
        e.ry = e.rx / ar;
    } else {
        e.rx = e.ry * ar;
    }
}

/// `has_collision`: the boxes overlap by more than `-margin`.
fn collides(a: &Entity, b: &Entity, margin: f32) -> bool {
    let tx = (a.rx + b.rx) + margin;
    let ty = (a.ry + b.ry) + margin;
    (a.x - b.x).abs() < tx && (a.y - b.y).abs() < ty
}

/// The C++ `sign(double)`.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x == 0.0 {
        0.0
    } else {
        -1.0
    }
}

/// Reward and episode flags of the current step (`StepData`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct StepData {
    pub reward: f32,
    pub done: bool,
    pub level_complete: bool,
}

/// The overridable parts of a game (the C++ virtual methods of `BasicAbstractGame`).
///
/// `game_reset` and `game_step` must call [`Engine::basic_game_reset`] /
/// [`Engine::basic_game_step`] first, as every C++ game calls its base class.
pub(crate) trait GameLogic {
    /// The background images the game chooses from (one `randn(len)` draw per level).
    fn backgrounds(&self) -> &'static [&'static str];
    /// The PNG assets of an entity or grid type, one per theme; empty: a generated asset.
    fn asset_for_type(&self, kind: i32) -> &'static [Asset];
    fn should_preserve_type_themes(&self, _kind: i32) -> bool {
        false
    }
    fn choose_world_dim(&mut self, _eng: &mut Engine) {}
    fn game_reset(&mut self, eng: &mut Engine);
    fn game_step(&mut self, eng: &mut Engine);
    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.basic_set_action_xy(move_action);
    }
    /// The agent's velocity update of a non-grid-step game (`update_agent_velocity`).
    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        eng.basic_update_agent_velocity(self.agent_acceleration_scale());
    }
    /// Whether grid id `target` blocks entity `src` (`is_blocked`). Takes `&mut self` because
    /// some games record state while testing (coinrun's `is_on_crate`).
    fn is_blocked(&mut self, eng: &Engine, _src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == WALL_OBJ || target == eng.out_of_bounds_object
    }
    /// Whether entity `target` blocks entity `src` (`is_blocked_ents`).
    fn is_blocked_ents(
        &mut self,
        eng: &Engine,
        src: usize,
        target: usize,
        is_horizontal: bool,
    ) -> bool {
        self.is_blocked(eng, src, eng.entities[target].kind, is_horizontal)
    }
    /// Called by `sub_step` right after the four corner `is_blocked` tests of the mover `src`,
    /// before anything reads its velocity: where a game's C++ `is_blocked` changes the mover
    /// (ninja's throwing stars stop at walls), `is_blocked` records it and this applies it.
    fn after_grid_block_test(&mut self, _eng: &mut Engine, _src: usize) {}
    fn will_reflect(&self, _src: i32, _target: i32) -> bool {
        false
    }
    fn handle_agent_collision(&mut self, _eng: &mut Engine, _idx: usize) {}
    fn handle_grid_collision(
        &mut self,
        _eng: &mut Engine,
        _idx: usize,
        _kind: i32,
        _x: i32,
        _y: i32,
    ) {
    }
    fn handle_collision(&mut self, _eng: &mut Engine, _src: usize, _target: usize) {}
    fn agent_acceleration_scale(&self) -> f32 {
        1.0
    }
    // ---- drawing (the C++ virtuals of `game_draw`; defaults are the base class's, in draw.rs) --

    /// `bg_tile_ratio`: negative tiles the background vertically (fruitbot); 0 stretches it.
    fn bg_tile_ratio(&self) -> f32 {
        0.0
    }
    /// `image_for_type`: the image drawn for an object type (negative: nothing).
    fn image_for_type(&self, _eng: &Engine, kind: i32) -> i32 {
        kind.abs()
    }
    /// `should_draw_entity`.
    fn should_draw_entity(&self, _eng: &Engine, _e: &Entity) -> bool {
        true
    }
    /// `theme_for_grid_obj`: the theme a grid cell of `kind` is drawn with.
    fn theme_for_grid_obj(&self, _eng: &Engine, _kind: i32) -> i32 {
        0
    }
    /// `get_tile_aspect_ratio`: 0 draws an entity's image once; see [`draw::tile_image`].
    fn tile_aspect_ratio(&self, _e: &Entity) -> f32 {
        0.0
    }
    /// `get_adjusted_image_rect`: where the image of `kind` goes inside its box.
    fn adjusted_image_rect(&self, _eng: &Engine, _kind: i32, rect: RectF) -> RectF {
        rect
    }
    /// `draw_grid_obj`: a type ≥ 100 (no PNG), other than `SPACE`; the base class would
    /// assert (it only fills monochrome squares), so games that draw such types override it.
    fn draw_grid_obj(&self, _eng: &Engine, _f: &mut Frame, _rect: RectF, _kind: i32, _theme: i32) {}
    /// What the background and grid art depend on besides the grid cells, the level and the
    /// view (hra's cache of that layer, see [`draw::LayerCache`]); `None`: they change in other
    /// ways (a scrolling background), never reuse them.
    fn static_layer_state(&self, _eng: &Engine) -> Option<u64> {
        Some(0)
    }
    /// `game_draw`.
    fn game_draw(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_game_draw(self, eng, f);
    }
    /// `draw_background`.
    fn draw_background(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_draw_background(self, eng, f);
    }
    /// `draw_foreground`.
    fn draw_foreground(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_draw_foreground(self, eng, f);
    }

    /// The world point at the view's centre and the visibility (world units across) when the
    /// view follows the agent (`choose_center`; some games also set `visibility` there).
    fn choose_center(&self, eng: &Engine) -> (f32, f32, f32) {
        let a = &eng.entities[AGENT];
        (a.x, a.y, eng.visibility)
    }
}

/// Explosion and trail sprites every game shares (`reserved_asset_for_type`).
fn reserved_asset_for_type(kind: i32) -> &'static [Asset] {
    const EXPLOSIONS: [[Asset; 1]; 5] = [
        [("misc_assets/explosion1.png", 60, 60)],
        [("misc_assets/explosion2.png", 57, 56)],
        [("misc_assets/explosion3.png", 64, 63)],
        [("misc_assets/explosion4.png", 46, 45)],
        [("misc_assets/explosion5.png", 53, 52)],
    ];
    const TRAILS: [Asset; 1] = [("misc_assets/iconCircle_white.png", 17, 17)];
    match kind {
        EXPLOSION..=EXPLOSION5 => &EXPLOSIONS[(kind - EXPLOSION) as usize],
        TRAIL => &TRAILS,
        _ => &[],
    }
}

/// All state of `Game` + `BasicAbstractGame` (what `get_state` serialises, minus rendering).
#[derive(Debug, Clone)]
pub(crate) struct Engine {
    pub distribution_mode: DistributionMode,
    pub use_sequential_levels: bool,
    pub restrict_themes: bool,
    pub center_agent: bool,
    pub grid_step: bool,

    pub seeder: LevelSeeder,
    pub rand_gen: RandGen,
    pub step_data: StepData,
    pub action: i32,
    pub timeout: i32,
    pub current_level_seed: i32,
    pub prev_level_seed: i32,
    pub episodes_remaining: i32,
    pub episode_done: bool,
    pub last_reward_timer: i32,
    pub last_reward: f32,
    pub default_action: i32,
    pub cur_time: i32,

    pub grid_size: i32,
    pub grid: Grid,
    pub entities: Vec<Entity>,
    pub background_index: i32,
    pub bg_pct_x: f32,
    pub last_move_action: i32,
    pub move_action: i32,
    pub special_action: i32,
    pub mixrate: f32,
    pub maxspeed: f32,
    pub action_vx: f32,
    pub action_vy: f32,
    pub action_vrot: f32,
    pub random_agent_start: bool,
    pub has_useful_vel_info: bool,
    pub step_rand_int: i32,
    pub main_width: i32,
    pub main_height: i32,
    pub out_of_bounds_object: i32,
    pub visibility: f32,
}

impl Engine {
    /// The state right after the C++ constructors (`Game()` then `BasicAbstractGame()`); the
    /// game's own constructor settings are applied by the caller.
    pub fn new(
        distribution_mode: DistributionMode,
        use_sequential_levels: bool,
        seeder: LevelSeeder,
    ) -> Self {
        Self {
            distribution_mode,
            use_sequential_levels,
            restrict_themes: false,
            center_agent: true,
            grid_step: false,
            seeder,
            rand_gen: RandGen::default(),
            step_data: StepData {
                reward: 0.0,
                done: true,
                level_complete: false,
            },
            action: 0,
            timeout: 1000,
            current_level_seed: 0,
            prev_level_seed: 0,
            episodes_remaining: 0,
            episode_done: false,
            last_reward_timer: 0,
            last_reward: -1.0,
            default_action: 4,
            cur_time: 0,
            grid_size: 0,
            grid: Grid::default(),
            entities: Vec::new(),
            background_index: 0,
            bg_pct_x: 0.0,
            last_move_action: 7,
            move_action: 0,
            special_action: 0,
            mixrate: 0.5,
            maxspeed: 0.5,
            action_vx: 0.0,
            action_vy: 0.0,
            action_vrot: 0.0,
            random_agent_start: true,
            has_useful_vel_info: true,
            step_rand_int: 0,
            main_width: 0,
            main_height: 0,
            out_of_bounds_object: INVALID_OBJ,
            visibility: 16.0,
        }
    }

    // ---- Game ---------------------------------------------------------------------------------

    /// `Game::reset`: picks the level seed (a fresh one whenever no episodes of the current level
    /// remain), reseeds `rand_gen` with it and builds the level.
    pub fn reset<L: GameLogic + ?Sized>(&mut self, logic: &mut L) {
        if self.episodes_remaining == 0 {
            if self.use_sequential_levels && self.step_data.level_complete {
                self.current_level_seed = self.current_level_seed.wrapping_add(997);
            } else {
                self.current_level_seed = self.seeder.next_seed();
            }
            self.episodes_remaining = 1;
        } else {
            self.step_data = StepData::default();
        }
        self.rand_gen.seed(self.current_level_seed);
        logic.game_reset(self);
        self.cur_time = 0;
        self.episodes_remaining -= 1;
        self.action = self.default_action;
    }

    /// `Game::reset` on `level_seed` instead of the seeder's next one, with the bookkeeping that
    /// Procgen carries from one episode to the next (last move, action state, reward timer) at a
    /// new game's values, so the episode depends on `level_seed` only.
    pub fn reset_to_level<L: GameLogic + ?Sized>(&mut self, logic: &mut L, level_seed: i32) {
        self.current_level_seed = level_seed;
        self.prev_level_seed = level_seed;
        // one episode left on this seed: `reset` plays it instead of drawing a new one
        self.episodes_remaining = 1;
        self.last_move_action = 7;
        self.move_action = 0;
        self.special_action = 0;
        self.action_vx = 0.0;
        self.action_vy = 0.0;
        self.action_vrot = 0.0;
        self.step_rand_int = 0;
        self.last_reward_timer = 0;
        self.last_reward = -1.0;
        self.episode_done = false;
        self.reset(logic);
    }

    /// `Game::step`: [`Engine::advance`], then the automatic reset at the end of an episode.
    pub fn step<L: GameLogic + ?Sized>(&mut self, logic: &mut L, action: i32) {
        self.advance(logic, action);
        if self.step_data.done {
            self.reset(logic);
        }
        if self.use_sequential_levels && self.step_data.level_complete {
            self.step_data.done = false;
        }
        self.episode_done = self.step_data.done;
    }

    /// The part of `Game::step` before its automatic reset: one game step, the reward timer and
    /// the time limit (`step_data.done` is set when either ends the episode). Returns whether
    /// the game itself ended it (death, level complete), as opposed to the time limit alone.
    pub fn advance<L: GameLogic + ?Sized>(&mut self, logic: &mut L, action: i32) -> bool {
        self.action = action;
        self.cur_time += 1;
        self.step_data = StepData::default();
        logic.game_step(self);
        let ended_by_game = self.step_data.done;
        self.step_data.done = ended_by_game || self.cur_time >= self.timeout;
        if self.step_data.reward != 0.0 {
            self.last_reward_timer = 10;
            self.last_reward = self.step_data.reward;
        }
        self.prev_level_seed = self.current_level_seed;
        ended_by_game
    }

    // ---- grid ---------------------------------------------------------------------------------

    pub fn get_obj(&self, x: i32, y: i32) -> i32 {
        self.grid.get(x, y).unwrap_or(self.out_of_bounds_object)
    }

    pub fn set_obj(&mut self, x: i32, y: i32, v: i32) {
        self.grid.set(x, y, v);
    }

    pub fn set_obj_index(&mut self, i: i32, v: i32) {
        self.grid.set_index(i, v);
    }

    /// The id at a row-major index (`get_obj(int idx)`): `out_of_bounds_object` outside
    /// `0..w*h`, so `idx ± 1` wraps across rows as in the C++.
    pub fn get_obj_index(&self, i: i32) -> i32 {
        if 0 <= i && i < self.grid.w * self.grid.h {
            self.grid.data[i as usize]
        } else {
            self.out_of_bounds_object
        }
    }

    /// The row-major index of a cell, `None` outside the grid (`to_grid_idx`).
    pub fn to_grid_idx(&self, x: i32, y: i32) -> Option<i32> {
        self.grid.contains(x, y).then(|| y * self.grid.w + x)
    }

    /// Ids of all cells holding `kind`, ascending (`get_cells_with_type`).
    pub fn cells_with_type(&self, kind: i32) -> Vec<i32> {
        (0..self.grid_size)
            .filter(|&i| self.grid.data[i as usize] == kind)
            .collect()
    }

    /// `fill_elem`: a `dx × dy` block of `v` from `(x, y)`.
    pub fn fill_elem(&mut self, x: i32, y: i32, dx: i32, dy: i32, v: i32) {
        for j in 0..dx {
            for k in 0..dy {
                self.grid.set(x + j, y + k, v);
            }
        }
    }

    pub(crate) fn get_obj_from_floats(&self, i: f32, j: f32) -> i32 {
        if i < 0.0 || j < 0.0 {
            return self.out_of_bounds_object;
        }
        self.get_obj(floor_f32(i) as i32, floor_f32(j) as i32)
    }

    // ---- entities -----------------------------------------------------------------------------

    pub fn agent(&mut self) -> &mut Entity {
        &mut self.entities[AGENT]
    }

    /// The platformers' walk cycle (`image_for_type` of coinrun, climber, jumper and ninja):
    /// `None` while the agent stands still on support (`|vx| < .01` in double, no horizontal
    /// action), else whether the first of its two walking sprites shows (steps 0–4 of every 10,
    /// and always in the air).
    pub(crate) fn agent_walk_frame(&self, has_support: bool) -> Option<bool> {
        let a = &self.entities[AGENT];
        if f64::from(a.vx.abs()) < 0.01 && self.action_vx == 0.0 && has_support {
            None
        } else {
            Some(self.cur_time / 5 % 2 == 0 || !has_support)
        }
    }

    /// The grid ids under the agent's feet: at its two bottom corners drawn 0.01 in from its
    /// sides, 0.01 below it (the support test of the platformers coinrun, climber, jumper and
    /// ninja; the C++ mixes the `float` position with `double` literals, so it is computed in
    /// `f64`).
    pub(crate) fn cells_below_agent(&self) -> (i32, i32) {
        let a = &self.entities[AGENT];
        let (x, y, rx, ry) = (
            f64::from(a.x),
            f64::from(a.y),
            f64::from(a.rx),
            f64::from(a.ry),
        );
        let below_y = (y - (ry + 0.01)) as f32;
        (
            self.get_obj_from_floats((x - (rx - 0.01)) as f32, below_y),
            self.get_obj_from_floats((x + (rx - 0.01)) as f32, below_y),
        )
    }

    /// Mirrors the agent's sprite by the horizontal action: reflected while moving left, not while
    /// moving right, unchanged without a horizontal move (`sprite_faces_left`: the sprite's own
    /// facing; maze's mouse faces left, the others right).
    pub(crate) fn face_agent_along_action(&mut self, sprite_faces_left: bool) {
        let avx = self.action_vx;
        let agent = &mut self.entities[AGENT];
        if avx > 0.0 {
            agent.is_reflected = sprite_faces_left;
        }
        if avx < 0.0 {
            agent.is_reflected = !sprite_faces_left;
        }
    }

    pub(crate) fn is_out_of_bounds(&self, e: &Entity) -> bool {
        e.x + e.rx < 0.0
            || e.y + e.ry < 0.0
            || e.x - e.rx > self.main_width as f32
            || e.y - e.ry > self.main_height as f32
    }

    pub(crate) fn has_collision(&self, a: usize, b: usize, margin: f32) -> bool {
        collides(&self.entities[a], &self.entities[b], margin)
    }

    fn has_agent_collision_of(&self, e: &Entity) -> bool {
        e.kind != PLAYER && collides(e, &self.entities[AGENT], e.collision_margin)
    }

    pub(crate) fn has_any_collision_of(&self, e: &Entity, margin: f32) -> bool {
        self.entities
            .iter()
            .rev()
            .any(|other| !other.avoids_collisions && collides(e, other, margin))
    }

    /// `rand_pos(r, min, max)`: a random centre for radius `r` inside `[min, max]` (the middle
    /// when it does not fit); `rand_pos(r, max)` of the C++ is `rand_pos(r, 0, max)`.
    pub(crate) fn rand_pos(&mut self, r: f32, min: f32, max: f32) -> f32 {
        assert!(min <= max, "rand_pos needs min <= max");
        if max - min <= 2.0 * r {
            return (max + min) / 2.0;
        }
        let range = max - min;
        (range - 2.0 * r) * self.rand_gen.rand01() + r + min
    }

    /// `reposition`: random positions inside the box until the entity overlaps neither the agent
    /// nor (with `check_collisions`) any other entity, at most 100 retries.
    fn reposition(&mut self, e: &mut Entity, x: f32, y: f32, w: f32, h: f32, check: bool) {
        let (rx, ry) = (e.rx, e.ry);
        e.x = self.rand_pos(rx, x, x + w);
        e.y = self.rand_pos(ry, y, y + h);
        let mut count = 0;
        while (self.has_agent_collision_of(e) || (check && self.has_any_collision_of(e, 0.0)))
            && count < 100
        {
            e.x = self.rand_pos(rx, x, x + w);
            e.y = self.rand_pos(ry, y, y + h);
            count += 1;
        }
    }

    /// `spawn_entity`: a new entity of radius `r` placed at random inside the box; returns its
    /// index.
    #[allow(clippy::too_many_arguments)]
    pub fn spawn_entity(
        &mut self,
        r: f32,
        kind: i32,
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        check: bool,
    ) -> usize {
        self.spawn_entity_rxy(r, r, kind, x, y, w, h, check)
    }

    /// `add_entity`: a new entity at a given place; returns its index.
    pub fn add_entity(&mut self, x: f32, y: f32, vx: f32, vy: f32, r: f32, kind: i32) -> usize {
        self.add_entity_rxy(x, y, vx, vy, r, r, kind)
    }

    /// `add_entity_rxy`: [`Engine::add_entity`] with separate half extents.
    #[allow(clippy::too_many_arguments)]
    pub fn add_entity_rxy(
        &mut self,
        x: f32,
        y: f32,
        vx: f32,
        vy: f32,
        rx: f32,
        ry: f32,
        kind: i32,
    ) -> usize {
        self.entities.push(Entity::new(x, y, vx, vy, rx, ry, kind));
        self.entities.len() - 1
    }

    /// `spawn_entity_rxy`: [`Engine::spawn_entity`] with separate half extents.
    #[allow(clippy::too_many_arguments)]
    pub fn spawn_entity_rxy(
        &mut self,
        rx: f32,
        ry: f32,
        kind: i32,
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        check: bool,
    ) -> usize {
        let mut e = Entity::new(0.0, 0.0, 0.0, 0.0, rx, ry, kind);
        self.reposition(&mut e, x, y, w, h, check);
        self.entities.push(e);
        self.entities.len() - 1
    }

    /// `spawn_entities`: `n` entities of radius `r` inside the box, each clear of the others.
    #[allow(clippy::too_many_arguments)]
    pub fn spawn_entities(&mut self, n: i32, r: f32, kind: i32, x: f32, y: f32, w: f32, h: f32) {
        for _ in 0..n {
            self.spawn_entity(r, kind, x, y, w, h, true);
        }
    }

    /// `spawn_entity_at_idx`: a new entity of radius `r` at the centre of grid cell `idx`.
    pub fn spawn_entity_at_idx(&mut self, idx: i32, r: f32, kind: i32) -> usize {
        // `(idx % w) + .5` is a double sum, exact in f32 for any grid index
        let x = (idx % self.main_width) as f32 + 0.5;
        let y = (idx / self.main_width) as f32 + 0.5;
        self.add_entity(x, y, 0.0, 0.0, r, kind)
    }

    /// `spawn_child`: a new entity of radius `r` at `src`'s centre, moving with it if `match_vel`.
    pub fn spawn_child(&mut self, src: usize, kind: i32, r: f32, match_vel: bool) -> usize {
        let s = &self.entities[src];
        let (vx, vy) = if match_vel { (s.vx, s.vy) } else { (0.0, 0.0) };
        let (x, y) = (s.x, s.y);
        self.add_entity(x, y, vx, vy, r, kind)
    }

    /// `agent_has_collision`: whether any entity touches the agent.
    pub fn agent_has_collision(&self) -> bool {
        self.entities.iter().any(|e| self.has_agent_collision_of(e))
    }

    /// `reposition_agent`: random agent positions in the world until it touches no entity, at
    /// most 100 tries.
    pub fn reposition_agent(&mut self) {
        let mut count = 0;
        loop {
            let (w, h) = (self.main_width as f32, self.main_height as f32);
            let (rx, ry) = (self.entities[AGENT].rx, self.entities[AGENT].ry);
            let x = self.rand_gen.rand01() * (w - 2.0 * rx) + rx;
            let y = self.rand_gen.rand01() * (h - 2.0 * ry) + ry;
            let a = self.agent();
            a.x = x;
            a.y = y;
            count += 1;
            if !(self.agent_has_collision() && count < 100) {
                break;
            }
        }
    }

    /// `erase_if_needed`: removes the entities marked for erasure and those out of the world
    /// that erase themselves there, last first.
    pub fn erase_if_needed(&mut self) {
        for i in (0..self.entities.len()).rev() {
            let e = &self.entities[i];
            if e.will_erase || (e.auto_erase && self.is_out_of_bounds(e)) {
                debug_assert!(i != AGENT, "the agent was erased");
                self.entities.remove(i);
            }
        }
    }

    // ---- assets -------------------------------------------------------------------------------

    pub(crate) fn assets_of<L: GameLogic + ?Sized>(logic: &L, kind: i32) -> &'static [Asset] {
        let names = logic.asset_for_type(kind);
        if names.is_empty() {
            reserved_asset_for_type(kind)
        } else {
            names
        }
    }

    pub(crate) fn mask_theme<L: GameLogic + ?Sized>(
        &self,
        logic: &L,
        theme: i32,
        kind: i32,
    ) -> i32 {
        if self.restrict_themes && !logic.should_preserve_type_themes(kind) {
            0
        } else {
            theme
        }
    }

    /// Width / height of the image `img_idx = type + theme * 100` (1 for generated assets).
    fn aspect_ratio<L: GameLogic + ?Sized>(&self, logic: &L, img_idx: i32) -> f32 {
        let kind = img_idx % MAX_ASSETS;
        let theme = self.mask_theme(logic, img_idx / MAX_ASSETS, kind);
        let names = Self::assets_of(logic, kind);
        if names.is_empty() {
            return 1.0;
        }
        let (path, w, h) = *names
            .get(theme as usize)
            .unwrap_or_else(|| panic!("type {kind} has no theme {theme}"));
        debug_assert!(!path.is_empty());
        (f64::from(w) / f64::from(h)) as f32
    }

    /// How many themes (PNG variants) a type has.
    fn num_themes<L: GameLogic + ?Sized>(logic: &L, kind: i32) -> i32 {
        Self::assets_of(logic, kind).len().max(1) as i32
    }

    /// `match_aspect_ratio`: fits `ry` to `rx` (or `rx` to `ry`) by the sprite's aspect ratio.
    pub fn match_aspect_ratio<L: GameLogic + ?Sized>(
        &mut self,
        logic: &L,
        idx: usize,
        match_width: bool,
    ) {
        let ar = self.sprite_aspect_ratio(logic, &self.entities[idx]);
        set_aspect_ratio(&mut self.entities[idx], ar, match_width);
    }

    /// [`Engine::match_aspect_ratio`] for an entity not (yet) in the list.
    pub fn match_aspect_ratio_of<L: GameLogic + ?Sized>(
        &self,
        logic: &L,
        e: &mut Entity,
        match_width: bool,
    ) {
        let ar = self.sprite_aspect_ratio(logic, e);
        set_aspect_ratio(e, ar, match_width);
    }

    /// `fit_aspect_ratio`: shrinks the shorter side so the box has the sprite's aspect ratio.
    pub fn fit_aspect_ratio<L: GameLogic + ?Sized>(&mut self, logic: &L, idx: usize) {
        let ar = self.sprite_aspect_ratio(logic, &self.entities[idx]);
        let e = &mut self.entities[idx];
        if ar > 1.0 {
            e.ry = e.rx / ar;
        } else {
            e.rx = e.ry * ar;
        }
    }

    /// The aspect ratio of the sprite `e` is drawn with (its type and theme).
    fn sprite_aspect_ratio<L: GameLogic + ?Sized>(&self, logic: &L, e: &Entity) -> f32 {
        self.aspect_ratio(logic, e.image_type + e.image_theme * MAX_ASSETS)
    }

    /// `choose_step_random_theme`: the theme `step_rand_int % num_themes` (no new draw).
    pub fn choose_step_random_theme<L: GameLogic + ?Sized>(&mut self, logic: &L, idx: usize) {
        let n = Self::num_themes(logic, self.entities[idx].image_type);
        self.entities[idx].image_theme = self.step_rand_int % n;
    }

    /// `choose_random_theme`: one `randn(num_themes)` draw.
    pub fn choose_random_theme<L: GameLogic + ?Sized>(&mut self, logic: &L, idx: usize) {
        let n = Self::num_themes(logic, self.entities[idx].image_type);
        self.entities[idx].image_theme = self.rand_gen.randn(n);
    }

    /// [`Engine::choose_random_theme`] for an entity not (yet) in the list.
    pub fn choose_random_theme_of<L: GameLogic + ?Sized>(&mut self, logic: &L, e: &mut Entity) {
        let n = Self::num_themes(logic, e.image_type);
        e.image_theme = self.rand_gen.randn(n);
    }

    // ---- BasicAbstractGame --------------------------------------------------------------------

    /// `BasicAbstractGame::game_reset`: world size, background draws, a fresh grid of spaces and
    /// the agent as the only entity.
    pub fn basic_game_reset<L: GameLogic + ?Sized>(&mut self, logic: &mut L) {
        logic.choose_world_dim(self);
        assert!(
            self.main_width > 0 && self.main_height > 0,
            "world without cells"
        );
        self.bg_pct_x = self.rand_gen.rand01();
        self.grid_size = self.main_width * self.main_height;
        self.grid = Grid::new(self.main_width, self.main_height);
        self.background_index = self.rand_gen.randn(logic.backgrounds().len() as i32);
        self.entities.clear();
        let a_r = 0.4f32;
        let (ax, ay) = if self.random_agent_start {
            let ax = self.rand_gen.rand01() * (self.main_width as f32 - 2.0 * a_r) + a_r;
            let ay = self.rand_gen.rand01() * (self.main_height as f32 - 2.0 * a_r) + a_r;
            (ax, ay)
        } else {
            (a_r, a_r)
        };
        let mut agent = Entity::new(ax, ay, 0.0, 0.0, a_r, a_r, PLAYER);
        agent.smart_step = true;
        agent.render_z = 1;
        self.entities.push(agent);
        self.erase_if_needed();
        self.grid.data.fill(SPACE);
    }

    pub fn basic_set_action_xy(&mut self, move_action: i32) {
        self.action_vx = (move_action / 3 - 1) as f32;
        self.action_vy = (move_action % 3 - 1) as f32;
        self.action_vrot = 0.0;
    }

    pub fn basic_update_agent_velocity(&mut self, v_scale: f32) {
        let (mixrate, maxspeed) = (self.mixrate, self.maxspeed);
        let (avx, avy) = (self.action_vx, self.action_vy);
        let a = self.agent();
        a.vx *= 1.0 - mixrate;
        a.vy *= 1.0 - mixrate;
        a.vx += mixrate * maxspeed * avx * v_scale;
        a.vy += mixrate * maxspeed * avy * v_scale;
        // decay_agent_velocity: `.9 * vx` is a double product
        a.vx = (0.9 * f64::from(a.vx)) as f32;
        a.vy = (0.9 * f64::from(a.vy)) as f32;
    }

    /// `BasicAbstractGame::game_step`: the per-step random int, action decoding, agent velocity,
    /// movement of every entity, collision callbacks and erasure.
    pub fn basic_game_step<L: GameLogic + ?Sized>(&mut self, logic: &mut L) {
        self.step_rand_int = self.rand_gen.randint(0, 1_000_000);
        self.move_action = self.action % 9;
        self.special_action = 0;
        if self.action >= 9 {
            self.special_action = self.action - 8;
            self.move_action = 4;
        }
        if self.move_action != 4 {
            self.last_move_action = self.move_action;
        }
        self.action_vrot = 0.0;
        self.action_vx = 0.0;
        self.action_vy = 0.0;
        logic.set_action_xy(self, self.move_action);

        if self.grid_step {
            let (vx, vy) = (self.action_vx, self.action_vy);
            let a = self.agent();
            a.vx = vx;
            a.vy = vy;
        } else {
            logic.update_agent_velocity(self);
            let avrot = self.action_vrot;
            let a = self.agent();
            a.vrot *= MIXRATEROT;
            a.vrot += MIXRATEROT * MAXVTHETA * avrot;
        }

        self.step_entities(logic);

        for i in (0..self.entities.len()).rev() {
            if self.has_agent_collision_of(&self.entities[i]) {
                logic.handle_agent_collision(self, i);
            }
            if self.entities[i].collides_with_entities {
                for j in (0..self.entities.len()).rev() {
                    if i == j {
                        continue;
                    }
                    let margin = self.entities[i].collision_margin;
                    if self.has_collision(i, j, margin)
                        && !self.entities[i].will_erase
                        && !self.entities[j].will_erase
                    {
                        logic.handle_collision(self, i, j);
                    }
                }
            }
            if self.entities[i].smart_step {
                self.check_grid_collisions(logic, i);
            }
        }

        self.erase_if_needed();
        self.step_data.done = self.step_data.done || self.is_out_of_bounds(&self.entities[AGENT]);
    }

    /// `step_entities`: moves every entity, last first (smart-stepping ones with collisions).
    pub fn step_entities<L: GameLogic + ?Sized>(&mut self, logic: &mut L) {
        for i in (0..self.entities.len()).rev() {
            if self.entities[i].smart_step {
                self.basic_step_object(logic, i);
            }
            self.entities[i].step();
        }
    }

    fn check_grid_collisions<L: GameLogic + ?Sized>(&mut self, logic: &mut L, idx: usize) {
        let e = &self.entities[idx];
        let min_x = (e.x - (e.rx + POS_EPS)) as i32;
        let max_x = (e.x + (e.rx + POS_EPS)) as i32;
        let min_y = (e.y - (e.ry + POS_EPS)) as i32;
        let max_y = (e.y + (e.ry + POS_EPS)) as i32;
        for x in min_x..=max_x {
            for y in min_y..=max_y {
                let kind = self.get_obj_from_floats(x as f32, y as f32);
                if kind != SPACE {
                    logic.handle_grid_collision(self, idx, kind, x, y);
                }
            }
        }
    }

    /// `basic_step_object`: moves a smart-stepping entity by its velocity in sub-steps, stopping
    /// at blocking cells and entities, and scales the velocity by the unblocked fraction.
    fn basic_step_object<L: GameLogic + ?Sized>(&mut self, logic: &mut L, idx: usize) {
        if self.entities[idx].will_erase {
            return;
        }
        let (vx, vy, kind) = {
            let e = &self.entities[idx];
            (e.vx, e.vy, e.kind)
        };
        let num_sub_steps = if self.grid_step {
            1
        } else {
            let speed = f64::from(vx * vx + vy * vy).sqrt();
            ((4.0 * speed) as i32).max(4)
        };
        let pct = (1.0 / f64::from(num_sub_steps)) as f32;
        let cmp = vx.abs() - vy.abs();
        let mut step_x_first = if cmp == 0.0 {
            self.step_rand_int % 2 == 0
        } else {
            cmp > 0.0
        };
        if kind == PLAYER {
            if self.action_vx != 0.0 {
                step_x_first = true;
            }
            if self.action_vy != 0.0 {
                step_x_first = false;
            }
        }

        let mut vx_pct = 0.0f32;
        let mut vy_pct = 0.0f32;
        for _ in 0..num_sub_steps {
            let (block_x, block_y) = if step_x_first {
                let bx = self.sub_step(logic, idx, self.entities[idx].vx * pct, 0.0, 0);
                let by = self.sub_step(logic, idx, 0.0, self.entities[idx].vy * pct, 0);
                (bx, by)
            } else {
                let by = self.sub_step(logic, idx, 0.0, self.entities[idx].vy * pct, 0);
                let bx = self.sub_step(logic, idx, self.entities[idx].vx * pct, 0.0, 0);
                (bx, by)
            };
            if !block_x {
                vx_pct += 1.0;
            }
            if !block_y {
                vy_pct += 1.0;
            }
            if block_x && block_y {
                break;
            }
        }
        vx_pct /= num_sub_steps as f32;
        vy_pct /= num_sub_steps as f32;
        let e = &mut self.entities[idx];
        e.vx *= vx_pct;
        e.vy *= vy_pct;
    }

    /// `sub_step`: one axis-aligned move with grid blocking/reflection, then entity blocking
    /// (pushing the mover back out) and reflection. Returns whether the move was blocked.
    fn sub_step<L: GameLogic + ?Sized>(
        &mut self,
        logic: &mut L,
        oi: usize,
        vx: f32,
        vy: f32,
        depth: i32,
    ) -> bool {
        if self.entities[oi].will_erase {
            return false;
        }
        let (ox, oy, orx, ory, okind) = {
            let o = &self.entities[oi];
            (o.x, o.y, o.rx, o.ry, o.kind)
        };
        let mut nx = ox + vx;
        let mut ny = oy + vy;
        let margin = 0.98f32;
        let is_horizontal = vx != 0.0;

        let mut block = false;
        let mut reflect = false;
        for i in 0..2 {
            for j in 0..2 {
                let sx = (2 * i - 1) as f32;
                let sy = (2 * j - 1) as f32;
                let t = self.get_obj_from_floats(nx + orx * margin * sx, ny + ory * margin * sy);
                block = block || logic.is_blocked(self, oi, t, is_horizontal);
                reflect = reflect || logic.will_reflect(okind, t);
            }
        }
        logic.after_grid_block_test(self, oi);

        if reflect {
            let o = &mut self.entities[oi];
            if is_horizontal {
                let delta = if vx < 0.0 {
                    ceil_f32(nx - orx) - (nx - orx)
                } else {
                    floor_f32(nx + orx) - (nx + orx)
                };
                o.vx = -o.vx;
                nx += 2.0 * delta;
            } else {
                let delta = if vy < 0.0 {
                    ceil_f32(ny - ory) - (ny - ory)
                } else {
                    floor_f32(ny + ory) - (ny + ory)
                };
                o.vy = -o.vy;
                ny += 2.0 * delta;
            }
        } else if block {
            if is_horizontal {
                nx = if self.grid_step {
                    ox
                } else if vx > 0.0 {
                    floor_f32(nx + orx) - orx
                } else {
                    ceil_f32(nx - orx) + orx
                };
            } else {
                ny = if self.grid_step {
                    oy
                } else if vy > 0.0 {
                    floor_f32(ny + ory) - ory
                } else {
                    ceil_f32(ny - ory) + ory
                };
            }
        }

        self.entities[oi].x = nx;
        self.entities[oi].y = ny;

        let mut block2 = false;
        for mi in (0..self.entities.len()).rev() {
            if mi == oi || self.entities[mi].will_erase {
                continue;
            }
            let mut curr_block = false;
            if self.has_collision(oi, mi, POS_EPS) {
                if logic.is_blocked_ents(self, oi, mi, is_horizontal) {
                    curr_block = true;
                } else if logic.will_reflect(okind, self.entities[mi].kind) {
                    let (mx, my, mrx, mry) = {
                        let m = &self.entities[mi];
                        (m.x, m.y, m.rx, m.ry)
                    };
                    let o = &mut self.entities[oi];
                    if is_horizontal {
                        let delx = mx - o.x;
                        let rsum = mrx + o.rx;
                        o.x += if vx > 0.0 {
                            -2.0 * (rsum - delx)
                        } else {
                            2.0 * (rsum + delx)
                        };
                        o.vx = -o.vx;
                    } else {
                        let dely = my - o.y;
                        let rsum = mry + o.ry;
                        o.y += if vy > 0.0 {
                            -2.0 * (rsum - dely)
                        } else {
                            2.0 * (rsum + dely)
                        };
                        o.vy = -o.vy;
                    }
                }
                if curr_block {
                    self.push_obj(logic, mi, oi, is_horizontal, depth);
                }
            }
            block2 = block2 || curr_block;
        }
        block || block2
    }

    /// `push_obj`: moves `target` out of `src` along one axis (recursing at most 5 deep) and
    /// zeroes its velocity on that axis.
    fn push_obj<L: GameLogic + ?Sized>(
        &mut self,
        logic: &mut L,
        src: usize,
        target: usize,
        is_horizontal: bool,
        depth: i32,
    ) -> bool {
        let (s, t) = (&self.entities[src], &self.entities[target]);
        let (mut t_vx, mut t_vy) = (0.0f32, 0.0f32);
        if is_horizontal {
            let rsum = s.rx + t.rx;
            let delx = t.x - s.x;
            t_vx =
                (f64::from(s.x) + sign(f64::from(delx)) * f64::from(rsum) - f64::from(t.x)) as f32;
        } else {
            let rsum = s.ry + t.ry;
            let dely = t.y - s.y;
            t_vy =
                (f64::from(s.y) + sign(f64::from(dely)) * f64::from(rsum) - f64::from(t.y)) as f32;
        }
        let mut block = false;
        if depth < 5 {
            block = self.sub_step(logic, target, t_vx, t_vy, depth + 1);
        }
        let t = &mut self.entities[target];
        if is_horizontal {
            t.vx = 0.0;
        } else {
            t.vy = 0.0;
        }
        block
    }
}

#[cfg(test)]
mod tests {
    use super::{ceil_f32, floor_f32};

    #[test]
    fn floor_and_ceil_without_libm_agree_with_the_std_ones() {
        let mut values = vec![
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.999_999_8,
            -2.999_999_8,
            1e-30,
            -1e-30,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            3e9,
            -3e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let mut x = 0x1234_5678u32;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            values.push((x as f32 / u32::MAX as f32 - 0.5) * 200.0);
        }
        for v in values {
            assert_eq!(floor_f32(v), v.floor(), "floor {v}");
            assert_eq!(ceil_f32(v), v.ceil(), "ceil {v}");
        }
        assert!(floor_f32(f32::NAN).is_nan() && ceil_f32(f32::NAN).is_nan());
    }
}
