//! hra's Procgen pictures against the real package's: every fixture strip of
//! `tests/data/procgen/frames/` (procgen 0.10.7's 64×64 observations after reset and after steps
//! 1, 2, 3, 5, 8, 13, 21, 34, 55, 89 and 144 of the easy levels 0–2, the action streams of the
//! traces `GAME-easy-L{seed}x1.json.gz`) is replayed from its trace and drawn with
//! `env.art = "procgen"`; per game the mean absolute error (0–255) and the share of pixel channels
//! within 8 levels must meet the targets below. `tests/data/procgen/frames-hard/` holds the same
//! for level 0 of every game in hard mode (the traces `GAME-hard-L0x1.json.gz`), checked the same
//! way.
//!
//! The assets are the user's import (`hra env assets procgen`). Without them the test fails when
//! `CI=true` and otherwise skips, saying why. `HRA_FRAMES_OUT=DIR` writes each strip as hra draws
//! it (`GAME-easy-L{seed}.png`) and a difference picture (`…-diff.png`) for a look.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hra_envs::procgen::assets::ProcgenAssets;
use hra_envs::procgen::render::{OBS_SIZE, ProcgenRenderer};
use hra_envs::procgen::{GameId, ProcgenGame, Trace, read_trace_file};

/// Mean absolute error per game must stay at or below this (0–255 scale).
const MAX_MAE: f64 = 2.0;
/// At least this share of pixel channels must lie within [`CLOSE`] levels.
const MIN_CLOSE_SHARE: f64 = 0.98;
/// "Close" in levels.
const CLOSE: u8 = 8;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/procgen")
}

fn read_png(path: &Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::normalize_to_color8());
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, buf)
}

fn write_png(path: &Path, w: usize, h: usize, rgb: &[u8]) {
    let f = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(rgb).unwrap();
}

fn assets_or_skip() -> Option<std::sync::Arc<ProcgenAssets>> {
    match ProcgenAssets::shared() {
        Ok(a) => Some(a),
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI must import procgen's assets first (`just procgen-assets`): {e}"
            );
            eprintln!("skipped: {e}");
            None
        }
    }
}

/// The strips of a fixture directory and the frames' steps.
fn index(dir: &str) -> (Vec<String>, Vec<usize>) {
    let text = std::fs::read_to_string(data().join(dir).join("index.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let strips = v["strips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    let steps = v["frames_after_steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_u64().unwrap() as usize)
        .collect();
    (strips, steps)
}

/// hra's frames of one strip: the trace's level replayed with its actions, drawn after each of
/// `steps` that the trace reaches (a trace stops after 3 episodes; the real strips go on).
fn draw_strip(
    assets: &std::sync::Arc<ProcgenAssets>,
    strip: &str,
    steps: &[usize],
) -> Vec<Vec<u8>> {
    let renderer = ProcgenRenderer::new(std::sync::Arc::clone(assets));
    let trace_name = strip.replace(".png", "x1.json.gz");
    let trace = Trace::parse(&read_trace_file(&data().join(&trace_name)).unwrap()).unwrap();
    let mut game = ProcgenGame::new(trace.options().unwrap()).unwrap();
    let mut out = Vec::new();
    let mut t = 0;
    for &at in steps.iter().filter(|&&at| at <= trace.steps.len()) {
        while t < at {
            game.act(trace.steps[t].a);
            t += 1;
        }
        out.push(renderer.draw(&game, OBS_SIZE));
    }
    out
}

/// Per game: absolute errors, channels, channels within CLOSE, frames, identical frames.
#[derive(Default, Clone, Copy)]
struct Tally {
    abs_err: u64,
    channels: u64,
    close: u64,
    frames: u64,
    identical: u64,
}

#[test]
fn procgen_frames_match_the_real_package() {
    compare("frames");
}

#[test]
fn procgen_hard_mode_frames_match_the_real_package() {
    compare("frames-hard");
}

/// The same state drawn twice, by two renderers, gives the same bytes.
#[test]
fn frames_of_one_state_are_identical_from_run_to_run() {
    let Some(assets) = assets_or_skip() else {
        return;
    };
    let (_, steps) = index("frames");
    for strip in [
        "coinrun-easy-L0.png",
        "bossfight-easy-L1.png",
        "jumper-easy-L2.png",
    ] {
        assert_eq!(
            draw_strip(&assets, strip, &steps),
            draw_strip(&assets, strip, &steps),
            "{strip}"
        );
    }
}

/// The cached background-and-grid layer never shows: at every step of every easy and hard
/// trace of every game, a renderer that reuses it draws what one drawing everything draws.
#[test]
fn the_cached_layer_draws_what_a_full_redraw_draws() {
    let Some(assets) = assets_or_skip() else {
        return;
    };
    for game in GameId::ALL {
        for name in ["easy-L0x1", "easy-L1x1", "easy-L1000x50", "hard-L0x1"] {
            let file = format!("{}-{name}.json.gz", game.name());
            let trace = Trace::parse(&read_trace_file(&data().join(&file)).unwrap()).unwrap();
            let mut g = ProcgenGame::new(trace.options().unwrap()).unwrap();
            let renderer = ProcgenRenderer::new(std::sync::Arc::clone(&assets));
            let (mut cached, mut full) = (
                vec![0; OBS_SIZE * OBS_SIZE * 3],
                vec![1; OBS_SIZE * OBS_SIZE * 3],
            );
            for (t, step) in trace.steps.iter().enumerate() {
                renderer.draw_into(&g, OBS_SIZE, &mut cached);
                renderer.draw_uncached_into(&g, OBS_SIZE, &mut full);
                assert!(cached == full, "{file}: step {t}");
                g.act(step.a);
            }
        }
    }
}

fn compare(dir: &str) {
    let Some(assets) = assets_or_skip() else {
        return;
    };
    let (strips, steps) = index(dir);
    let out_dir = std::env::var_os("HRA_FRAMES_OUT").map(PathBuf::from);
    if let Some(d) = &out_dir {
        std::fs::create_dir_all(d).unwrap();
    }
    let only = std::env::var("HRA_FRAMES_GAMES").ok();
    let mut per_game: BTreeMap<String, Tally> = BTreeMap::new();
    for strip in &strips {
        let game = strip.split('-').next().unwrap().to_string();
        GameId::parse(&game).unwrap();
        if only
            .as_deref()
            .is_some_and(|o| !o.split(',').any(|g| g == game))
        {
            continue;
        }
        let (w, h, real) = read_png(&data().join(dir).join(strip));
        assert_eq!((h, w % OBS_SIZE), (OBS_SIZE, 0), "{strip}");
        let ours = draw_strip(&assets, strip, &steps);
        let tally = per_game.entry(game).or_default();
        let mut strip_ours = vec![0u8; w * h * 3];
        let mut diff = vec![0u8; w * h * 3];
        for (k, frame) in ours.iter().enumerate() {
            let mut same = true;
            for y in 0..OBS_SIZE {
                for x in 0..OBS_SIZE {
                    for c in 0..3 {
                        let o = frame[(y * OBS_SIZE + x) * 3 + c];
                        let i = (y * w + k * OBS_SIZE + x) * 3 + c;
                        let r = real[i];
                        let d = o.abs_diff(r);
                        tally.abs_err += u64::from(d);
                        tally.channels += 1;
                        tally.close += u64::from(d <= CLOSE);
                        same &= d == 0;
                        strip_ours[i] = o;
                        diff[i] = d.saturating_mul(4);
                    }
                }
            }
            tally.frames += 1;
            tally.identical += u64::from(same);
        }
        if let Some(d) = &out_dir {
            write_png(&d.join(strip), w, h, &strip_ours);
            // (the hard strips have their own names, so one directory holds both sets)
            write_png(&d.join(strip.replace(".png", "-diff.png")), w, h, &diff);
        }
    }
    let mut failed = Vec::new();
    println!("{dir}: game      MAE   within {CLOSE}   identical frames");
    for (game, t) in &per_game {
        let mae = t.abs_err as f64 / t.channels as f64;
        let close = t.close as f64 / t.channels as f64;
        println!(
            "{dir}: {game:<10} {mae:5.2}  {:6.2} %   {}/{}",
            close * 100.0,
            t.identical,
            t.frames
        );
        if mae > MAX_MAE || close < MIN_CLOSE_SHARE {
            failed.push(format!(
                "{game} (MAE {mae:.2}, {:.2} % within {CLOSE})",
                close * 100.0
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "below the target (MAE <= {MAX_MAE}, >= {} % within {CLOSE}): {}",
        MIN_CLOSE_SHARE * 100.0,
        failed.join(", ")
    );
}
