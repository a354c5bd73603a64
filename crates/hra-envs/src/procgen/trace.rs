//! Reference traces recorded from the real procgen, and their replay against the port.
//!
//! A trace (JSON, see `tests/data/procgen/README.md`) holds the env options, the state right
//! after construction and the state after every action. [`replay`] plays the same actions on a
//! [`ProcgenGame`] and lists every difference: level seeds, grids, entity types, counts, rewards,
//! `first`, `cur_time` and `step_rand_int` must be equal, entity floats within [`FLOAT_TOL`].

use std::io::Read;
use std::path::Path;

use serde::Deserialize;

use super::{DistributionMode, GameId, NUM_ACTIONS, ProcgenError, ProcgenGame, ProcgenOptions};

/// Allowed difference of entity floats (the traces round them to 5 decimals).
pub const FLOAT_TOL: f64 = 1e-4;
/// How many mismatches a report keeps (it counts all of them).
pub const MAX_REPORTED: usize = 100;

/// Reads a trace file's JSON text: plain (`*.json`) or gzip-compressed (`*.json.gz`, how the
/// repository stores them), told apart by the `.gz` extension.
pub fn read_trace_file(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    if path.extension().is_some_and(|e| e == "gz") {
        let mut text = String::new();
        flate2::read::GzDecoder::new(bytes.as_slice()).read_to_string(&mut text)?;
        Ok(text)
    } else {
        String::from_utf8(bytes)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    }
}

/// A whole trace file.
#[derive(Debug, Clone, Deserialize)]
pub struct Trace {
    /// Procgen `env_name`.
    pub game: String,
    /// `"easy"` or `"hard"`.
    pub distribution_mode: String,
    /// Env option `start_level`.
    pub start_level: u32,
    /// Env option `num_levels`.
    pub num_levels: u32,
    /// Env option `rand_seed`.
    pub rand_seed: u32,
    /// Seed of the numpy generator of the actions (informational).
    #[serde(default)]
    pub action_seed: Option<u64>,
    /// State after construction.
    pub reset: TraceReset,
    /// State after each action.
    pub steps: Vec<TraceStep>,
}

/// The state after construction.
#[derive(Debug, Clone, Deserialize)]
pub struct TraceReset {
    /// Seed of the level being played.
    pub level_seed: i32,
    /// Grid width.
    pub grid_w: i32,
    /// Grid height.
    pub grid_h: i32,
    /// Row-major grid of object ids.
    pub grid: Vec<i32>,
    /// `[type, x, y, vx, vy, rx, ry]` per entity.
    pub entities: Vec<Vec<f64>>,
    /// Background image chosen.
    pub background_index: i32,
    /// Background offset.
    pub bg_pct_x: f64,
    /// The per-step random int (0 before any step).
    pub step_rand_int: i32,
    /// Episode step limit.
    pub timeout: i32,
}

/// The state after one action.
#[derive(Debug, Clone, Deserialize)]
pub struct TraceStep {
    /// Step index.
    pub t: usize,
    /// The action.
    pub a: usize,
    /// Reward of the step.
    pub reward: f64,
    /// The step ended an episode (the state shown is the next one's).
    pub first: bool,
    /// Seed of the level being played.
    pub level_seed: i32,
    /// Steps into the current episode.
    pub cur_time: i32,
    /// The per-step random int (0 before any step).
    pub step_rand_int: i32,
    /// `[type, x, y, vx, vy, rx, ry]` per entity.
    pub entities: Vec<Vec<f64>>,
    /// `[index, new_id]` of the cells changed since the previous state.
    #[serde(default)]
    pub grid_changes: Option<Vec<[i64; 2]>>,
    /// The whole grid (after an episode end).
    #[serde(default)]
    pub grid: Option<Vec<i32>>,
    /// Grid width.
    #[serde(default)]
    pub grid_w: Option<i32>,
    /// Grid height.
    #[serde(default)]
    pub grid_h: Option<i32>,
}

impl Trace {
    /// Parses and checks a trace.
    pub fn parse(json: &str) -> Result<Self, ProcgenError> {
        let trace: Trace =
            serde_json::from_str(json).map_err(|e| ProcgenError::MalformedTrace(e.to_string()))?;
        trace.check()?;
        Ok(trace)
    }

    fn check(&self) -> Result<(), ProcgenError> {
        let bad = |m: String| Err(ProcgenError::MalformedTrace(m));
        // A trace without steps would replay with 0 mismatches and check only the reset.
        if self.steps.is_empty() {
            return bad(
                "`steps` is empty; a trace needs at least one recorded action (record one as crates/hra-envs/tests/data/procgen/README.md describes)"
                    .into(),
            );
        }
        let r = &self.reset;
        if r.grid.len() as i64 != i64::from(r.grid_w) * i64::from(r.grid_h) {
            return bad(format!(
                "reset.grid has {} cells, grid_w * grid_h = {}",
                r.grid.len(),
                i64::from(r.grid_w) * i64::from(r.grid_h)
            ));
        }
        let ents = std::iter::once(("reset".to_string(), &r.entities)).chain(
            self.steps
                .iter()
                .map(|s| (format!("steps[{}]", s.t), &s.entities)),
        );
        for (at, es) in ents {
            if let Some(e) = es.iter().find(|e| e.len() != 7) {
                return bad(format!(
                    "{at}.entities has an entry of {} numbers, expected [type, x, y, vx, vy, rx, ry]",
                    e.len()
                ));
            }
        }
        for (i, s) in self.steps.iter().enumerate() {
            if s.a >= NUM_ACTIONS {
                return bad(format!("steps[{i}].a = {} is no action (0..=14)", s.a));
            }
            if let Some(g) = &s.grid {
                let (w, h) = (s.grid_w.unwrap_or(r.grid_w), s.grid_h.unwrap_or(r.grid_h));
                if g.len() as i64 != i64::from(w) * i64::from(h) {
                    return bad(format!(
                        "steps[{i}].grid has {} cells, expected {w} * {h}",
                        g.len()
                    ));
                }
            }
        }
        Ok(())
    }

    /// The env options of the trace.
    pub fn options(&self) -> Result<ProcgenOptions, ProcgenError> {
        let game = GameId::parse(&self.game)?;
        Ok(ProcgenOptions {
            game,
            distribution_mode: DistributionMode::parse_for(game, &self.distribution_mode)?,
            num_levels: self.num_levels,
            start_level: self.start_level,
            rand_seed: self.rand_seed,
            use_sequential_levels: false,
            env_index: 0,
        })
    }
}

/// One difference between a trace and the port.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Step index (`None`: the state after construction).
    pub step: Option<usize>,
    /// The field, e.g. `grid[37]` or `entities[0].x`.
    pub field: String,
    /// The trace's value.
    pub expected: String,
    /// The port's value.
    pub got: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.step {
            Some(t) => write!(f, "step {t}")?,
            None => write!(f, "reset")?,
        }
        write!(
            f,
            ": {}: expected {}, got {}",
            self.field, self.expected, self.got
        )
    }
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// The game replayed.
    pub game: GameId,
    /// Steps replayed.
    pub steps: usize,
    /// Episode ends seen.
    pub episodes_ended: usize,
    /// All mismatches counted.
    pub mismatch_count: usize,
    /// The first [`MAX_REPORTED`] of them, in order.
    pub mismatches: Vec<Mismatch>,
}

impl ReplayReport {
    /// No mismatch at all.
    pub fn is_exact(&self) -> bool {
        self.mismatch_count == 0
    }

    /// The first mismatch, if any.
    pub fn first_mismatch(&self) -> Option<&Mismatch> {
        self.mismatches.first()
    }
}

impl std::fmt::Display for ReplayReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} steps, {} episode ends, {} mismatches",
            self.game, self.steps, self.episodes_ended, self.mismatch_count
        )?;
        if let Some(m) = self.first_mismatch() {
            write!(f, " (first: {m})")?;
        }
        Ok(())
    }
}

struct Checker {
    count: usize,
    list: Vec<Mismatch>,
}

impl Checker {
    fn push(&mut self, step: Option<usize>, field: String, expected: String, got: String) {
        self.count += 1;
        if self.list.len() < MAX_REPORTED {
            self.list.push(Mismatch {
                step,
                field,
                expected,
                got,
            });
        }
    }

    fn eq<T: PartialEq + std::fmt::Debug>(
        &mut self,
        step: Option<usize>,
        field: &str,
        expected: T,
        got: T,
    ) {
        if expected != got {
            self.push(
                step,
                field.to_string(),
                format!("{expected:?}"),
                format!("{got:?}"),
            );
        }
    }

    fn grid(&mut self, step: Option<usize>, (w, h, cells): (i32, i32, &[i32]), game: &ProcgenGame) {
        let g = game.grid();
        if (w, h) != (g.width(), g.height()) {
            self.push(
                step,
                "grid size".into(),
                format!("{w}x{h}"),
                format!("{}x{}", g.width(), g.height()),
            );
            return;
        }
        for (i, (&e, &o)) in cells.iter().zip(g.cells()).enumerate() {
            if e != o {
                self.push(step, format!("grid[{i}]"), e.to_string(), o.to_string());
            }
        }
    }

    fn entities(&mut self, step: Option<usize>, expected: &[Vec<f64>], game: &ProcgenGame) {
        let got = game.entities();
        if expected.len() != got.len() {
            self.push(
                step,
                "entities.len".into(),
                expected.len().to_string(),
                got.len().to_string(),
            );
        }
        const NAMES: [&str; 6] = ["x", "y", "vx", "vy", "rx", "ry"];
        for (i, (e, o)) in expected.iter().zip(got).enumerate() {
            if e[0] != f64::from(o.kind) {
                self.push(
                    step,
                    format!("entities[{i}].type"),
                    e[0].to_string(),
                    o.kind.to_string(),
                );
            }
            let vals = [o.x, o.y, o.vx, o.vy, o.rx, o.ry];
            for (k, (&ev, &ov)) in e[1..].iter().zip(&vals).enumerate() {
                if (ev - f64::from(ov)).abs() > FLOAT_TOL || ev.is_nan() != ov.is_nan() {
                    self.push(
                        step,
                        format!("entities[{i}].{}", NAMES[k]),
                        ev.to_string(),
                        ov.to_string(),
                    );
                }
            }
        }
    }
}

/// Replays a parsed trace against the port.
pub fn replay(trace: &Trace) -> Result<ReplayReport, ProcgenError> {
    let options = trace.options()?;
    let mut game = ProcgenGame::new(options.clone())?;
    let mut c = Checker {
        count: 0,
        list: Vec::new(),
    };

    let r = &trace.reset;
    c.eq(None, "level_seed", r.level_seed, game.level_seed());
    c.eq(
        None,
        "background_index",
        r.background_index,
        game.background_index(),
    );
    if (r.bg_pct_x - f64::from(game.bg_pct_x())).abs() > FLOAT_TOL {
        c.push(
            None,
            "bg_pct_x".into(),
            r.bg_pct_x.to_string(),
            game.bg_pct_x().to_string(),
        );
    }
    c.eq(None, "step_rand_int", r.step_rand_int, game.step_rand_int());
    c.eq(None, "timeout", r.timeout, game.timeout());
    c.grid(None, (r.grid_w, r.grid_h, &r.grid), &game);
    c.entities(None, &r.entities, &game);

    let (mut w, mut h, mut grid) = (r.grid_w, r.grid_h, r.grid.clone());
    let mut episodes_ended = 0;
    for (i, s) in trace.steps.iter().enumerate() {
        let (reward, first) = game.try_act(s.a)?;
        if let Some(g) = &s.grid {
            w = s.grid_w.unwrap_or(w);
            h = s.grid_h.unwrap_or(h);
            grid = g.clone();
        }
        for &[idx, v] in s.grid_changes.iter().flatten() {
            let slot = usize::try_from(idx)
                .ok()
                .and_then(|k| grid.get_mut(k))
                .ok_or_else(|| {
                    ProcgenError::MalformedTrace(format!(
                        "steps[{i}].grid_changes index {idx} outside the grid"
                    ))
                })?;
            *slot = v as i32;
        }
        let at = Some(i);
        if s.first {
            episodes_ended += 1;
        }
        if s.reward != f64::from(reward) {
            c.push(
                at,
                "reward".into(),
                s.reward.to_string(),
                reward.to_string(),
            );
        }
        c.eq(at, "first", s.first, first);
        c.eq(at, "level_seed", s.level_seed, game.level_seed());
        c.eq(at, "cur_time", s.cur_time, game.cur_time());
        c.eq(at, "step_rand_int", s.step_rand_int, game.step_rand_int());
        c.grid(at, (w, h, &grid), &game);
        c.entities(at, &s.entities, &game);
    }

    Ok(ReplayReport {
        game: options.game,
        steps: trace.steps.len(),
        episodes_ended,
        mismatch_count: c.count,
        mismatches: c.list,
    })
}

/// Parses a trace JSON and replays it.
pub fn replay_trace(json: &str) -> Result<ReplayReport, ProcgenError> {
    replay(&Trace::parse(json)?)
}

/// Like [`replay_trace`], but the trace must be of `game`.
pub fn replay_trace_as(game: GameId, json: &str) -> Result<ReplayReport, ProcgenError> {
    let trace = Trace::parse(json)?;
    if trace.game != game.name() {
        return Err(ProcgenError::TraceGameMismatch {
            expected: game.name().to_string(),
            found: trace.game.clone(),
        });
    }
    replay(&trace)
}
