//! A pure-Rust, step-exact port of OpenAI Procgen 0.10.7's game engine and some of its games.
//!
//! License notice: this module ports the logic of [openai/procgen](https://github.com/openai/procgen)
//! (MIT License, Copyright (c) 2019 OpenAI); the full license text is in `LICENSE-procgen` next
//! to this file. The code is a reimplementation in Rust, not a copy of the C++.
//!
//! What is ported: the engine (`Game` + `BasicAbstractGame`: level seeding, time limits, the
//! per-step random int, grid and entity movement with collisions, and every random draw a level
//! makes for rendering choices such as the background, its offset, sprite themes and aspect
//! ratios), `std::mt19937` with procgen's `RandGen`, the maze and cave (`roomgen.cpp`)
//! generators, libstdc++'s `std::sort` where a game's order depends on it, and the games of
//! [`GameId::ALL`] in the `easy` and `hard` distribution modes. The state after every step matches traces recorded from the real package
//! in both modes (`tests/data/procgen/`, checked by [`replay_trace`]). [`render`] draws the
//! 64 × 64 RGB observation with procgen's geometry and our own art (no PNGs), and
//! [`ProcgenEnv`] plays a game as an hra `Env` (ids `procgen-<game>-v0` / `-hard-v0`).
//!
//! Procgen's options that this port fixes to the gym3 defaults: `use_backgrounds = true`,
//! `restrict_themes = false`, `use_monochrome_assets = false`, `use_generated_assets = false`,
//! `paint_vel_info = false` (none of them changes the game logic except through asset choice).
//!
//! Points where the port had to read the C++ closely:
//! - `float` state stays `f32`; mixed `float`/`double` expressions (`.9 * vx`, `sign(d) * r`,
//!   `pow(rand01(), 1.4)`, `(x + .5) * scale`) are computed in `f64` and rounded where the C++
//!   assigns to a `float`. `sqrt`/`floor`/`ceil` results only feed integer casts or exact sums,
//!   so their `float`/`double` overload does not matter. A `float` draw compared with a `double`
//!   literal (`rand01() < .8` in jumper) is compared in `double`.
//! - Trigonometry on `float`s follows the overload procgen 0.10.7's `libenv.so` really calls:
//!   caveflyer's `cos`/`sin` of its `float` heading are the C `double` functions (it calls
//!   `sincos`), `Entity::face_direction`'s `atan2` the `float` one (`atan2f`, through
//!   `<math.h>`); both replay bit for bit against full-precision states of the real package,
//!   while the other overloads drift by an ulp from the first step. StarPilot's velocities from
//!   `cos`/`sin`/`sqrt` of `float`s also take the C library's `double` functions, as its traces
//!   show (with the `float` overloads some positions differ in the 5th decimal).
//! - `std::sort` is not stable, and StarPilot sorts its spawners by a key that ties: the port
//!   reproduces libstdc++'s introsort (`cpp_sort`), so tied enemies enter in the real order (a
//!   stable sort diverges from the traces).
//! - Asset sizes (aspect ratios, theme counts) are compiled in from procgen 0.10.7's PNGs; no
//!   image is loaded. Generated assets (`use_generated_assets`) are not supported.
//! - The agent is entity 0 (the C++ pushes it first after every `entities.clear()`); the C++
//!   could in principle erase it from the list and keep using it, which cannot happen in the
//!   ported games and is not reproduced.
//! - The maze generator's stale Kruskal sets are dropped instead of kept (nothing reads them).
//! - Miner's `diamonds_remaining` is not reset by a new level (the exit test of an episode's
//!   first step sees the previous episode's count, as in the C++); the automatic resets of
//!   [`ProcgenGame::act`] keep that, while a reset to a chosen level ([`ProcgenEnv`]'s
//!   `reset(seed)`) starts every game's own state from a new game's. Grid lookups by linear index
//!   (`get_obj(idx)`, miner and chaser) wrap across rows and are out of bounds only outside
//!   `0..w*h`.
//! - Chaser: an enemy with no open way would make the C++ divide by zero; the port keeps its
//!   heading instead (the no-dead-end mazes never get there).
//! - CoinRun's crate test (`is_blocked_ents`) looks at the agent whoever the mover is, and
//!   Leaper's `rand_sign() * randrange(..)` draws the sign first, both as the traces confirm.
//! - Climber draws an enemy's height and velocity inside one `add_entity(..)` argument list; the
//!   released build evaluates the arguments right to left (velocity first), as the traces confirm.
//! - Ninja's `is_blocked` stops a throwing star that meets a wall (a side effect on the mover);
//!   the port applies it right after the blocking test, before the star's velocity is read again.
//! - BossFight's unqualified `sin`/`cos` of a `float` angle call the `double` overloads (the
//!   traces tell the two apart in their last rounded digit).
//!
//! ```
//! use hra_envs::procgen::{DistributionMode, GameId, ProcgenGame, ProcgenOptions};
//! let opts = ProcgenOptions {
//!     distribution_mode: DistributionMode::Easy,
//!     num_levels: 1,
//!     ..ProcgenOptions::new(GameId::Maze)
//! };
//! let mut game = ProcgenGame::new(opts).unwrap();
//! let (reward, first) = game.act(7); // RIGHT
//! assert!(reward == 0.0 && !first);
//! assert_eq!(game.cur_time(), 1);
//! ```

mod art;
pub mod assets;
mod bigfish;
mod bossfight;
mod caveflyer;
mod chaser;
mod climber;
mod coinrun;
mod cpp_sort;
mod dodgeball;
mod draw;
mod engine;
mod env;
mod fruitbot;
mod heist;
mod jumper;
mod leaper;
mod maze;
mod mazegen;
mod miner;
mod ninja;
pub mod painter;
mod plunder;
pub mod render;
pub mod rng;
mod roomgen;
mod score;
pub mod seeding;
mod starpilot;
pub mod trace;

use thiserror::Error;

pub use engine::{
    AGENT_OBJ, DOOR_OBJ, EXIT_OBJ, EXPLOSION, EXPLOSION5, Entity, Grid, INVALID_OBJ, KEY_OBJ,
    PLAYER, SPACE, TRAIL, WALL_OBJ,
};
pub use env::{
    ModeError, ProcgenEnv, env_id, env_ids, env_spec, id_in_mode, level_seed_of, parse_env_id,
    unregistered_id_error,
};
pub use score::{ScoreRange, score_range};
pub use trace::{Mismatch, ReplayReport, Trace, read_trace_file, replay_trace, replay_trace_as};

use engine::{Engine, GameLogic};
use seeding::LevelSeeder;

/// Object ids of the ported games (grid ids and entity types are per game).
pub mod ids {
    /// Maze.
    pub mod maze {
        pub use super::super::maze::GOAL;
    }
    /// Heist.
    pub mod heist {
        pub use super::super::heist::{EXIT, KEY, KEY_ON_RING, LOCKED_DOOR};
    }
    /// BigFish.
    pub mod bigfish {
        pub use super::super::bigfish::FISH;
    }
    /// CaveFlyer.
    pub mod caveflyer {
        pub use super::super::caveflyer::{
            CAVEWALL, ENEMY, EXHAUST, GOAL, MARKER, OBSTACLE, PLAYER_BULLET, TARGET,
        };
    }
    /// Chaser.
    pub mod chaser {
        pub use super::super::chaser::{
            ENEMY, ENEMY_EGG, ENEMY_WEAK, ENEMY2, ENEMY3, LARGE_ORB, MARKER, MAZE_WALL, ORB,
        };
    }
    /// CoinRun.
    pub mod coinrun {
        pub use super::super::coinrun::{
            CRATE, ENEMY, ENEMY_BARRIER, ENEMY1, ENEMY2, GOAL, LAVA_MID, LAVA_TOP, PLAYER_JUMP,
            PLAYER_RIGHT1, PLAYER_RIGHT2, SAW, SAW2, WALL_MID, WALL_TOP,
        };
    }
    /// Jumper.
    pub mod jumper {
        pub use super::super::jumper::{
            CAVEWALL, CAVEWALL_TOP, GOAL, PLAYER_JUMP, PLAYER_LEFT1, PLAYER_LEFT2, PLAYER_RIGHT1,
            PLAYER_RIGHT2, SPIKE,
        };
    }
    /// Leaper.
    pub mod leaper {
        pub use super::super::leaper::{CAR, FINISH_LINE, LOG, ROAD, WATER};
    }
    /// StarPilot.
    pub mod starpilot {
        pub use super::super::starpilot::{
            BULLET_PLAYER, BULLET2, BULLET3, CLOUD, FAST_FLYER, FINISH_LINE, FLYER, METEOR, TURRET,
        };
    }
    /// Miner.
    pub mod miner {
        pub use super::super::miner::{
            BOULDER, DIAMOND, DIRT, ENEMY, EXIT, MOVING_BOULDER, MOVING_DIAMOND, OOB_WALL,
        };
    }
    /// Climber.
    pub mod climber {
        pub use super::super::climber::{
            COIN, ENEMY, ENEMY_BARRIER, ENEMY1, ENEMY2, PLAYER_JUMP, PLAYER_RIGHT1, PLAYER_RIGHT2,
            WALL_MID, WALL_TOP,
        };
    }
    /// Ninja.
    pub mod ninja {
        pub use super::super::ninja::{
            BOMB, FIRE, GOAL, PLAYER_JUMP, PLAYER_RIGHT1, PLAYER_RIGHT2, THROWING_STAR, WALL_MID,
        };
    }
    /// FruitBot.
    pub mod fruitbot {
        pub use super::super::fruitbot::{
            BAD_OBJ, BARRIER, GOOD_OBJ, LOCK, LOCKED_DOOR, OUT_OF_BOUNDS_WALL, PLAYER_BULLET,
            PRESENT,
        };
    }
    /// Plunder.
    pub mod plunder {
        pub use super::super::plunder::{
            PANEL, PLAYER_BULLET, SHIP, TARGET_BACKGROUND, TARGET_LEGEND,
        };
    }
    /// Dodgeball.
    pub mod dodgeball {
        pub use super::super::dodgeball::{
            DOOR, DOOR_OPEN, DUST_CLOUD, ENEMY, ENEMY_BALL, LAVA_WALL, OOB_WALL, PLAYER_BALL,
        };
    }
    /// BossFight.
    pub mod bossfight {
        pub use super::super::bossfight::{
            BARRIER, BOSS, ENEMY_BULLET, LASER_TRAIL, PLAYER_BULLET, REFLECTED_BULLET, SHIELDS,
        };
    }
}

/// Number of actions of every procgen game.
pub const NUM_ACTIONS: usize = 15;

/// The 15 actions in procgen's order (`get_combos`): moves 0–8 are `(dx, dy)` =
/// `(a / 3 - 1, a % 3 - 1)`, 9–14 the special keys (`special_action` 1–6: bossfight, caveflyer,
/// dodgeball, fruitbot and plunder fire with 9, starpilot with 9 or 10 (backwards), ninja throws in
/// the direction its special key names).
pub const ACTION_NAMES: [&str; NUM_ACTIONS] = [
    "LEFT+DOWN",
    "LEFT",
    "LEFT+UP",
    "DOWN",
    "NOOP",
    "UP",
    "RIGHT+DOWN",
    "RIGHT",
    "RIGHT+UP",
    "D",
    "A",
    "W",
    "S",
    "Q",
    "E",
];

/// The games' names in alphabetical order, comma-separated (for error messages).
fn game_names() -> String {
    let mut names: Vec<&str> = GameId::ALL.iter().map(|g| g.name()).collect();
    names.sort_unstable();
    names.join(", ")
}

/// Errors of the procgen port.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProcgenError {
    /// The name is no procgen game.
    #[error("unknown procgen game `{0}`: use {games}", games = game_names())]
    UnknownGame(String),
    /// The name is no procgen distribution mode.
    #[error("unknown distribution_mode `{0}`: use easy or hard")]
    UnknownDistributionMode(String),
    /// A procgen distribution mode this port does not support for the game.
    #[error("distribution_mode `{mode}` is not supported for {game}: use easy or hard")]
    UnsupportedDistributionMode {
        /// The game.
        game: String,
        /// The mode asked for.
        mode: String,
    },
    /// Level seeds would overflow the C++ `int`.
    #[error("start_level + num_levels = {0} exceeds 2147483647: lower start_level or num_levels")]
    LevelRangeTooLarge(u64),
    /// An action outside `0..15`.
    #[error("action {0} out of range: procgen actions are 0..=14")]
    InvalidAction(usize),
    /// The trace is of another game than the one asked for.
    #[error("trace is of game `{found}`, expected `{expected}`: pass a {expected} trace")]
    TraceGameMismatch {
        /// The game asked for.
        expected: String,
        /// The trace's game.
        found: String,
    },
    /// The trace JSON does not follow the schema.
    #[error("malformed procgen trace: {0}")]
    MalformedTrace(String),
}

/// Procgen's 16 games, all ported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GameId {
    /// `maze`: grid-step maze to a piece of cheese (reward 10, timeout 500).
    Maze,
    /// `heist`: keys, locks and a gem (reward 10, timeout 1000).
    Heist,
    /// `bigfish`: eat smaller fish (reward 1 each, 10 at 30 eaten, timeout 6000).
    #[serde(rename = "bigfish")]
    BigFish,
    /// `miner`: dig for diamonds under falling boulders, then exit (reward 1 per diamond, 10 at
    /// the exit, timeout 1000).
    Miner,
    /// `chaser`: eat the orbs of a maze while enemies chase the agent (0.04 per orb, 10 when
    /// all are eaten, timeout 1000).
    Chaser,
    /// `coinrun`: a platformer, run right past lava, saws and enemies to the coin (reward 10,
    /// timeout 1000).
    #[serde(rename = "coinrun")]
    CoinRun,
    /// `leaper`: cross the road's cars and the water's logs to the finish line (reward 10,
    /// timeout 500).
    Leaper,
    /// `jumper`: double-jump through a cave to the carrot past spikes (reward 10, timeout 1000).
    Jumper,
    /// `caveflyer`: fly a rotating ship through a cave to the goal, shooting targets (reward 10
    /// at the goal, 3 per target destroyed, timeout 1000).
    #[serde(rename = "caveflyer")]
    CaveFlyer,
    /// `starpilot`: a side-scrolling shooter (reward 1 per enemy destroyed, 10 at the finish
    /// line of step 500, timeout 1000).
    #[serde(rename = "starpilot")]
    StarPilot,
    /// `climber`: climb a tower of platforms collecting coins past patrolling enemies (reward 1
    /// per coin, 10 more when all are collected, timeout 1000).
    Climber,
    /// `ninja`: a platformer with charged jumps and throwing stars; reach the mushroom past bombs
    /// and fire (reward 10, timeout 1000).
    Ninja,
    /// `fruitbot`: steer up through gaps in walls, collecting fruit and avoiding food (1 per
    /// fruit, -4 per food, 10 at the presents at the top, timeout 1000).
    #[serde(rename = "fruitbot")]
    FruitBot,
    /// `plunder`: fire cannonballs at the ships of the legend's colour before the ammunition
    /// runs out (1 per target ship, 10 at 20 hit, timeout 4000).
    Plunder,
    /// `dodgeball`: hit every enemy with a ball while dodging theirs and the lava walls, then
    /// leave by the door (reward 2 per enemy, 10 at the door, timeout 1000).
    Dodgeball,
    /// `bossfight`: shoot the boss ship through its rounds while dodging its bullets (reward 1
    /// per round won, 10 more for the last, timeout 4000).
    #[serde(rename = "bossfight")]
    BossFight,
}

impl GameId {
    /// All 16 games, in the order of their env ids ([`env_ids`]).
    pub const ALL: [GameId; 16] = [
        GameId::Maze,
        GameId::Heist,
        GameId::BigFish,
        GameId::Miner,
        GameId::Chaser,
        GameId::CoinRun,
        GameId::Leaper,
        GameId::Jumper,
        GameId::CaveFlyer,
        GameId::StarPilot,
        GameId::Climber,
        GameId::Ninja,
        GameId::FruitBot,
        GameId::Plunder,
        GameId::Dodgeball,
        GameId::BossFight,
    ];

    /// Parses procgen's `env_name` (`"maze"`, `"heist"`, `"bigfish"`, `"miner"`, `"chaser"`,
    /// `"coinrun"`, `"leaper"`, `"jumper"`, `"caveflyer"`, `"starpilot"`, `"climber"`, `"ninja"`, `"fruitbot"`, `"plunder"`, `"dodgeball"`, `"bossfight"`).
    pub fn parse(name: &str) -> Result<Self, ProcgenError> {
        match name {
            "maze" => Ok(Self::Maze),
            "heist" => Ok(Self::Heist),
            "bigfish" => Ok(Self::BigFish),
            "miner" => Ok(Self::Miner),
            "chaser" => Ok(Self::Chaser),
            "coinrun" => Ok(Self::CoinRun),
            "leaper" => Ok(Self::Leaper),
            "jumper" => Ok(Self::Jumper),
            "caveflyer" => Ok(Self::CaveFlyer),
            "starpilot" => Ok(Self::StarPilot),
            "climber" => Ok(Self::Climber),
            "ninja" => Ok(Self::Ninja),
            "fruitbot" => Ok(Self::FruitBot),
            "plunder" => Ok(Self::Plunder),
            "dodgeball" => Ok(Self::Dodgeball),
            "bossfight" => Ok(Self::BossFight),
            other => Err(ProcgenError::UnknownGame(other.to_string())),
        }
    }

    /// Procgen's name of the game.
    pub fn name(self) -> &'static str {
        match self {
            Self::Maze => "maze",
            Self::Heist => "heist",
            Self::BigFish => "bigfish",
            Self::Miner => "miner",
            Self::Chaser => "chaser",
            Self::CoinRun => "coinrun",
            Self::Leaper => "leaper",
            Self::Jumper => "jumper",
            Self::CaveFlyer => "caveflyer",
            Self::StarPilot => "starpilot",
            Self::Climber => "climber",
            Self::Ninja => "ninja",
            Self::FruitBot => "fruitbot",
            Self::Plunder => "plunder",
            Self::Dodgeball => "dodgeball",
            Self::BossFight => "bossfight",
        }
    }
}

impl std::fmt::Display for GameId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Procgen's `distribution_mode` (the ported ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DistributionMode {
    /// `easy` (0).
    Easy,
    /// `hard` (1), procgen's default.
    Hard,
}

impl DistributionMode {
    /// Parses a mode name for `game`; `extreme`, `memory` and `exploration` are real procgen
    /// modes this port does not have.
    pub fn parse_for(game: GameId, name: &str) -> Result<Self, ProcgenError> {
        match name {
            "easy" => Ok(Self::Easy),
            "hard" => Ok(Self::Hard),
            "extreme" | "memory" | "exploration" => {
                Err(ProcgenError::UnsupportedDistributionMode {
                    game: game.name().to_string(),
                    mode: name.to_string(),
                })
            }
            other => Err(ProcgenError::UnknownDistributionMode(other.to_string())),
        }
    }

    /// `"easy"` or `"hard"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Easy => "easy",
            Self::Hard => "hard",
        }
    }
}

/// Options of one procgen game, as given to `ProcgenGym3Env`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ProcgenOptions {
    /// Which game.
    pub game: GameId,
    /// Level distribution.
    pub distribution_mode: DistributionMode,
    /// How many distinct levels (`0`: unlimited, seeds drawn from `0..2^31-1`).
    pub num_levels: u32,
    /// First level seed (with `num_levels > 0`).
    pub start_level: u32,
    /// Seed of the level-seed generator (`rand_seed` of the Python env).
    pub rand_seed: u32,
    /// Procgen's `use_sequential_levels`: after a completed level go on with `seed + 997`
    /// without ending the episode.
    pub use_sequential_levels: bool,
    /// Index of this game inside a `VecGame` (`num=N` env): game `k` seeds its level-seed
    /// generator with the `(k+1)`-th output of the `rand_seed` generator.
    pub env_index: u32,
}

impl ProcgenOptions {
    /// The Python defaults for `game`: hard mode, unlimited levels from 0, `rand_seed` 0, env 0.
    pub fn new(game: GameId) -> Self {
        Self {
            game,
            distribution_mode: DistributionMode::Hard,
            num_levels: 0,
            start_level: 0,
            rand_seed: 0,
            use_sequential_levels: false,
            env_index: 0,
        }
    }

    /// Checks that the level range fits the C++ `int` seeds.
    pub fn validate(&self) -> Result<(), ProcgenError> {
        let top = u64::from(self.start_level) + u64::from(self.num_levels);
        if top > i32::MAX as u64 {
            return Err(ProcgenError::LevelRangeTooLarge(top));
        }
        Ok(())
    }
}

/// The games' rules, one variant per [`GameId`] variant of the same name. The table below is the
/// one place that lists them: it defines `Logic` and the four ways the game reaches its rules
/// (a new game's, a new game's again after play, and the shared and mutable `dyn GameLogic`).
macro_rules! games {
    ($($variant:ident => $rules:path,)+) => {
        #[derive(Debug, Clone)]
        enum Logic {
            $($variant($rules),)+
        }

        impl Logic {
            /// The rules of a new `game` (the C++ constructor), with the game's settings applied
            /// to `eng`.
            fn new(game: GameId, eng: &mut Engine) -> Self {
                match game {
                    $(GameId::$variant => {
                        <$rules>::configure(eng);
                        Logic::$variant(Default::default())
                    })+
                }
            }

            /// The same game's rules as a new game has them.
            fn fresh(&self) -> Self {
                match self {
                    $(Logic::$variant(_) => Logic::$variant(Default::default()),)+
                }
            }

            fn as_dyn(&self) -> &dyn GameLogic {
                match self {
                    $(Logic::$variant(g) => g,)+
                }
            }

            fn as_dyn_mut(&mut self) -> &mut dyn GameLogic {
                match self {
                    $(Logic::$variant(g) => g,)+
                }
            }
        }
    };
}

games! {
    Maze => maze::Maze,
    Heist => heist::Heist,
    BigFish => bigfish::BigFish,
    Miner => miner::Miner,
    Chaser => chaser::Chaser,
    CoinRun => coinrun::CoinRun,
    Leaper => leaper::Leaper,
    Jumper => jumper::Jumper,
    CaveFlyer => caveflyer::CaveFlyer,
    StarPilot => starpilot::StarPilot,
    Climber => climber::Climber,
    Ninja => ninja::Ninja,
    FruitBot => fruitbot::FruitBot,
    Plunder => plunder::Plunder,
    Dodgeball => dodgeball::Dodgeball,
    BossFight => bossfight::BossFight,
}

/// One procgen game, stepped like a `ProcgenGym3Env(num=1)`: constructing it performs the
/// initial reset, and an episode end resets automatically inside [`ProcgenGame::act`].
#[derive(Debug, Clone)]
pub struct ProcgenGame {
    options: ProcgenOptions,
    engine: Engine,
    logic: Logic,
}

impl ProcgenGame {
    /// Builds the game and its first level.
    pub fn new(options: ProcgenOptions) -> Result<Self, ProcgenError> {
        options.validate()?;
        let seeder = LevelSeeder::new(
            options.rand_seed,
            options.num_levels,
            options.start_level,
            options.env_index,
        );
        let mut engine = Engine::new(
            options.distribution_mode,
            options.use_sequential_levels,
            seeder,
        );
        let logic = Logic::new(options.game, &mut engine);
        let mut game = Self {
            options,
            engine,
            logic,
        };
        let (eng, logic) = game.parts();
        eng.reset(logic);
        Ok(game)
    }

    /// Builds level `level_seed` as a new game would (`Game::reset` on that seed): the game's own
    /// state that the C++ carries from one episode into the next (miner's `diamonds_remaining`,
    /// read by the first step's exit test) starts from a new game's, like the engine's
    /// bookkeeping in [`Engine::reset_to_level`], so a used game and a fresh one build the same
    /// episode. (Automatic resets inside [`ProcgenGame::act`] keep the carry-over, as procgen does.)
    pub(crate) fn reset_to_level(&mut self, level_seed: i32) {
        self.logic = self.logic.fresh();
        let (eng, logic) = self.parts();
        eng.reset_to_level(logic, level_seed);
    }

    /// The game's rules, read-only (for drawing).
    fn logic(&self) -> &dyn GameLogic {
        self.logic.as_dyn()
    }

    fn parts(&mut self) -> (&mut Engine, &mut dyn GameLogic) {
        (&mut self.engine, self.logic.as_dyn_mut())
    }

    /// One step with `action` (`0..15`, see [`ACTION_NAMES`]); returns `(reward, first)` where
    /// `first` says the episode ended and the state is already the next episode's.
    ///
    /// # Panics
    /// If `action >= 15` (use [`ProcgenGame::try_act`] to get an error instead).
    pub fn act(&mut self, action: usize) -> (f32, bool) {
        match self.try_act(action) {
            Ok(out) => out,
            Err(e) => panic!("{e}"),
        }
    }

    /// Like [`ProcgenGame::act`], with an error for an out-of-range action.
    pub fn try_act(&mut self, action: usize) -> Result<(f32, bool), ProcgenError> {
        if action >= NUM_ACTIONS {
            return Err(ProcgenError::InvalidAction(action));
        }
        let (eng, logic) = self.parts();
        eng.step(logic, action as i32);
        Ok((eng.step_data.reward, eng.step_data.done))
    }

    /// The options the game was built with.
    pub fn options(&self) -> &ProcgenOptions {
        &self.options
    }

    /// The game.
    pub fn game(&self) -> GameId {
        self.options.game
    }

    /// The level grid (object ids; `main_width × main_height` world cells).
    pub fn grid(&self) -> &Grid {
        &self.engine.grid
    }

    /// All entities in the game's order; entity 0 is the agent.
    pub fn entities(&self) -> &[Entity] {
        &self.engine.entities
    }

    /// The agent.
    pub fn agent(&self) -> &Entity {
        &self.engine.entities[engine::AGENT]
    }

    /// Steps taken in the current episode.
    pub fn cur_time(&self) -> i32 {
        self.engine.cur_time
    }

    /// The step limit of an episode.
    pub fn timeout(&self) -> i32 {
        self.engine.timeout
    }

    /// Seed of the level being played.
    pub fn level_seed(&self) -> i32 {
        self.engine.current_level_seed
    }

    /// Seed of the level the last step was played in (differs from [`ProcgenGame::level_seed`]
    /// right after an automatic reset).
    pub fn prev_level_seed(&self) -> i32 {
        self.engine.prev_level_seed
    }

    /// Whether the last step completed its level (`prev_level_complete` of procgen's info).
    pub fn level_complete(&self) -> bool {
        self.engine.step_data.level_complete
    }

    /// The per-step `rand_gen.randint(0, 1000000)` of the last step (0 before the first).
    pub fn step_rand_int(&self) -> i32 {
        self.engine.step_rand_int
    }

    /// Which of the game's background images the level shows.
    pub fn background_index(&self) -> i32 {
        self.engine.background_index
    }

    /// Horizontal offset of the background image, a fraction in `[0, 1]`.
    pub fn bg_pct_x(&self) -> f32 {
        self.engine.bg_pct_x
    }

    /// Whether the view follows the agent (procgen's `center_agent`: true unless the game's
    /// `game_reset` clears it; the platformers such as coinrun, climber and ninja keep it).
    pub fn center_agent(&self) -> bool {
        self.engine.center_agent
    }

    /// Side of the visible square in world units when the view is centred on the agent.
    pub fn visibility(&self) -> f32 {
        self.engine.visibility
    }

    /// Heist: which keys the agent holds (`KEY_ON_RING` entity `k` is drawn once it holds key
    /// `k`); `None` for other games.
    pub fn heist_keys(&self) -> Option<&[bool]> {
        match &self.logic {
            Logic::Heist(h) => Some(&h.has_keys),
            _ => None,
        }
    }

    /// BossFight: whether the boss's shield is up (the `SHIELDS` entity is drawn only then);
    /// `None` for other games.
    pub fn bossfight_shields_up(&self) -> Option<bool> {
        match &self.logic {
            Logic::BossFight(b) => Some(b.shields_are_up()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A game that has been played resets to a chosen level exactly like a new game: its own
    /// state (miner's diamond count, which the C++ carries into the next episode), entities, grid
    /// and the steps after the reset.
    #[test]
    fn reset_to_a_level_forgets_what_the_game_carried_over() {
        for game in GameId::ALL {
            for mode in [DistributionMode::Easy, DistributionMode::Hard] {
                let opts = ProcgenOptions {
                    distribution_mode: mode,
                    ..ProcgenOptions::new(game)
                };
                let mut used = ProcgenGame::new(opts.clone()).unwrap();
                let mut lcg = 0x2545_f491_4f6c_dd1du64;
                let mut next_action = move || {
                    lcg = lcg.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    ((lcg >> 33) % NUM_ACTIONS as u64) as usize
                };
                for _ in 0..1500 {
                    used.act(next_action());
                }
                let mut fresh = ProcgenGame::new(opts).unwrap();
                used.reset_to_level(42);
                fresh.reset_to_level(42);
                assert_eq!(
                    format!("{:?}", used.logic),
                    format!("{:?}", fresh.logic),
                    "{game} {mode:?}: the game's own state after reset"
                );
                for t in 0..200 {
                    assert_eq!(
                        used.entities(),
                        fresh.entities(),
                        "{game} {mode:?} step {t}"
                    );
                    assert_eq!(used.grid(), fresh.grid(), "{game} {mode:?} step {t}");
                    let a = next_action();
                    let (step_used, step_fresh) = (used.act(a), fresh.act(a));
                    assert_eq!(step_used, step_fresh, "{game} {mode:?} step {t}");
                    if step_used.1 {
                        // the next episode's level comes from each game's own level seeder
                        break;
                    }
                }
            }
        }
    }
}
