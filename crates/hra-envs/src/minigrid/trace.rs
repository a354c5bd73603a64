//! Oracle traces of the real minigrid (schema `minigrid-trace/1`, minigrid.md §10) and their
//! replay against this port: [`parse`] then [`replay`].
//!
//! For each episode the replay checks, in order:
//! 1. `reset(seed = reset_seed)` regenerates `initial_state`: grid, agent, goal, rooms,
//!    `max_steps`, mission and the `pprint_grid` ASCII (§8, §9);
//! 2. loading `initial_state` gives `reset_obs` (image and direction);
//! 3. every step's `image`, `direction`, `agent_pos`, reward bits, `terminated`, `truncated` and
//!    `changed_cells`;
//! 4. the `outcome` (length, return bits, flags).
//!
//! Each failed check counts as one mismatch; the first is kept in detail.

use std::fmt;

use serde::Deserialize;

use super::{MiniGrid, Obj};
use crate::ObsMode;

/// Schema tag this module reads.
pub const SCHEMA: &str = "minigrid-trace/1";

/// A trace file.
#[derive(Debug, Clone, Deserialize)]
pub struct Trace {
    /// `"minigrid-trace/1"`.
    pub schema: String,
    /// Env id, e.g. `MiniGrid-MultiRoom-N2-S4-v0`.
    pub env_id: String,
    /// Episode k was reset with `base_seed + k`.
    pub base_seed: u64,
    /// The episodes.
    pub episodes: Vec<Episode>,
}

/// One recorded episode.
#[derive(Debug, Clone, Deserialize)]
pub struct Episode {
    /// Index in the file.
    pub index: usize,
    /// `env.reset(seed=reset_seed)` produced `initial_state`.
    pub reset_seed: u64,
    /// How actions were chosen (informational).
    pub policy: String,
    /// State after the reset.
    pub initial_state: InitialState,
    /// Observation after the reset.
    pub reset_obs: ObsRecord,
    /// Actions, in order.
    pub actions: Vec<usize>,
    /// One record per action.
    pub steps: Vec<StepRecord>,
    /// Episode summary.
    pub outcome: Outcome,
}

/// `initial_state` of an episode.
#[derive(Debug, Clone, Deserialize)]
pub struct InitialState {
    /// Grid width.
    pub width: i32,
    /// Grid height.
    pub height: i32,
    /// `grid[x][y] = [type, color, state]`.
    pub grid: Vec<Vec<[u8; 3]>>,
    /// Agent cell.
    pub agent_pos: [i32; 2],
    /// Agent direction.
    pub agent_dir: u8,
    /// Carried object's encoding, if any.
    pub carrying: Option<[u8; 3]>,
    /// Step count (0).
    pub step_count: u32,
    /// Step limit.
    pub max_steps: u32,
    /// Mission string.
    pub mission: String,
    /// Goal cell.
    pub goal_pos: [i32; 2],
    /// MultiRoom's rooms.
    #[serde(default)]
    pub rooms: Option<Vec<RoomRecord>>,
    /// `pprint_grid()` rows.
    pub ascii: Vec<String>,
}

/// A MultiRoom room record.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub struct RoomRecord {
    /// Top-left corner.
    pub top: [i32; 2],
    /// Size including walls.
    pub size: [i32; 2],
    /// Entry door.
    pub entry_door_pos: [i32; 2],
    /// Exit door.
    pub exit_door_pos: Option<[i32; 2]>,
}

/// `{"image", "direction"}`.
#[derive(Debug, Clone, Deserialize)]
pub struct ObsRecord {
    /// `image[vx][vy][c]`.
    pub image: Vec<Vec<[u8; 3]>>,
    /// `agent_dir`.
    pub direction: u8,
}

/// One step of an episode.
#[derive(Debug, Clone, Deserialize)]
pub struct StepRecord {
    /// Step count after the step (1-based).
    pub t: u32,
    /// The action.
    pub action: usize,
    /// `image[vx][vy][c]` after the step.
    pub image: Vec<Vec<[u8; 3]>>,
    /// Direction after the step.
    pub direction: u8,
    /// Agent cell after the step.
    pub agent_pos: [i32; 2],
    /// Reward (parse with `float_roundtrip` for exact bits).
    pub reward: f64,
    /// Terminated flag.
    pub terminated: bool,
    /// Truncated flag.
    pub truncated: bool,
    /// `[x, y, type, color, state]` of cells whose encoding changed.
    pub changed_cells: Vec<[i64; 5]>,
}

/// Episode outcome.
#[derive(Debug, Clone, Deserialize)]
pub struct Outcome {
    /// Number of steps.
    pub length: usize,
    /// Reached the goal.
    pub success: bool,
    /// Return.
    #[serde(rename = "return")]
    pub episode_return: f64,
    /// Return's f64 bits, `"0x…"`.
    pub return_f64_bits: String,
    /// Last step's terminated flag.
    pub terminated: bool,
    /// Last step's truncated flag.
    pub truncated: bool,
}

/// A malformed trace (bad JSON, wrong schema, inconsistent shapes, unknown env).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TraceError(pub String);

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TraceError {}

/// Parses and validates a trace document.
pub fn parse(json: &str) -> Result<Trace, TraceError> {
    let trace: Trace =
        serde_json::from_str(json).map_err(|e| TraceError(format!("not a minigrid trace: {e}")))?;
    validate(&trace)?;
    Ok(trace)
}

fn validate(trace: &Trace) -> Result<(), TraceError> {
    let err = |m: String| Err(TraceError(m));
    if trace.schema != SCHEMA {
        return err(format!(
            "field `schema` is {:?}; this reader understands {SCHEMA:?}",
            trace.schema
        ));
    }
    let Some(layout) = super::layout(&trace.env_id) else {
        return err(format!(
            "field `env_id` {:?} is not a registered MiniGrid id; known: {}",
            trace.env_id,
            super::IDS.join(", ")
        ));
    };
    // A trace that replays nothing would pass with 0 mismatches and check nothing.
    if trace.episodes.is_empty() {
        return err(
            "field `episodes` is empty; a trace needs at least one recorded episode (record one as docs/minigrid.md §10 describes)"
                .into(),
        );
    }
    for ep in &trace.episodes {
        let at = |what: &str| format!("episode {}: {what}", ep.index);
        if ep.steps.is_empty() {
            return err(at(
                "`steps` is empty; every recorded episode has at least one step (record the episode to its end)",
            ));
        }
        let s = &ep.initial_state;
        if (s.width, s.height) != (layout.width(), layout.height())
            || s.grid.len() != s.width as usize
            || s.grid.iter().any(|col| col.len() != s.height as usize)
        {
            return err(at(&format!(
                "`initial_state.grid` must be {}x{} for {}",
                layout.width(),
                layout.height(),
                trace.env_id
            )));
        }
        if s.agent_dir > 3 {
            return err(at("`initial_state.agent_dir` must be 0..=3"));
        }
        check_image(&ep.reset_obs.image).map_err(|m| TraceError(at(&format!("reset_obs: {m}"))))?;
        if ep.actions.len() != ep.steps.len() {
            return err(at(&format!(
                "{} actions but {} steps; they must match",
                ep.actions.len(),
                ep.steps.len()
            )));
        }
        for (i, (st, &a)) in ep.steps.iter().zip(&ep.actions).enumerate() {
            if st.action != a || a >= 7 {
                return err(at(&format!(
                    "steps[{i}].action {} vs actions[{i}] {a}; both must be the same action in 0..7",
                    st.action
                )));
            }
            check_image(&st.image).map_err(|m| TraceError(at(&format!("steps[{i}]: {m}"))))?;
        }
        u64::from_str_radix(ep.outcome.return_f64_bits.trim_start_matches("0x"), 16).map_err(
            |_| {
                TraceError(at(
                    "`outcome.return_f64_bits` must be a hex string like \"0x3fe…\"",
                ))
            },
        )?;
    }
    Ok(())
}

fn check_image(img: &[Vec<[u8; 3]>]) -> Result<(), String> {
    if img.len() != 7 || img.iter().any(|c| c.len() != 7) {
        return Err("`image` must be 7x7x3".into());
    }
    Ok(())
}

fn flat_image(img: &[Vec<[u8; 3]>]) -> Vec<u8> {
    img.iter().flatten().flatten().copied().collect()
}

fn show_image(flat: &[u8]) -> String {
    // rows vy = 0..6, each cell "tcs", as in minigrid.md §6's worked example.
    let mut s = String::new();
    for vy in 0..7 {
        s.push_str("\n    ");
        for vx in 0..7 {
            let o = (vx * 7 + vy) * 3;
            s.push_str(&format!("{}{}{} ", flat[o], flat[o + 1], flat[o + 2]));
        }
    }
    s
}

/// One failed check.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Episode index.
    pub episode: usize,
    /// Step `t` (1-based), `None` for reset checks.
    pub step: Option<u32>,
    /// What was compared.
    pub field: String,
    /// The trace's value.
    pub expected: String,
    /// This port's value.
    pub actual: String,
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.step {
            Some(t) => write!(f, "episode {} step t={}", self.episode, t)?,
            None => write!(f, "episode {} reset", self.episode)?,
        }
        write!(
            f,
            ": {} differs\n  expected: {}\n  actual:   {}",
            self.field, self.expected, self.actual
        )
    }
}

/// Result of replaying one trace.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// Env id.
    pub env_id: String,
    /// Episodes replayed.
    pub episodes: usize,
    /// Steps replayed.
    pub steps: usize,
    /// Checks made.
    pub checks: usize,
    /// Checks failed.
    pub mismatches: usize,
    /// The first failed check.
    pub first: Option<Mismatch>,
}

struct Checker {
    report: ReplayReport,
    episode: usize,
    step: Option<u32>,
}

impl Checker {
    fn check<T: PartialEq + fmt::Debug>(&mut self, field: &str, expected: T, actual: T) -> bool {
        self.check_with(field, expected, actual, |v| format!("{v:?}"))
    }

    fn check_with<T: PartialEq>(
        &mut self,
        field: &str,
        expected: T,
        actual: T,
        show: impl Fn(&T) -> String,
    ) -> bool {
        self.report.checks += 1;
        if expected == actual {
            return true;
        }
        self.report.mismatches += 1;
        if self.report.first.is_none() {
            self.report.first = Some(Mismatch {
                episode: self.episode,
                step: self.step,
                field: field.to_string(),
                expected: show(&expected),
                actual: show(&actual),
            });
        }
        false
    }
}

fn pos(p: [i32; 2]) -> (i32, i32) {
    (p[0], p[1])
}

/// Replays every episode of `trace` (see the [module docs](self)).
pub fn replay(trace: &Trace) -> Result<ReplayReport, TraceError> {
    let mut env = MiniGrid::new(&trace.env_id, ObsMode::Symbolic)
        .map_err(|e| TraceError(format!("field `env_id`: {e}")))?;
    let mut c = Checker {
        report: ReplayReport {
            env_id: trace.env_id.clone(),
            episodes: 0,
            steps: 0,
            checks: 0,
            mismatches: 0,
            first: None,
        },
        episode: 0,
        step: None,
    };
    let mut image = [0u8; 147];
    for ep in &trace.episodes {
        c.episode = ep.index;
        c.step = None;
        c.report.episodes += 1;
        let s = &ep.initial_state;
        let grid_enc: Vec<u8> = s.grid.iter().flatten().flatten().copied().collect();

        // 1. regenerate from the seed.
        match env.try_reset(ep.reset_seed) {
            Ok(()) => {
                c.check_with("regenerated grid", &grid_enc, &env.grid().encode(), |g| {
                    format!("{} bytes (compare the ascii field)", g.len())
                });
                c.check("regenerated agent_pos", pos(s.agent_pos), env.agent_pos());
                c.check("regenerated agent_dir", s.agent_dir, env.agent_dir());
                c.check(
                    "regenerated goal_pos",
                    Some(pos(s.goal_pos)),
                    env.goal_pos(),
                );
                c.check("max_steps", s.max_steps, env.max_steps());
                c.check("mission", s.mission.as_str(), env.mission());
                if let Some(rooms) = &s.rooms {
                    let ours: Vec<RoomRecord> = env
                        .rooms()
                        .iter()
                        .map(|r| RoomRecord {
                            top: [r.top.0, r.top.1],
                            size: [r.size.0, r.size.1],
                            entry_door_pos: [r.entry_door_pos.0, r.entry_door_pos.1],
                            exit_door_pos: r.exit_door_pos.map(|p| [p.0, p.1]),
                        })
                        .collect();
                    c.check("regenerated rooms", rooms, &ours);
                }
                c.check_with("ascii", s.ascii.join("\n"), env.ascii(), |a| {
                    format!("\n{a}")
                });
            }
            Err(e) => {
                c.check("reset", "Ok".to_string(), e.to_string());
            }
        }

        // 2. load the recorded state, check the reset observation.
        let carrying = match s.carrying {
            None => None,
            Some(enc) => Obj::decode(enc).map_err(|e| {
                TraceError(format!("episode {}: initial_state.carrying: {e}", ep.index))
            })?,
        };
        env.set_state(
            &grid_enc,
            pos(s.agent_pos),
            s.agent_dir,
            carrying,
            s.step_count,
        )
        .map_err(|e| TraceError(format!("episode {}: initial_state: {e}", ep.index)))?;
        env.observe_numpy_image(&mut image);
        c.check_with(
            "reset_obs.image",
            flat_image(&ep.reset_obs.image),
            image.to_vec(),
            |v| show_image(v),
        );
        c.check(
            "reset_obs.direction",
            ep.reset_obs.direction,
            env.agent_dir(),
        );

        // 3. steps.
        let mut ret = 0.0f64;
        let mut last = None;
        let mut before = env.grid().encode();
        for st in &ep.steps {
            c.step = Some(st.t);
            if env.is_done() {
                c.check("episode still running", "running", "ended");
                break;
            }
            c.report.steps += 1;
            let out = crate::Env::step(&mut env, st.action);
            ret += out.reward;
            last = Some(out);
            env.observe_numpy_image(&mut image);
            c.check_with("image", flat_image(&st.image), image.to_vec(), |v| {
                show_image(v)
            });
            c.check("direction", st.direction, env.agent_dir());
            c.check("agent_pos", pos(st.agent_pos), env.agent_pos());
            c.check_with(
                "reward bits",
                st.reward.to_bits(),
                out.reward.to_bits(),
                |b| format!("{:#018x} ({})", b, f64::from_bits(*b)),
            );
            c.check("terminated", st.terminated, out.terminated);
            c.check("truncated", st.truncated, out.truncated);
            let after = env.grid().encode();
            let h = env.grid().height() as usize;
            let mut changed: Vec<[i64; 5]> = Vec::new();
            for (i, (a, b)) in before.chunks(3).zip(after.chunks(3)).enumerate() {
                if a != b {
                    let (x, y) = (i / h, i % h);
                    changed.push([x as i64, y as i64, b[0].into(), b[1].into(), b[2].into()]);
                }
            }
            let mut expected = st.changed_cells.clone();
            expected.sort_unstable();
            c.check("changed_cells", expected, changed);
            before = after;
        }

        // 4. outcome.
        c.step = None;
        let bits = u64::from_str_radix(ep.outcome.return_f64_bits.trim_start_matches("0x"), 16)
            .map_err(|_| TraceError(format!("episode {}: bad return_f64_bits", ep.index)))?;
        c.check("outcome.length", ep.outcome.length, ep.steps.len());
        c.check_with("outcome.return bits", bits, ret.to_bits(), |b| {
            format!("{:#018x} ({})", b, f64::from_bits(*b))
        });
        if let Some(out) = last {
            c.check("outcome.terminated", ep.outcome.terminated, out.terminated);
            c.check("outcome.truncated", ep.outcome.truncated, out.truncated);
        }
    }
    Ok(c.report)
}
