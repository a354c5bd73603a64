//! VecEnv: auto-reset semantics, final observations, statistics, level sampling, threads,
//! no allocation per step.

use hra_envs::{Env, LevelSampler, ObsMode, SplitMix64, StepBuffers, VecEnv, VecEnvConfig};

/// `b.step(&mut v, actions)`: one step of `v` into `b`, which must not fail in these tests.
trait StepInto {
    fn step(&mut self, v: &mut VecEnv, actions: &[usize]);
}

impl StepInto for StepBuffers {
    fn step(&mut self, v: &mut VecEnv, actions: &[usize]) {
        v.step(actions, self.out()).expect("the levels generate");
    }
}

fn config(id: &str, mode: ObsMode, n: usize, threads: usize) -> VecEnvConfig {
    VecEnvConfig {
        threads,
        min_envs_per_thread: 1,
        ..VecEnvConfig::new(id, mode, n, 42)
    }
}

#[test]
fn auto_reset_keeps_the_true_final_observation() {
    // Shadow each sub-env with a plain env fed the same levels and actions.
    let id = "MiniGrid-MultiRoom-N2-S4-v0";
    let cfg = config(id, ObsMode::Symbolic, 4, 1);
    let mut v = VecEnv::new(&cfg).unwrap();
    let mut shadows: Vec<_> = (0..4)
        .map(|i| {
            let mut e = hra_envs::make(id, ObsMode::Symbolic).unwrap();
            e.reset(v.level(i));
            (e, cfg.levels.stream(cfg.seed, i as u64))
        })
        .collect();
    // The shadow streams must skip the first level, already used by the VecEnv's reset.
    for (_, s) in &mut shadows {
        s.next();
    }
    let mut b = StepBuffers::new(&v);
    let mut rng = SplitMix64::new(9);
    let mut expect = vec![0u8; 147];
    let (mut ends, mut truncs, mut wins) = (0, 0, 0);
    let mut returns = [0f64; 4];
    let mut lengths = [0u32; 4];
    let mut stats = Vec::new();
    for _ in 0..400 {
        let actions: Vec<usize> = (0..4)
            .map(|_| [2, 2, 5, 0, 1][rng.below(5) as usize])
            .collect();
        b.step(&mut v, &actions);
        stats.extend(v.drain_episodes());
        for (i, (env, levels)) in shadows.iter_mut().enumerate() {
            let s = env.step(actions[i]);
            returns[i] += s.reward;
            lengths[i] += 1;
            assert_eq!(b.rewards[i], s.reward as f32);
            assert_eq!(
                (b.terminated[i], b.truncated[i]),
                (s.terminated, s.truncated)
            );
            if s.done() {
                env.observe(&mut expect);
                assert_eq!(
                    &b.final_obs[i * 147..(i + 1) * 147],
                    &expect[..],
                    "final obs"
                );
                let st = stats.iter().rev().find(|e| e.env_index == i).unwrap();
                assert_eq!(st.episode_return.to_bits(), returns[i].to_bits());
                assert_eq!(st.length, lengths[i]);
                assert_eq!((st.terminated, st.truncated), (s.terminated, s.truncated));
                returns[i] = 0.0;
                lengths[i] = 0;
                ends += 1;
                truncs += usize::from(s.truncated);
                wins += usize::from(s.terminated);
                let level = levels.next();
                env.reset(level);
                assert_eq!(v.level(i), level);
            }
            env.observe(&mut expect);
            assert_eq!(
                &b.obs[i * 147..(i + 1) * 147],
                &expect[..],
                "obs after step/reset"
            );
        }
    }
    assert_eq!(stats.len(), ends);
    assert!(
        truncs > 0 && wins > 0,
        "both endings exercised: {truncs} {wins}"
    );
}

#[test]
fn threads_do_not_change_results() {
    for mode in [ObsMode::Symbolic, ObsMode::Rgb] {
        let id = "MiniGrid-MultiRoom-N4-S5-v0";
        let mut a = VecEnv::new(&config(id, mode, 7, 1)).unwrap();
        let mut b = VecEnv::new(&config(id, mode, 7, 2)).unwrap();
        assert_eq!(b.threads(), 2);
        let (mut ba, mut bb) = (StepBuffers::new(&a), StepBuffers::new(&b));
        assert_eq!(ba.obs, bb.obs);
        let mut rng = SplitMix64::new(1);
        for _ in 0..300 {
            let actions: Vec<usize> = (0..7).map(|_| rng.below(7) as usize).collect();
            ba.step(&mut a, &actions);
            bb.step(&mut b, &actions);
            assert!(ba.obs == bb.obs && ba.rewards == bb.rewards);
            assert_eq!(
                (&ba.terminated, &ba.truncated),
                (&bb.terminated, &bb.truncated)
            );
            let (ea, eb): (Vec<_>, Vec<_>) =
                (a.drain_episodes().collect(), b.drain_episodes().collect());
            assert_eq!(ea, eb);
        }
    }
}

#[test]
fn levels_come_from_the_sampler_and_the_run_seed() {
    let id = "MiniGrid-FourRooms-v0";
    let mut cfg = config(id, ObsMode::Symbolic, 3, 1);
    cfg.levels = LevelSampler::train(100, 5).unwrap();
    let mut v = VecEnv::new(&cfg).unwrap();
    let mut b = StepBuffers::new(&v);
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..2000 {
        b.step(&mut v, &[6, 6, 6]);
        for e in v.drain_episodes() {
            assert!((100..105).contains(&e.level));
            assert!(e.truncated && !e.terminated && e.length == 100);
            seen.insert(e.level);
        }
    }
    assert_eq!(seen.len(), 5, "every train level is played");

    cfg.levels = LevelSampler::test(100, 5).unwrap();
    let v = VecEnv::new(&cfg).unwrap();
    assert!((0..3).all(|i| !(100..105).contains(&v.level(i))));

    let levels = |seed| {
        let v = VecEnv::new(&VecEnvConfig {
            seed,
            ..config(id, ObsMode::Symbolic, 4, 1)
        })
        .unwrap();
        (0..4).map(|i| v.level(i)).collect::<Vec<_>>()
    };
    assert_eq!(levels(1), levels(1));
    assert_ne!(levels(1), levels(2));
}

#[test]
fn bad_configs_are_errors() {
    assert!(VecEnv::new(&config("MiniGrid-FourRooms-v0", ObsMode::Symbolic, 0, 1)).is_err());
    assert!(VecEnv::new(&config("NoSuchEnv-v0", ObsMode::Symbolic, 2, 1)).is_err());
    let envs: Vec<Box<dyn Env>> = vec![
        hra_envs::make("MiniGrid-FourRooms-v0", ObsMode::Symbolic).unwrap(),
        hra_envs::make("MiniGrid-FourRooms-v0", ObsMode::Rgb).unwrap(),
    ];
    let cfg = config("MiniGrid-FourRooms-v0", ObsMode::Symbolic, 2, 1);
    assert!(
        VecEnv::from_envs(envs, &cfg).is_err(),
        "mixed specs are refused"
    );
}

/// An env whose step takes a fixed time: the auto rule must go parallel for it and stay
/// sequential for MiniGrid's sub-microsecond steps.
struct Slow(hra_envs::EnvSpec);

impl Env for Slow {
    fn spec(&self) -> &hra_envs::EnvSpec {
        &self.0
    }
    fn reset(&mut self, _seed: u64) {}
    fn step(&mut self, _action: usize) -> hra_envs::Step {
        let t = std::time::Instant::now();
        while t.elapsed() < std::time::Duration::from_micros(40) {
            std::hint::spin_loop();
        }
        hra_envs::Step {
            reward: 0.0,
            terminated: false,
            truncated: false,
        }
    }
    fn observe(&self, out: &mut [u8]) {
        out.fill(1);
    }
}

#[test]
fn auto_parallelism_goes_parallel_only_when_it_pays() {
    let spec = hra_envs::EnvSpec {
        id: "Slow-v0".into(),
        num_actions: 1,
        obs_shape: [1, 1, 1],
        max_episode_steps: u32::MAX,
    };
    let mut cfg = VecEnvConfig::new("Slow-v0", ObsMode::Symbolic, 4, 0);
    cfg.threads = 2;
    assert_eq!(cfg.min_envs_per_thread, 0, "auto is the default");
    let envs: Vec<Box<dyn Env>> = (0..4)
        .map(|_| Box::new(Slow(spec.clone())) as Box<dyn Env>)
        .collect();
    let mut slow = VecEnv::from_envs(envs, &cfg).unwrap();
    assert!(
        !slow.steps_in_parallel(),
        "no estimate before the first step"
    );
    let mut b = StepBuffers::new(&slow);
    b.step(&mut slow, &[0; 4]);
    assert!(slow.steps_in_parallel(), "2 envs x 40 µs per thread pays");

    let mut cfg = VecEnvConfig::new("MiniGrid-FourRooms-v0", ObsMode::Symbolic, 4, 0);
    cfg.threads = 2;
    let mut fast = VecEnv::new(&cfg).unwrap();
    let mut b = StepBuffers::new(&fast);
    for _ in 0..50 {
        b.step(&mut fast, &[2; 4]);
    }
    assert!(
        !fast.steps_in_parallel(),
        "2 MiniGrid envs per thread do not pay"
    );
}

#[test]
fn spec_without_an_env_is_the_spec_of_the_env() {
    for id in hra_envs::registered_ids() {
        for mode in [ObsMode::Symbolic, ObsMode::Rgb] {
            if mode == ObsMode::Symbolic && id.starts_with("procgen-") {
                // procgen has RGB only: both refuse alike
                let err = hra_envs::make(id, mode)
                    .err()
                    .expect("procgen refuses symbolic");
                assert_eq!(hra_envs::spec(id, mode).expect_err("refused"), err, "{id}");
                continue;
            }
            let built = hra_envs::make(id, mode).expect("registered");
            assert_eq!(
                &hra_envs::spec(id, mode).expect("registered"),
                built.spec(),
                "{id} {mode:?}"
            );
        }
    }
    let err = hra_envs::spec("MiniGrid-Nope-v0", ObsMode::Symbolic).expect_err("unknown");
    assert!(
        err.to_string().contains("MiniGrid-MultiRoom-N2-S4-v0"),
        "{err}"
    );
}

/// `step_envs` on a subset, in any order, moves exactly those envs as `step` would: a full step
/// split into two permuted halves gives the same rows, flags and episodes as one `step`.
#[test]
fn stepping_some_envs_in_any_order_is_stepping_them_in_a_full_step() {
    let id = "MiniGrid-MultiRoom-N2-S4-v0";
    let n = 5;
    let mut whole = VecEnv::new(&config(id, ObsMode::Symbolic, n, 1)).unwrap();
    let mut parts = VecEnv::new(&config(id, ObsMode::Symbolic, n, 1)).unwrap();
    let mut full = StepBuffers::new(&whole);
    let len = whole.obs_len();
    let mut rng = SplitMix64::new(9);
    let (mut finished_whole, mut finished_parts) = (0, 0);
    for t in 0..400 {
        let actions: Vec<usize> = (0..n).map(|_| rng.below(7) as usize).collect();
        full.step(&mut whole, &actions);
        let order: [&[usize]; 2] = if t % 2 == 0 {
            [&[3, 0], &[4, 1, 2]]
        } else {
            [&[1], &[2, 4, 0, 3]]
        };
        for ids in order {
            let mut some = StepBuffers::zeroed(ids.len(), len);
            let acts: Vec<usize> = ids.iter().map(|&i| actions[i]).collect();
            parts.step_envs(ids, &acts, some.out()).unwrap();
            for (row, &i) in ids.iter().enumerate() {
                let rows = |b: &[u8], r: usize| b[r * len..(r + 1) * len].to_vec();
                assert_eq!(rows(&some.obs, row), rows(&full.obs, i), "step {t} env {i}");
                assert_eq!(some.rewards[row], full.rewards[i]);
                let flags = (some.terminated[row], some.truncated[row]);
                assert_eq!(flags, (full.terminated[i], full.truncated[i]));
                if flags.0 || flags.1 {
                    assert_eq!(rows(&some.final_obs, row), rows(&full.final_obs, i));
                }
            }
        }
        finished_whole += whole.drain_episodes().count();
        finished_parts += parts.drain_episodes().count();
        assert_eq!(finished_whole, finished_parts);
    }
    assert!(finished_whole > 5, "the episodes end ({finished_whole})");
}

#[test]
fn step_envs_refuses_bad_ids_actions_and_buffers_before_moving() {
    let mut v = VecEnv::new(&config(
        "MiniGrid-MultiRoom-N2-S4-v0",
        ObsMode::Symbolic,
        3,
        1,
    ))
    .unwrap();
    let len = v.obs_len();
    let before = v.state();
    let mut try_step = |ids: &[usize], acts: &[usize], rows: usize| {
        let mut buffers = StepBuffers::zeroed(rows, len);
        v.step_envs(ids, acts, buffers.out())
            .unwrap_err()
            .to_string()
    };
    assert!(try_step(&[0, 3], &[1, 1], 2).contains("env id 3 is out of range (0..3)"));
    assert!(try_step(&[1, 1], &[1, 1], 2).contains("env id 1 is given twice"));
    assert!(try_step(&[0], &[7], 1).contains("action 7 is out of range"));
    assert!(try_step(&[0, 1], &[1], 2).contains("1 actions for 2 env ids"));
    assert!(try_step(&[0, 1], &[1, 1], 1).contains("obs has"));
    assert_eq!(v.state(), before, "no env moved");
}
