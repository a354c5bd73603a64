//! Episode profiles for `hra env stats`: run a policy for N episodes of any registered
//! environment and summarise returns and lengths, and, for environments with achievements
//! ([`Env::as_achievements`]), success rates and the Crafter score (crafter.md §14).

use hra_stats::sample_stats::percentile;
use rayon::prelude::*;

use crate::crafter::{Rng, crafter_score};
use crate::{Env, EnvError, ObsMode, make};

/// What one episode produced.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeReport {
    /// The level seed it ran on.
    pub seed: u64,
    /// Steps until termination or truncation.
    pub length: u32,
    /// Sum of rewards.
    pub ret: f64,
    /// Whether it ended by termination (death) rather than truncation.
    pub terminated: bool,
    /// Achievement counters at the end (empty without achievements).
    pub achievements: Vec<u32>,
}

/// Episode-length summary; percentiles interpolate linearly between order statistics (numpy's
/// default).
#[derive(Debug, Clone, PartialEq)]
pub struct LengthStats {
    /// Mean length.
    pub mean: f64,
    /// Median (= p50).
    pub median: f64,
    /// Percentiles 20, 30, …, 90, in that order.
    pub deciles: [f64; 8],
    /// Fraction of episodes shorter than 100 steps.
    pub frac_below_100: f64,
}

/// A profile over many episodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Environment id.
    pub env_id: String,
    /// Number of episodes.
    pub episodes: usize,
    /// Achievement names (empty without achievements).
    pub achievement_names: Vec<&'static str>,
    /// % of episodes that unlocked each achievement (count ≥ 1), in name order.
    pub success_rates_percent: Vec<f64>,
    /// The Crafter score in percent (§14), if the env has achievements.
    pub crafter_score_percent: Option<f64>,
    /// Mean episode return.
    pub mean_return: f64,
    /// Episode lengths.
    pub length: LengthStats,
    /// Fraction of episodes that ended by termination.
    pub frac_terminated: f64,
}

/// Mixes a base seed and an index into an independent 64-bit seed (SplitMix64 finaliser).
pub fn derive_seed(base: u64, index: u64, stream: u64) -> u64 {
    let mut z = base ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = z.wrapping_add(index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Runs one episode of uniformly random actions. The random policy reads no observation, so
/// none is rendered.
pub fn random_episode(env: &mut dyn Env, level_seed: u64, action_seed: u64) -> EpisodeReport {
    let mut rng = Rng::new(action_seed);
    env.reset(level_seed);
    let n = env.spec().num_actions as u32;
    let (mut length, mut ret) = (0u32, 0.0);
    loop {
        let step = env.step(rng.below(n) as usize);
        length += 1;
        ret += step.reward;
        if step.done() {
            return EpisodeReport {
                seed: level_seed,
                length,
                ret,
                terminated: step.terminated,
                achievements: env
                    .as_achievements()
                    .map_or_else(Vec::new, |a| a.achievement_counts().to_vec()),
            };
        }
    }
}

/// Runs `episodes` random-policy episodes of `env_id` in parallel; episode i uses level seed
/// `derive_seed(seed, i, 0)` and action seed `derive_seed(seed, i, 1)`, so the result does not
/// depend on the number of threads.
pub fn random_profile(env_id: &str, episodes: usize, seed: u64) -> Result<Profile, EnvError> {
    // The random policy reads no observation: any mode the env supports will do.
    let (probe, obs) = match make(env_id, ObsMode::Symbolic) {
        Ok(env) => (env, ObsMode::Symbolic),
        Err(_) => (make(env_id, ObsMode::Rgb)?, ObsMode::Rgb),
    };
    let names = probe
        .as_achievements()
        .map_or(&[][..], |a| a.achievement_names())
        .to_vec();
    let reports: Vec<EpisodeReport> = (0..episodes)
        .into_par_iter()
        .map_init(
            || make(env_id, obs).expect("the id was made once already"),
            |env, i| {
                random_episode(
                    env.as_mut(),
                    derive_seed(seed, i as u64, 0),
                    derive_seed(seed, i as u64, 1),
                )
            },
        )
        .collect();
    Ok(summarize(env_id, &names, &reports))
}

/// Summarises episode reports (crafter.md §14 for rates and score).
pub fn summarize(env_id: &str, names: &[&'static str], reports: &[EpisodeReport]) -> Profile {
    let n = reports.len().max(1) as f64;
    let success_rates_percent: Vec<f64> = (0..names.len())
        .map(|i| {
            100.0
                * reports
                    .iter()
                    .filter(|r| r.achievements.get(i).is_some_and(|&c| c > 0))
                    .count() as f64
                / n
        })
        .collect();
    let crafter_score_percent = (!names.is_empty()).then(|| crafter_score(&success_rates_percent));
    let mut lengths: Vec<f64> = reports.iter().map(|r| f64::from(r.length)).collect();
    lengths.sort_by(f64::total_cmp);
    let mean = lengths.iter().sum::<f64>() / n;
    let deciles = std::array::from_fn(|k| percentile(&lengths, 20.0 + 10.0 * k as f64));
    Profile {
        env_id: env_id.to_string(),
        episodes: reports.len(),
        achievement_names: names.to_vec(),
        success_rates_percent,
        crafter_score_percent,
        mean_return: reports.iter().map(|r| r.ret).sum::<f64>() / n,
        length: LengthStats {
            mean,
            median: percentile(&lengths, 50.0),
            deciles,
            frac_below_100: lengths.iter().filter(|&&l| l < 100.0).count() as f64 / n,
        },
        frac_terminated: reports.iter().filter(|r| r.terminated).count() as f64 / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_counts_unlocks_per_episode() {
        let r = |len, a: Vec<u32>| EpisodeReport {
            seed: 0,
            length: len,
            ret: 1.0,
            terminated: true,
            achievements: a,
        };
        let reports = vec![
            r(50, vec![3, 0]),
            r(150, vec![0, 0]),
            r(250, vec![1, 1]),
            r(90, vec![0, 0]),
        ];
        let p = summarize("x", &["a", "b"], &reports);
        assert_eq!(p.success_rates_percent, vec![50.0, 25.0]);
        assert_eq!(p.length.frac_below_100, 0.5);
        assert_eq!(p.length.mean, 135.0);
        assert_eq!(p.length.median, 120.0);
        let want = ((51f64.ln() + 26f64.ln()) / 2.0).exp() - 1.0;
        assert!((p.crafter_score_percent.expect("has achievements") - want).abs() < 1e-12);
    }
}
