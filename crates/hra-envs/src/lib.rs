//! Environments for hra, free of tensors (see `docs/ARCHITECTURE.md`).
//!
//! Every environment implements [`Env`]: `reset(seed)` builds a level from a seed, `step(action)`
//! returns a [`Step`] with `terminated` and `truncated` kept apart, and `observe` writes the current
//! observation (u8, HWC, shape [`EnvSpec::obs_shape`]) into a caller-owned buffer. Environments are
//! created by id through [`make`], which is the one registry every command and config goes through.

#![deny(missing_docs)]

pub mod bench;
pub mod crafter;
pub mod levels;
pub mod minigrid;
pub mod procgen;
pub mod profile;
pub mod vec_env;

pub use levels::{LevelSampler, LevelSplit, LevelStream, SplitMix64};
pub use vec_env::{
    EnvState, EpisodeStats, StepBuffers, StepOut, VecEnv, VecEnvConfig, VecEnvState,
};

use thiserror::Error;

/// How an environment renders its observation (`"symbolic"` or `"rgb"` in configs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObsMode {
    /// Compact symbolic observation (MiniGrid: the 7×7×3 `image` encoding).
    Symbolic,
    /// RGB pixels (MiniGrid: the 56×56×3 agent view at tile 8; Crafter and procgen: 64×64×3).
    Rgb,
}

impl ObsMode {
    /// `"symbolic"` or `"rgb"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Symbolic => "symbolic",
            Self::Rgb => "rgb",
        }
    }

    /// The other mode.
    pub fn other(self) -> Self {
        match self {
            Self::Symbolic => Self::Rgb,
            Self::Rgb => Self::Symbolic,
        }
    }

    /// Parses `"symbolic"` or `"rgb"`.
    pub fn parse(name: &str) -> Result<Self, EnvError> {
        match name {
            "symbolic" => Ok(Self::Symbolic),
            "rgb" => Ok(Self::Rgb),
            other => Err(EnvError::UnknownObsMode(other.to_string())),
        }
    }
}

/// The normalised score of an environment's returns, if its benchmark defines one: procgen's
/// `(R − R_min) / (R_max − R_min)` with the Procgen paper's constants ([`procgen::score_range`]).
/// `None` for MiniGrid and Crafter, whose returns are reported as they are.
pub fn score_range(id: &str) -> Option<procgen::ScoreRange> {
    procgen::parse_env_id(id).map(|(game, mode)| procgen::score_range(game, mode))
}

/// Static facts about an environment instance.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSpec {
    /// Registered id, e.g. `MiniGrid-MultiRoom-N4-S5-v1`.
    pub id: String,
    /// Number of discrete actions.
    pub num_actions: usize,
    /// Observation shape, height × width × channels (u8, row-major HWC).
    pub obs_shape: [usize; 3],
    /// Step limit after which an episode is truncated.
    pub max_episode_steps: u32,
}

impl EnvSpec {
    /// Number of bytes of one observation.
    pub fn obs_len(&self) -> usize {
        self.obs_shape.iter().product()
    }
}

/// What one call of [`Env::step`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Reward of this transition (f64 so MiniGrid's rewards compare bit-exactly with Python's).
    pub reward: f64,
    /// The episode ended inside the MDP (goal, death): do not bootstrap.
    pub terminated: bool,
    /// The episode was cut by the time limit: the next state still has value.
    pub truncated: bool,
}

impl Step {
    /// `terminated || truncated`.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A single environment.
pub trait Env: Send {
    /// Static facts: id, actions, observation shape, time limit.
    fn spec(&self) -> &EnvSpec;
    /// Builds the level of `seed` and starts a new episode.
    fn reset(&mut self, seed: u64);
    /// Applies `action` (`< num_actions`). Calling it after the episode ended is a documented panic.
    fn step(&mut self, action: usize) -> Step;
    /// Writes the current observation into `out` (`out.len() == spec().obs_len()`).
    fn observe(&self, out: &mut [u8]);
    /// Like [`Env::reset`], but reports a level generator that gave up instead of panicking.
    ///
    /// The default calls `reset` (for environments whose generation cannot fail). [`VecEnv`] calls
    /// this one.
    fn try_reset(&mut self, seed: u64) -> Result<(), EnvError> {
        self.reset(seed);
        Ok(())
    }
    /// A human-readable text rendering of the current state (MiniGrid: `pprint_grid`), if the
    /// environment has one. Used by `hra env show`; not for hot paths.
    fn render_text(&self) -> Option<String> {
        None
    }
    /// The environment's achievements, if it has any (Crafter does; MiniGrid does not).
    fn as_achievements(&self) -> Option<&dyn Achievements> {
        None
    }
    /// A picture of the current state for people (GIFs of `hra eval --gif`), if the
    /// environment has one: MiniGrid the whole grid with the agent's view shaded, Crafter the
    /// local view with the inventory. Not for hot paths.
    fn render_rgb(&self) -> Option<RgbImage> {
        None
    }
}

/// An RGB picture: `height` rows of `width` pixels, 3 bytes each, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width * height * 3` bytes.
    pub pixels: Vec<u8>,
}

impl RgbImage {
    /// The image as a PNG file's bytes (8-bit RGB).
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().expect("PNG header into memory");
        writer
            .write_image_data(&self.pixels)
            .expect("RGB pixels of the stated size");
        writer.finish().expect("PNG into memory");
        out
    }

    /// Pictures of equal height side by side, left to right (a strip of frames).
    pub fn strip(frames: &[RgbImage]) -> Self {
        let height = frames.first().map_or(0, |f| f.height);
        assert!(
            frames.iter().all(|f| f.height == height),
            "frames of one height"
        );
        let width = frames.iter().map(|f| f.width).sum();
        let mut pixels = Vec::with_capacity(width * height * 3);
        for y in 0..height {
            for f in frames {
                pixels.extend_from_slice(&f.pixels[y * f.width * 3..(y + 1) * f.width * 3]);
            }
        }
        Self {
            width,
            height,
            pixels,
        }
    }

    /// The image scaled up `factor` times by repeating pixels (crisp pixel art in GIFs).
    pub fn upscaled(&self, factor: usize) -> Self {
        let factor = factor.max(1);
        let (w, h) = (self.width * factor, self.height * factor);
        let mut pixels = Vec::with_capacity(w * h * 3);
        for row in self.pixels.chunks_exact(self.width * 3) {
            let mut wide = Vec::with_capacity(w * 3);
            for px in row.chunks_exact(3) {
                for _ in 0..factor {
                    wide.extend_from_slice(px);
                }
            }
            for _ in 0..factor {
                pixels.extend_from_slice(&wide);
            }
        }
        Self {
            width: w,
            height: h,
            pixels,
        }
    }
}

/// Per-achievement success rates of a set of episodes and their Crafter score (crafter.md §14),
/// for environments with [`Achievements`].
#[derive(Debug, Clone, PartialEq)]
pub struct AchievementRates {
    /// The achievement names, in bit order of [`EpisodeStats::unlocked`].
    pub names: &'static [&'static str],
    /// % of the episodes that unlocked each achievement, in name order.
    pub success_rates_percent: Vec<f64>,
    /// `exp(mean_i ln(1 + s_i)) − 1` of those rates, in percent ([`crafter::crafter_score`]).
    pub crafter_score_percent: f64,
}

impl AchievementRates {
    /// The rates over `episodes` (all 0 for no episodes).
    pub fn of<'a>(
        names: &'static [&'static str],
        episodes: impl IntoIterator<Item = &'a EpisodeStats>,
    ) -> Self {
        let mut tally = AchievementTally::new(names.len());
        for ep in episodes {
            tally.add(ep);
        }
        tally.rates(names)
    }

    /// The CSV columns of optional rates (`metrics.csv`, `eval.csv`), for
    /// `#[serde(serialize_with = "AchievementRates::serialize_columns")]`: a map of
    /// `crafter_score` and `success_<achievement>` (percent), empty for `None`, so environments
    /// without achievements get no columns.
    ///
    /// # Errors
    /// Whatever the serializer returns.
    pub fn serialize_columns<S: serde::Serializer>(
        rates: &Option<Self>,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let Some(rates) = rates else {
            return serializer.serialize_map(Some(0))?.end();
        };
        let mut map = serializer.serialize_map(Some(1 + rates.names.len()))?;
        map.serialize_entry("crafter_score", &rates.crafter_score_percent)?;
        for (name, rate) in rates.names.iter().zip(&rates.success_rates_percent) {
            map.serialize_entry(&format!("success_{name}"), rate)?;
        }
        map.end()
    }
}

/// Unlock counts of every achievement over a stream of episodes: what Crafter's own protocol
/// scores, the success rate of each achievement over **every training episode of the run**
/// (crafter.md §14), kept as counts so that a checkpoint carries it exactly.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct AchievementTally {
    /// Episodes counted.
    pub episodes: u64,
    /// Per achievement (bit order of [`EpisodeStats::unlocked`]): episodes that unlocked it.
    pub unlocked: Vec<u64>,
}

impl AchievementTally {
    /// No episodes yet, for `achievements` achievements.
    pub fn new(achievements: usize) -> Self {
        Self {
            episodes: 0,
            unlocked: vec![0; achievements],
        }
    }

    /// Counts one finished episode.
    pub fn add(&mut self, episode: &EpisodeStats) {
        self.episodes += 1;
        for (i, n) in self.unlocked.iter_mut().enumerate() {
            *n += (episode.unlocked >> i) & 1;
        }
    }

    /// The success rates and Crafter score of the episodes counted (all 0 before the first);
    /// `names` are the achievements' names in the tally's order.
    pub fn rates(&self, names: &'static [&'static str]) -> AchievementRates {
        let success_rates_percent: Vec<f64> = self
            .unlocked
            .iter()
            .map(|&n| 100.0 * n as f64 / self.episodes.max(1) as f64)
            .collect();
        AchievementRates {
            names,
            crafter_score_percent: crafter::crafter_score(&success_rates_percent),
            success_rates_percent,
        }
    }
}

/// An environment that counts achievements within an episode (Crafter, crafter.md §2, §14).
/// Reached through [`Env::as_achievements`], so environments without achievements carry nothing.
pub trait Achievements {
    /// The achievements' names, in a stable order (Crafter: the 22 of crafter.md §2,
    /// alphabetical).
    fn achievement_names(&self) -> &'static [&'static str];
    /// This episode's counter for each of [`Achievements::achievement_names`] (unlocked means
    /// ≥ 1).
    fn achievement_counts(&self) -> &[u32];
}

/// Errors of environment construction and level generation.
#[derive(Debug, Error, PartialEq)]
pub enum EnvError {
    /// No environment is registered under this id.
    #[error("unknown environment id `{id}`; registered ids: {known}")]
    UnknownEnv {
        /// The id asked for.
        id: String,
        /// Comma-separated list of registered ids.
        known: String,
    },
    /// A `procgen-…` id that names no registered procgen env (see
    /// [`procgen::unregistered_id_error`]).
    #[error("unknown environment id `{id}`: {reason}")]
    UnknownProcgenEnv {
        /// The id asked for.
        id: String,
        /// What is wrong with it and which ids to use instead.
        reason: String,
    },
    /// The observation mode name is not `symbolic` or `rgb`.
    #[error("unknown observation mode `{0}`; use \"symbolic\" or \"rgb\"")]
    UnknownObsMode(String),
    /// The environment does not offer this observation mode.
    #[error(
        "environment `{id}` has no {} observation: use \"{}\" (`env.obs` in configs, `--obs` on the command line)",
        .mode.name(),
        .mode.other().name()
    )]
    UnsupportedObsMode {
        /// Environment id.
        id: String,
        /// The mode asked for.
        mode: ObsMode,
    },
    /// A level generator gave up after its documented number of attempts.
    #[error("level generation for `{id}` failed with seed {seed}: {reason}")]
    Generation {
        /// Environment id.
        id: String,
        /// The seed that failed.
        seed: u64,
        /// What could not be placed.
        reason: String,
    },
    /// `env.art` is neither `"hra"` nor `"procgen"`.
    #[error("unknown env.art `{0}`: use \"procgen\" (procgen's own pictures) or \"hra\"")]
    UnknownArt(String),
    /// `env.art = "procgen"` for an env that is not a Procgen game.
    #[error(
        "env.art = \"procgen\" is only for procgen-* envs, not `{0}`: use \"hra\" or leave env.art out"
    )]
    ArtNotForEnv(String),
    /// Procgen's assets are missing or damaged (the [`procgen::assets::AssetError`] message,
    /// which names the fix).
    #[error("{0}")]
    Assets(String),
    /// A constructor argument is out of range (level ranges, vector sizes, buffer shapes).
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
}

/// All registered environment ids, in a stable order.
pub fn registered_ids() -> Vec<&'static str> {
    // Each env family appends its ids here.
    let mut ids = Vec::new();
    ids.extend_from_slice(minigrid::IDS);
    ids.extend_from_slice(&crafter::IDS);
    ids.extend_from_slice(procgen::env_ids());
    ids
}

/// The achievement names of the environment registered under `id` (bit order of
/// [`EpisodeStats::unlocked`]), without building it; `None` for environments without
/// achievements and for unknown ids.
pub fn achievement_names(id: &str) -> Option<&'static [&'static str]> {
    crafter::IDS
        .contains(&id)
        .then_some(&crafter::ACHIEVEMENT_NAMES[..])
}

/// The spec of the environment registered under `id` observing in `obs`, without building it
/// (config resolution reads shapes from here).
///
/// ```
/// use hra_envs::{ObsMode, spec};
///
/// let s = spec("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Rgb)?;
/// assert_eq!((s.obs_shape, s.num_actions), ([56, 56, 3], 7));
/// # Ok::<(), hra_envs::EnvError>(())
/// ```
///
/// # Errors
/// [`EnvError::UnknownEnv`] listing the registered ids; [`EnvError::UnsupportedObsMode`] for a
/// mode the environment does not have (procgen: symbolic).
pub fn spec(id: &str, obs: ObsMode) -> Result<EnvSpec, EnvError> {
    // Each env family adds its line here, as in [`make`].
    if let Some(spec) = procgen::env_spec(id, obs) {
        return spec;
    }
    minigrid::spec(id, obs)
        .or_else(|| crafter::spec(id, obs))
        .ok_or_else(|| unknown_env(id))
}

/// The error for an id no env family registers: what is wrong with a `procgen-…` id, else the
/// list of registered ids.
fn unknown_env(id: &str) -> EnvError {
    procgen::unregistered_id_error(id).unwrap_or_else(|| EnvError::UnknownEnv {
        id: id.to_string(),
        known: registered_ids().join(", "),
    })
}

/// How Procgen envs draw their observations (`env.art` in configs, `--art` on the command line).
///
/// `Procgen` draws procgen 0.10.7's own pictures from the user's imported assets (`hra env
/// assets procgen`); `Hra` is hra's own flat art, which needs no assets (the fast unit tests,
/// machines without the import, and every run made before the choice existed). Other env
/// families have one art only and take `Hra`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Art {
    /// hra's own pictures.
    #[default]
    Hra,
    /// Procgen's real pictures, drawn as the real package draws them.
    Procgen,
}

impl Art {
    /// `"hra"` or `"procgen"`.
    pub fn name(self) -> &'static str {
        match self {
            Art::Hra => "hra",
            Art::Procgen => "procgen",
        }
    }

    /// Whether this is hra's own art (the default, left out of run records).
    pub fn is_hra(&self) -> bool {
        *self == Art::Hra
    }

    /// Parses `"hra"` / `"procgen"`.
    pub fn parse(name: &str) -> Result<Self, EnvError> {
        match name {
            "hra" => Ok(Art::Hra),
            "procgen" => Ok(Art::Procgen),
            other => Err(EnvError::UnknownArt(other.to_string())),
        }
    }
}

/// [`make`] with the art Procgen envs draw; `Art::Procgen` loads the imported assets (once per
/// process) and is only for `procgen-…` ids.
///
/// # Errors
/// As [`make`]; [`EnvError::ArtNotForEnv`] for `Art::Procgen` with another family's id;
/// [`EnvError::Assets`] when the assets are not imported or the cache is damaged.
pub fn make_with(id: &str, obs: ObsMode, art: Art) -> Result<Box<dyn Env>, EnvError> {
    match art {
        Art::Hra => make(id, obs),
        Art::Procgen => Ok(Box::new(make_procgen(id, obs, art)?)),
    }
}

/// The Procgen env registered under `id` drawing `art`, as its concrete type (for callers that
/// read its game state, such as the Python package's `state()`); [`make_with`] boxes it.
///
/// # Errors
/// As [`make_with`]: an unknown id, [`EnvError::ArtNotForEnv`] for another family's id,
/// [`EnvError::Assets`] when `Art::Procgen`'s assets are not imported.
pub fn make_procgen(id: &str, obs: ObsMode, art: Art) -> Result<procgen::ProcgenEnv, EnvError> {
    if procgen::parse_env_id(id).is_none() {
        return Err(if id.starts_with("procgen-") {
            unknown_env(id)
        } else {
            EnvError::ArtNotForEnv(id.to_string())
        });
    }
    let env = procgen::ProcgenEnv::from_id(id, obs)?;
    Ok(match art {
        Art::Hra => env,
        Art::Procgen => env.with_procgen_art(
            procgen::assets::ProcgenAssets::shared()
                .map_err(|e| EnvError::Assets(e.to_string()))?,
        ),
    })
}

/// Creates the environment registered under `id`, observing in `obs` mode.
///
/// ```
/// use hra_envs::{Env, ObsMode, make};
///
/// let mut env = make("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Symbolic)?;
/// env.reset(7); // the level Python's `env.reset(seed=7)` builds
/// let mut obs = vec![0u8; env.spec().obs_len()]; // the 7×7×3 egocentric view
/// env.observe(&mut obs);
/// let step = env.step(2); // forward
/// assert!(step.reward >= 0.0 && !step.truncated);
/// assert!(make("MiniGrid-Nope-v0", ObsMode::Symbolic).is_err());
/// # Ok::<(), hra_envs::EnvError>(())
/// ```
pub fn make(id: &str, obs: ObsMode) -> Result<Box<dyn Env>, EnvError> {
    // Each env family adds its match arm here.
    if minigrid::IDS.contains(&id) {
        return Ok(Box::new(minigrid::MiniGrid::new(id, obs)?));
    }
    if crafter::IDS.contains(&id) {
        return Ok(Box::new(crafter::Crafter::from_id(id, obs)?));
    }
    if procgen::parse_env_id(id).is_some() {
        return Ok(Box::new(procgen::ProcgenEnv::from_id(id, obs)?));
    }
    Err(unknown_env(id))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(unlocked: u64) -> EpisodeStats {
        EpisodeStats {
            env_index: 0,
            level: 0,
            episode_return: 0.0,
            length: 1,
            terminated: true,
            truncated: false,
            unlocked,
        }
    }

    #[test]
    fn achievement_rates_count_each_bit_per_episode() {
        let names: &'static [&'static str] = &["a", "b", "c"];
        let eps = [
            episode(0b001),
            episode(0b011),
            episode(0b000),
            episode(0b001),
        ];
        let r = AchievementRates::of(names, &eps);
        assert_eq!(r.success_rates_percent, vec![75.0, 25.0, 0.0]);
        let want = ((76f64.ln() + 26f64.ln() + 1f64.ln()) / 3.0).exp() - 1.0;
        assert!((r.crafter_score_percent - want).abs() < 1e-12);
        let none = AchievementRates::of(names, &[]);
        assert_eq!(none.success_rates_percent, vec![0.0; 3]);
        assert_eq!(none.crafter_score_percent, 0.0);
    }

    #[test]
    fn a_tally_counts_episodes_added_one_by_one_and_round_trips() {
        let names: &'static [&'static str] = &["a", "b", "c"];
        let eps = [episode(0b101), episode(0b100), episode(0b000)];
        let mut tally = AchievementTally::new(names.len());
        for ep in &eps[..2] {
            tally.add(ep);
        }
        let text = serde_json::to_string(&tally).expect("serialises");
        let mut back: AchievementTally = serde_json::from_str(&text).expect("reads back");
        back.add(&eps[2]);
        assert_eq!((back.episodes, back.unlocked.clone()), (3, vec![1, 0, 2]));
        assert_eq!(back.rates(names), AchievementRates::of(names, &eps));
    }

    #[test]
    fn upscaling_repeats_pixels() {
        let img = RgbImage {
            width: 2,
            height: 1,
            pixels: vec![1, 2, 3, 4, 5, 6],
        };
        let up = img.upscaled(2);
        assert_eq!((up.width, up.height), (4, 2));
        let row = [1, 2, 3, 1, 2, 3, 4, 5, 6, 4, 5, 6];
        assert_eq!(up.pixels, [row, row].concat());
    }

    #[test]
    fn every_env_renders_a_picture_of_its_size() {
        for id in registered_ids() {
            let env = make(id, ObsMode::Rgb).expect("registered");
            let img = env.render_rgb().expect("every registered env renders");
            assert_eq!(
                achievement_names(id),
                env.as_achievements().map(|a| a.achievement_names()),
                "{id}"
            );
            assert_eq!(img.pixels.len(), img.width * img.height * 3, "{id}");
            assert!(img.width >= 56 && img.height >= 56, "{id}");
        }
    }
}
