//! A Crafter-like open-world survival game with the rules, numbers and score of Crafter 1.8.3
//! (Hafner 2021; spec: `docs/crafter.md` in the repository, cited by section below).
//!
//! ## Description
//! A 64 × 64 world of grass, water, sand, trees, mountains with caves, tunnels, coal, iron,
//! diamonds and lava, generated from OpenSimplex noise (§10). The player collects materials,
//! places a table, furnace, stone and saplings, crafts wood, stone and iron pickaxes and swords,
//! eats cows and plants, drinks water, sleeps, and fights zombies (on grass, more at night) and
//! skeletons (in tunnels). Food, drink and energy run down; health regenerates while they last (§6).
//!
//! ## Action space
//! `Discrete(17)`, Crafter's order (§2): 0 noop, 1–4 move left/right/up/down, 5 do, 6 sleep,
//! 7 place_stone, 8 place_table, 9 place_furnace, 10 place_plant, 11–13 make wood/stone/iron
//! pickaxe, 14–16 make wood/stone/iron sword. See [`rules::Action`].
//!
//! ## Observation
//! * [`ObsMode::Rgb`]: 64 × 64 × 3 `u8`, the 9 × 7 local view (7 px per cell, player at cell
//!   (4, 3)) above the 9 × 2 inventory rows, with daylight and sleep darkening (§12). Textures are
//!   our own, drawn in code (`textures.rs`).
//! * [`ObsMode::Symbolic`]: 9 × 9 × 3 `u8` ids of the local view and the inventory counts
//!   (`render.rs`, `observe_symbolic`). Scores under it are not comparable with published RGB ones.
//!
//! ## Rewards
//! `Crafter-v1`: +1 on each step in which at least one achievement is unlocked for the first time
//! in the episode, plus (health_t − health_{t−1}) / 10 (§11). `CrafterNoReward-v1`: always 0; the
//! would-be reward stays readable through [`Crafter::info_reward`].
//!
//! ## Termination and truncation
//! Terminated when health reaches 0 (§11; discount 0). Truncated at 10,000 steps (discount 1).
//!
//! ## Info
//! [`Crafter::achievements`] (22 counters, alphabetical), [`Crafter::inventory`] (16 counts),
//! [`Crafter::player_pos`], [`Crafter::semantic`] (the 64 × 64 id map), [`Crafter::info_reward`];
//! the achievement counters are also reachable through [`Env::as_achievements`].
//!
//! ## Score
//! Success rate s_i = % of episodes with achievement i unlocked; score
//! S = exp(mean_i ln(1 + s_i)) − 1 (§14), see [`crafter_score`].

mod dynamics;
mod noise;
mod render;
mod rng;
pub mod rules;
mod textures;
mod world;
mod worldgen;

use crate::{Achievements, Env, EnvError, EnvSpec, ObsMode, Step};

// The curated surface: the env, its world state, the rules as data (`rules`), and the pieces
// that tests and tools check on their own (noise, lighting, chunk geometry, render sizes).
pub use noise::OpenSimplex;
pub use render::{OBS_SIZE, RGB_LEN, SYMBOLIC_LEN, SYMBOLIC_SHAPE, light_reference};
pub use rng::Rng;
pub use rules::{ACHIEVEMENT_NAMES, Achievement, Action, ITEM_NAMES, Item, Material};
pub use world::{CHUNK_COUNT, Object, ObjectKind, PlayerState, World, chunk_of};

/// Registered id with rewards (§11).
pub const CRAFTER_ID: &str = "Crafter-v1";
/// Registered id without rewards.
pub const CRAFTER_NO_REWARD_ID: &str = "CrafterNoReward-v1";
/// Both registered ids.
pub const IDS: [&str; 2] = [CRAFTER_ID, CRAFTER_NO_REWARD_ID];

/// Settings of one Crafter environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrafterConfig {
    /// Return the reward of §11 (`Crafter-v1`) or 0 (`CrafterNoReward-v1`).
    pub reward: bool,
    /// Observation mode.
    pub obs: ObsMode,
    /// Step limit (10,000 in Crafter).
    pub max_steps: u32,
}

impl Default for CrafterConfig {
    fn default() -> Self {
        Self {
            reward: true,
            obs: ObsMode::Rgb,
            max_steps: rules::MAX_STEPS,
        }
    }
}

fn spec_of(id: &str, obs: ObsMode, max_steps: u32) -> EnvSpec {
    let obs_shape = match obs {
        ObsMode::Rgb => [render::OBS_SIZE, render::OBS_SIZE, 3],
        ObsMode::Symbolic => render::SYMBOLIC_SHAPE,
    };
    EnvSpec {
        id: id.to_string(),
        num_actions: Action::COUNT,
        obs_shape,
        max_episode_steps: max_steps,
    }
}

/// The spec of the registered env `id` (with the default step limit) observing in `obs`,
/// without generating a world.
pub fn spec(id: &str, obs: ObsMode) -> Option<EnvSpec> {
    IDS.contains(&id)
        .then(|| spec_of(id, obs, CrafterConfig::default().max_steps))
}

/// The Crafter environment: a [`World`] plus the episode's reward and termination bookkeeping.
#[derive(Debug, Clone)]
pub struct Crafter {
    spec: EnvSpec,
    config: CrafterConfig,
    world: World,
    unlocked: [bool; rules::ACHIEVEMENT_COUNT],
    last_health: i32,
    done: bool,
    seed: u64,
    info_reward: f64,
}

impl Crafter {
    /// An environment with `config`; call [`Env::reset`] before stepping.
    pub fn new(config: CrafterConfig) -> Self {
        let id = if config.reward {
            CRAFTER_ID
        } else {
            CRAFTER_NO_REWARD_ID
        };
        let mut env = Self {
            spec: spec_of(id, config.obs, config.max_steps),
            config,
            world: World::blank(0, Material::Grass),
            unlocked: [false; rules::ACHIEVEMENT_COUNT],
            last_health: 9,
            done: true,
            seed: 0,
            info_reward: 0.0,
        };
        env.reset(0);
        env
    }

    /// The environment registered under `id` (`Crafter-v1` or `CrafterNoReward-v1`).
    pub fn from_id(id: &str, obs: ObsMode) -> Result<Self, EnvError> {
        let reward = match id {
            CRAFTER_ID => true,
            CRAFTER_NO_REWARD_ID => false,
            _ => {
                return Err(EnvError::UnknownEnv {
                    id: id.to_string(),
                    known: IDS.join(", "),
                });
            }
        };
        Ok(Self::new(CrafterConfig {
            reward,
            obs,
            ..CrafterConfig::default()
        }))
    }

    /// Starts an episode on a caller-built world (scripted tests): the bookkeeping is reset and the
    /// world's step counter is taken as is.
    pub fn reset_with_world(&mut self, world: World) {
        self.world = world;
        self.unlocked = [false; rules::ACHIEVEMENT_COUNT];
        self.last_health = self.world.player.health();
        self.done = false;
        self.info_reward = 0.0;
    }

    /// The world (read-only).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, mutable (scripted tests and tools; the rules do not stop you breaking it).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The 22 achievement counters of this episode, alphabetical (§11 `info["achievements"]`).
    pub fn achievements(&self) -> &[u32; rules::ACHIEVEMENT_COUNT] {
        &self.world.player.achievements
    }

    /// Which achievements are unlocked (count ≥ 1).
    pub fn unlocked(&self) -> [bool; rules::ACHIEVEMENT_COUNT] {
        self.world.player.achievements.map(|c| c > 0)
    }

    /// The 16 inventory counts in display order (§11 `info["inventory"]`).
    pub fn inventory(&self) -> &[i32; rules::ITEM_COUNT] {
        &self.world.player.inventory
    }

    /// The player's cell (§11 `info["player_pos"]`).
    pub fn player_pos(&self) -> (i32, i32) {
        self.world.player_pos()
    }

    /// The full 64 × 64 semantic map (§11 `info["semantic"]`), row-major by y.
    pub fn semantic(&self) -> Vec<u8> {
        self.world.semantic()
    }

    /// The reward of §11 for the last step, also under `CrafterNoReward-v1` (`info["reward"]`).
    pub fn info_reward(&self) -> f64 {
        self.info_reward
    }

    /// Steps taken in this episode.
    pub fn step_count(&self) -> u32 {
        self.world.step
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Renders the whole world at 7 × `scale` pixels per cell: (width, height, RGB).
    pub fn render_world(&self, scale: usize) -> (usize, usize, Vec<u8>) {
        render::render_world(&self.world, scale)
    }
}

impl Env for Crafter {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Generates the world of `seed` (§10, §13): one random stream per episode seeded from `seed`.
    fn reset(&mut self, seed: u64) {
        let mut world = World::blank(seed, Material::Grass);
        worldgen::generate(&mut world);
        self.seed = seed;
        self.reset_with_world(world);
    }

    /// One step of §4. Panics if the episode has ended or `action >= 17`.
    fn step(&mut self, action: usize) -> Step {
        assert!(
            !self.done,
            "Crafter::step called after the episode ended; call reset first"
        );
        let action = Action::from_index(action).unwrap_or_else(|| {
            panic!(
                "Crafter action {action} out of range (0..{})",
                Action::COUNT
            )
        });
        self.world.step(action);
        // §11: health difference / 10, plus 1 if anything was unlocked for the first time.
        let health = self.world.player.health();
        let mut reward = f64::from(health - self.last_health) / 10.0;
        self.last_health = health;
        let mut new_unlock = false;
        for (u, &count) in self
            .unlocked
            .iter_mut()
            .zip(self.world.player.achievements.iter())
        {
            if count > 0 && !*u {
                *u = true;
                new_unlock = true;
            }
        }
        if new_unlock {
            reward += 1.0;
        }
        self.info_reward = reward;
        let terminated = health <= 0;
        let truncated = !terminated && self.world.step >= self.config.max_steps;
        self.done = terminated || truncated;
        Step {
            reward: if self.config.reward { reward } else { 0.0 },
            terminated,
            truncated,
        }
    }

    fn observe(&self, out: &mut [u8]) {
        match self.config.obs {
            ObsMode::Rgb => render::observe_rgb(&self.world, self.seed, out),
            ObsMode::Symbolic => render::observe_symbolic(&self.world, out),
        }
    }

    fn render_text(&self) -> Option<String> {
        Some(render::render_text(&self.world))
    }

    /// The 64 × 64 local view with the inventory (the RGB observation, whatever the obs mode).
    fn render_rgb(&self) -> Option<crate::RgbImage> {
        let mut pixels = vec![0; render::RGB_LEN];
        render::observe_rgb(&self.world, self.seed, &mut pixels);
        Some(crate::RgbImage {
            width: 64,
            height: 64,
            pixels,
        })
    }

    fn as_achievements(&self) -> Option<&dyn Achievements> {
        Some(self)
    }
}

impl Achievements for Crafter {
    fn achievement_names(&self) -> &'static [&'static str] {
        &ACHIEVEMENT_NAMES
    }

    fn achievement_counts(&self) -> &[u32] {
        &self.world.player.achievements
    }
}

/// The Crafter score (§14): `exp(mean_i ln(1 + s_i)) − 1` with success rates `s_i` in percent;
/// the result is in percent. An empty slice gives 0.
pub fn crafter_score(success_rates_percent: &[f64]) -> f64 {
    if success_rates_percent.is_empty() {
        return 0.0;
    }
    let mean = success_rates_percent
        .iter()
        .map(|s| (1.0 + s).ln())
        .sum::<f64>()
        / success_rates_percent.len() as f64;
    mean.exp() - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn score_formula_edges() {
        assert_eq!(crafter_score(&[0.0; 22]), 0.0);
        assert!((crafter_score(&[100.0; 22]) - 100.0).abs() < 1e-9);
        // One achievement at 100 %, the rest 0: exp(ln(101)/22) − 1.
        let mut s = [0.0; 22];
        s[0] = 100.0;
        assert!((crafter_score(&s) - (101f64.ln() / 22.0).exp() + 1.0).abs() < 1e-12);
    }
}
