//! Unit tests of the figures and their statistics.

use super::curves::{CurvesFigure, interpolate, legend_label, seed_statistics};
use super::*;

/// A fresh scratch directory, or `$HRA_PLOT_SAMPLES/NAME` (kept) to look at the images.
fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = match std::env::var_os("HRA_PLOT_SAMPLES") {
        Some(samples) => std::path::PathBuf::from(samples).join(name),
        None => std::env::temp_dir().join(format!("hra-plot-unit-{}-{name}", std::process::id())),
    };
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Removes a scratch directory unless it is a kept sample directory.
fn clean_up(dir: &Path) {
    if std::env::var_os("HRA_PLOT_SAMPLES").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let word =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    (word(16), word(20))
}

fn run(seed: u64, scale: f64) -> RunCurves {
    RunCurves {
        seed,
        train_return: (1..=40)
            .map(|i| (i as f64 * 2048.0, scale * (i as f64 / 40.0)))
            .collect(),
        test_return: (0..=8)
            .map(|i| (i as f64 * 10240.0, scale * 0.7 * i as f64 / 8.0))
            .collect(),
        eval_train_return: (0..=8)
            .map(|i| (i as f64 * 10240.0, scale * 0.9 * i as f64 / 8.0))
            .collect(),
    }
}

#[test]
fn statistics_of_seeds_on_one_grid_are_mean_and_population_std() {
    let a = [(0.0, 1.0), (10.0, 2.0), (20.0, 3.0)];
    let b = [(0.0, 3.0), (10.0, 2.0), (20.0, 7.0)];
    let s = seed_statistics(&[&a, &b]);
    let expect = [(0.0, 2.0, 1.0), (10.0, 2.0, 0.0), (20.0, 5.0, 2.0)];
    assert_eq!(s.len(), 3);
    for (got, (step, mean, std)) in s.iter().zip(expect) {
        assert_eq!((got.step, got.mean, got.std), (step, mean, std));
    }
}

#[test]
fn seeds_on_different_grids_are_interpolated_on_the_shared_range() {
    // a: steps 0, 10, 20, 30; b: steps 5, 25 (covers 5..=25 only).
    let a = [(0.0, 0.0), (10.0, 10.0), (20.0, 20.0), (30.0, 30.0)];
    let b = [(25.0, 0.0), (5.0, 0.0)]; // unsorted on purpose
    let s = seed_statistics(&[&a, &b]);
    let steps: Vec<f64> = s.iter().map(|p| p.step).collect();
    assert_eq!(steps, [5.0, 10.0, 20.0, 25.0]);
    // At 5, a is interpolated to 5 and b is 0: mean 2.5, std 2.5.
    assert_eq!((s[0].mean, s[0].std), (2.5, 2.5));
    assert_eq!((s[3].mean, s[3].std), (12.5, 12.5));
}

#[test]
fn statistics_skip_empty_curves_and_handle_no_overlap() {
    let a = [(0.0, 1.0), (10.0, 3.0)];
    let s = seed_statistics(&[&a, &[]]);
    assert_eq!(s.len(), 2);
    assert_eq!((s[1].mean, s[1].std), (3.0, 0.0));
    assert!(seed_statistics(&[&[], &[]]).is_empty());
    let late = [(20.0, 1.0), (30.0, 1.0)];
    assert!(seed_statistics(&[&a, &late]).is_empty(), "disjoint ranges");
}

#[test]
fn interpolation_is_linear_and_none_outside() {
    let c = [(0.0, 0.0), (10.0, 1.0)];
    assert_eq!(interpolate(&c, 2.5), Some(0.25));
    assert_eq!(interpolate(&c, 0.0), Some(0.0));
    assert_eq!(interpolate(&c, 10.0), Some(1.0));
    assert_eq!(interpolate(&c, 10.5), None);
    assert_eq!(interpolate(&c, -1.0), None);
    assert_eq!(interpolate(&[], 0.0), None);
}

#[test]
fn step_ticks_read_as_k_and_m() {
    let cases = [
        (0.0, "0"),
        (750.0, "750"),
        (1000.0, "1k"),
        (12_500.0, "12.5k"),
        (100_000.0, "100k"),
        (1_000_000.0, "1M"),
        (1_250_000.0, "1.25M"),
        (3e9, "3G"),
    ];
    for (v, want) in cases {
        assert_eq!(format_steps(v), want, "{v}");
    }
    assert_eq!(format_value(0.30000000000000004), "0.3");
    assert_eq!(format_value(-0.0), "0");
    assert_eq!(format_value(0.25), "0.25");
    assert_eq!(format_value(-1.5), "-1.5");
    assert_eq!(format_value(20_000.0), "20k");
    assert_eq!(format_count(3.0), "3");
    assert_eq!(format_count(2.5), "");
}

#[test]
fn format_follows_the_extension() {
    assert_eq!(
        ImageFormat::from_path(Path::new("a/b.png")).ok(),
        Some(ImageFormat::Png)
    );
    assert_eq!(
        ImageFormat::from_path(Path::new("b.SVG")).ok(),
        Some(ImageFormat::Svg)
    );
    for bad in ["x.bmp", "curves"] {
        let err = ImageFormat::from_path(Path::new(bad)).expect_err(bad);
        assert!(
            err.downcast_ref::<InputError>().is_some(),
            "{bad}: exit code 2"
        );
        let msg = err.to_string();
        assert!(
            msg.contains("--out") && msg.contains(".png or .svg"),
            "{msg}"
        );
    }
}

#[test]
fn legend_names_the_seed_count_and_the_band() {
    let one = CurveGroup {
        label: "ppo".into(),
        runs: vec![run(3, 1.0)],
    };
    assert_eq!(legend_label(&one), "ppo (seed 3)");
    let three = CurveGroup {
        label: "hra-avg".into(),
        runs: vec![run(1, 1.0), run(2, 0.5), run(3, 0.8)],
    };
    assert_eq!(legend_label(&three), "hra-avg (3 seeds, mean ± std)");
    let same_seed = CurveGroup {
        label: "x".into(),
        runs: vec![run(1, 1.0), run(1, 1.0)],
    };
    assert_eq!(legend_label(&same_seed), "x (2 runs, mean ± std)");
}

#[test]
fn y_range_starts_at_zero_for_returns_and_covers_bands() {
    let figure = CurvesFigure::new(&[CurveGroup {
        label: "g".into(),
        runs: vec![run(1, 1.0), run(2, 0.5)],
    }]);
    let (low, high) = figure.panels[0].y_range();
    assert_eq!(low, 0.0);
    assert!(
        high >= 1.0,
        "{high}: the band's top (1.0 at the last step) is inside"
    );
    assert_eq!(figure.x_max, 81920.0 * 1.02);
    let empty = CurvesFigure::new(&[CurveGroup {
        label: "e".into(),
        runs: vec![RunCurves::default()],
    }]);
    assert_eq!(empty.panels[1].y_range(), (0.0, 1.0));
    assert_eq!(
        empty.legend.len(),
        1,
        "no line-style key without evaluations"
    );
}

#[test]
fn curves_write_png_of_the_set_size_and_svg_with_the_legend() {
    let dir = temp_dir("curves");
    let groups = [
        CurveGroup {
            label: "hra-avg".into(),
            runs: vec![run(1, 1.0), run(2, 0.6)],
        },
        CurveGroup {
            label: "ppo".into(),
            runs: vec![run(1, 0.4)],
        },
        CurveGroup {
            label: "empty".into(),
            runs: vec![RunCurves::default()],
        },
    ];
    let png = dir.join("curves.png");
    learning_curves(&groups, &png).expect("png");
    let bytes = std::fs::read(&png).expect("read png");
    assert_eq!(png_size(&bytes), CURVES_SIZE);
    let svg = dir.join("sub/curves.svg");
    learning_curves(&groups, &svg).expect("svg, creating its directory");
    let text = std::fs::read_to_string(&svg).expect("read svg");
    assert!(text.starts_with("<svg"), "{}", &text[..40.min(text.len())]);
    assert!(
        text.contains("hra-avg (2 seeds, mean ± std)"),
        "legend label in the SVG"
    );
    assert!(text.contains("ppo (seed 1)"));
    let bad = learning_curves(&groups, &dir.join("curves.jpg")).expect_err("jpg");
    assert!(bad.downcast_ref::<InputError>().is_some());
    assert!(!dir.join("curves.jpg").exists());
    clean_up(&dir);
}

#[test]
fn text_is_shortened_to_fit() {
    register_font().expect("font");
    let mut buffer = vec![0u8; 300 * 40 * 3];
    let root = BitMapBackend::with_buffer(&mut buffer, (300, 40)).into_drawing_area();
    let style = TextStyle::from((FONT_FAMILY, LEGEND_SIZE).into_font());
    assert_eq!(fit_text(&root, "short", &style, 200).expect("fit"), "short");
    let long = "a label far too long for two hundred pixels of legend";
    let fitted = fit_text(&root, long, &style, 200).expect("fit");
    assert!(
        fitted.ends_with('…') && fitted.len() < long.len(),
        "{fitted}"
    );
    assert!(root.estimate_text_size(&fitted, &style).expect("size").0 <= 200);
    assert!(long.starts_with(fitted.trim_end_matches('…')));
}

#[test]
fn many_groups_wrap_the_legend_and_keep_the_image_size() {
    let dir = temp_dir("many");
    let groups: Vec<CurveGroup> = (0..9u32)
        .map(|g| CurveGroup {
            label: if g == 8 {
                "a label much too long for one legend row, ".repeat(5)
            } else {
                format!("MiniGrid-MultiRoom-N4-S5-v0 hra-hyp variant {g}")
            },
            runs: (1..=3)
                .map(|seed| RunCurves {
                    seed,
                    // 2.5M steps, returns below zero for some groups.
                    train_return: (0..200)
                        .map(|i| {
                            let x = f64::from(i) * 12_500.0;
                            let y = (f64::from(i) / 200.0) * f64::from(g) / 4.0 - 0.5
                                + 0.05 * ((seed * u64::from(i + g)) as f64).sin();
                            (x, y)
                        })
                        .collect(),
                    ..RunCurves::default()
                })
                .collect(),
        })
        .collect();
    let out = dir.join("many.png");
    learning_curves(&groups, &out).expect("png");
    let bytes = std::fs::read(&out).expect("read png");
    assert_eq!(png_size(&bytes), CURVES_SIZE);
    clean_up(&dir);
}

#[test]
fn histogram_writes_png_and_rejects_mismatched_bins() {
    let dir = temp_dir("hist");
    let out = dir.join("lengths.png");
    let edges: Vec<f64> = (0..=10).map(|i| f64::from(i) * 10.0).collect();
    let counts = [0, 3, 9, 14, 11, 6, 4, 2, 0, 1];
    length_histogram(&edges, &counts, "episode lengths", &out).expect("histogram");
    let bytes = std::fs::read(&out).expect("read png");
    assert_eq!(png_size(&bytes), HISTOGRAM_SIZE);
    let long_title = format!(
        "MiniGrid-MultiRoom-N4-S5-v0: {}",
        "episode lengths, ".repeat(8)
    );
    let long = dir.join("long-title.svg");
    length_histogram(&edges, &counts, &long_title, &long).expect("long title");
    let svg = std::fs::read_to_string(&long).expect("read svg");
    assert!(
        svg.contains("MiniGrid-MultiRoom-N4-S5-v0: episode lengths"),
        "title kept"
    );
    assert!(
        svg.contains('…'),
        "a title too long for the width is shortened"
    );
    assert!(length_histogram(&edges[..5], &counts, "t", &out).is_err());
    assert!(length_histogram(&[0.0, 0.0], &[1], "t", &out).is_err());
    assert!(length_histogram(&[0.0], &[], "t", &out).is_err());
    clean_up(&dir);
}

#[test]
fn performance_profiles_write_png_and_reject_mismatched_series() {
    let dir = temp_dir("profiles");
    let out = dir.join("profiles.png");
    let taus = [0.0, 0.5, 1.0];
    let curve = |label| ProfileCurve {
        label,
        taus: &taus,
        fraction: &[1.0, 0.6, 0.0],
        low: &[1.0, 0.4, 0.0],
        high: &[1.0, 0.8, 0.0],
    };
    performance_profiles(&[curve("ppo"), curve("hra-avg")], &out).expect("profiles");
    let bytes = std::fs::read(&out).expect("read png");
    assert_eq!(png_size(&bytes), PROFILE_SIZE);
    let svg = dir.join("profiles.svg");
    performance_profiles(&[curve("ppo"), curve("hra-avg")], &svg).expect("svg");
    let text = std::fs::read_to_string(&svg).expect("read svg");
    assert!(
        text.contains("hra-avg") && text.contains("fraction of runs"),
        "legend and axis"
    );
    let short = ProfileCurve {
        fraction: &[1.0],
        ..curve("bad")
    };
    assert!(performance_profiles(&[short], &out).is_err());
    assert!(performance_profiles(&[], &out).is_err());
    clean_up(&dir);
}
