//! Procgen's normalised score: `(R − R_min) / (R_max − R_min)` per game and distribution mode.
//!
//! The constants are those of the Procgen paper (Cobbe et al., 2020, "Leveraging Procedural
//! Generation to Benchmark Reinforcement Learning", Appendix C): `R_min` is about what a random
//! or trivial policy scores, `R_max` the most a level can give. docs/envs/procgen.md lists them.

use super::{DistributionMode, GameId};

/// The returns that normalise to 0 and to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreRange {
    /// `R_min`: maps to 0.
    pub min: f64,
    /// `R_max`: maps to 1.
    pub max: f64,
}

impl ScoreRange {
    /// `(ret − min) / (max − min)`.
    ///
    /// ```
    /// use hra_envs::procgen::{DistributionMode, GameId, score_range};
    /// let r = score_range(GameId::Maze, DistributionMode::Easy);
    /// assert_eq!(r.normalize(5.0), 0.0);
    /// assert_eq!(r.normalize(10.0), 1.0);
    /// ```
    pub fn normalize(self, ret: f64) -> f64 {
        (ret - self.min) / (self.max - self.min)
    }
}

/// The Procgen paper's `R_min` and `R_max` of `game` in `mode`.
pub fn score_range(game: GameId, mode: DistributionMode) -> ScoreRange {
    use DistributionMode::{Easy, Hard};
    let (min, max) = match (game, mode) {
        (GameId::Maze, Easy) => (5.0, 10.0),
        (GameId::Maze, Hard) => (4.0, 10.0),
        (GameId::Heist, Easy) => (3.5, 10.0),
        (GameId::Heist, Hard) => (2.0, 10.0),
        (GameId::BigFish, Easy) => (1.0, 40.0),
        (GameId::BigFish, Hard) => (0.0, 40.0),
        (GameId::Miner, Easy) => (1.5, 13.0),
        (GameId::Miner, Hard) => (1.5, 20.0),
        (GameId::Chaser, Easy) => (0.5, 13.0),
        (GameId::Chaser, Hard) => (0.5, 14.2),
        (GameId::CoinRun, Easy) => (5.0, 10.0),
        (GameId::CoinRun, Hard) => (5.0, 10.0),
        (GameId::Leaper, Easy) => (3.0, 10.0),
        (GameId::Leaper, Hard) => (1.5, 10.0),
        (GameId::Jumper, Easy) => (3.0, 10.0),
        (GameId::Jumper, Hard) => (1.0, 10.0),
        (GameId::CaveFlyer, Easy) => (3.5, 12.0),
        (GameId::CaveFlyer, Hard) => (2.0, 13.4),
        (GameId::StarPilot, Easy) => (2.5, 64.0),
        (GameId::StarPilot, Hard) => (1.5, 35.0),
        (GameId::Climber, Easy) => (2.0, 12.6),
        (GameId::Climber, Hard) => (1.0, 12.6),
        (GameId::Ninja, Easy) => (3.5, 10.0),
        (GameId::Ninja, Hard) => (2.0, 10.0),
        (GameId::FruitBot, Easy) => (-1.5, 32.4),
        (GameId::FruitBot, Hard) => (-0.5, 27.2),
        (GameId::Plunder, Easy) => (4.5, 30.0),
        (GameId::Plunder, Hard) => (3.0, 30.0),
        (GameId::Dodgeball, Easy) => (1.5, 19.0),
        (GameId::Dodgeball, Hard) => (1.5, 19.0),
        (GameId::BossFight, Easy) => (0.5, 13.0),
        (GameId::BossFight, Hard) => (0.5, 13.0),
    };
    ScoreRange { min, max }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_game_and_mode_has_a_range_with_max_above_min() {
        for game in GameId::ALL {
            for mode in [DistributionMode::Easy, DistributionMode::Hard] {
                let r = score_range(game, mode);
                assert!(r.max > r.min, "{game:?} {mode:?}");
                assert_eq!(r.normalize(r.min), 0.0);
                assert!((r.normalize(r.max) - 1.0).abs() < 1e-12);
            }
        }
        let chaser = score_range(GameId::Chaser, DistributionMode::Hard);
        assert!((chaser.normalize(7.35) - 0.5).abs() < 1e-12);
    }
}
