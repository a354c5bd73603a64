//! BigFish (`games/bigfish.cpp`): swim around eating smaller fish to grow; touching a larger
//! fish ends the episode.

use super::DistributionMode;
use super::engine::{AGENT, Asset, Engine, GameLogic, PLAYER, WATER_BACKGROUNDS};

/// Entity type of the other fish.
pub const FISH: i32 = 2;
const COMPLETION_BONUS: f32 = 10.0;
const POSITIVE_REWARD: f32 = 1.0;
const FISH_MIN_R: f32 = 0.25;
const FISH_MAX_R: f32 = 2.0;
const FISH_QUOTA: i32 = 30;

/// BigFish's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct BigFish {
    fish_eaten: i32,
    r_inc: f32,
}

impl BigFish {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.timeout = 6000;
        eng.main_width = 20;
        eng.main_height = 20;
    }
}

impl GameLogic for BigFish {
    fn backgrounds(&self) -> &'static [&'static str] {
        WATER_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/fishTile_072.png", 108, 76)],
            FISH => &[
                ("misc_assets/fishTile_074.png", 78, 46),
                ("misc_assets/fishTile_078.png", 112, 88),
                ("misc_assets/fishTile_080.png", 108, 58),
            ],
            _ => &[],
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        if eng.entities[idx].kind != FISH {
            return;
        }
        if eng.entities[idx].rx > eng.entities[AGENT].rx {
            eng.step_data.done = true;
        } else {
            eng.step_data.reward += POSITIVE_REWARD;
            eng.entities[idx].will_erase = true;
            let r_inc = self.r_inc;
            let agent = eng.agent();
            agent.rx += r_inc;
            agent.ry += r_inc;
            self.fish_eaten += 1;
        }
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.center_agent = false;
        self.fish_eaten = 0;
        let start_r = match eng.distribution_mode {
            DistributionMode::Easy => 1.0f32,
            DistributionMode::Hard => 0.5,
        };
        self.r_inc = (FISH_MAX_R - start_r) / FISH_QUOTA as f32;
        let agent = eng.agent();
        agent.rx = start_r;
        agent.ry = start_r;
        agent.y = 1.0 + agent.ry;
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        if eng.rand_gen.randn(10) == 1 {
            let rng = &mut eng.rand_gen;
            // `pow(float, 1.4)` and the double literals make these double expressions
            let ent_r = (f64::from(FISH_MAX_R - FISH_MIN_R) * f64::from(rng.rand01()).powf(1.4)
                + f64::from(FISH_MIN_R)) as f32;
            let ent_y = rng.rand01() * (eng.main_height as f32 - 2.0 * ent_r);
            let moves_right = rng.rand01() < 0.5;
            let dir = if moves_right { 1.0 } else { -1.0 };
            let ent_vx = ((0.15 + f64::from(rng.rand01()) * 0.25) * dir) as f32;
            let ent_x = if moves_right {
                -ent_r
            } else {
                eng.main_width as f32 + ent_r
            };
            let e = eng.add_entity(ent_x, ent_y, ent_vx, 0.0, ent_r, FISH);
            eng.choose_random_theme(&*self, e);
            eng.match_aspect_ratio(&*self, e, true);
            eng.entities[e].is_reflected = !moves_right;
        }

        if self.fish_eaten >= FISH_QUOTA {
            eng.step_data.done = true;
            eng.step_data.reward += COMPLETION_BONUS;
            eng.step_data.level_complete = true;
        }

        eng.face_agent_along_action(false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procgen::{GameId, ProcgenGame, ProcgenOptions};

    /// A script that puts one small fish onto the agent each step (the other fish removed): each
    /// is eaten for 1, the agent grows by `r_inc`, and the 30th also gives the completion bonus
    /// and ends the level as complete.
    #[test]
    fn eating_the_quota_completes_the_level_with_the_bonus() {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            let opts = ProcgenOptions {
                distribution_mode: mode,
                num_levels: 1,
                ..ProcgenOptions::new(GameId::BigFish)
            };
            let mut game = ProcgenGame::new(opts).unwrap();
            let start_r = game.agent().rx;
            for eaten in 1..=FISH_QUOTA {
                let eng = &mut game.engine;
                eng.entities.truncate(1);
                let (x, y) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
                eng.add_entity(x, y, 0.0, 0.0, FISH_MIN_R, FISH);
                let (reward, first) = game.act(4); // NOOP
                if eaten < FISH_QUOTA {
                    assert_eq!(
                        (reward, first),
                        (POSITIVE_REWARD, false),
                        "{mode:?} {eaten}"
                    );
                    let grown = start_r + eaten as f32 * (FISH_MAX_R - start_r) / 30.0;
                    assert!((game.agent().rx - grown).abs() < 1e-4, "{mode:?} {eaten}");
                } else {
                    assert_eq!(reward, POSITIVE_REWARD + COMPLETION_BONUS, "{mode:?}");
                    assert!(first && game.level_complete(), "{mode:?}");
                }
            }
        }
    }
}
