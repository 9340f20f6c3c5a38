//! The synthetic depth models against what they promise: `realistic` (the
//! default) has the table statistics of the real frames of lab tables
//! (docs/recordings.md), with the table anywhere from 0.55 to 0.85 m, and
//! `ideal` is the model from before issue 20, bit for bit.

use copac::sensor::observation::DepthImage;
use copac::synth::depth_stats::{table_stats, TableStats};
use copac::synth::{generate, generate_with, look_at, render, DepthNoise};
use nalgebra::Point3;
use sha2::{Digest, Sha256};

/// The real frames' range (docs/recordings.md), as (low, high).
const RESIDUAL_STD_M: (f64, f64) = (0.0017, 0.0030);
const OFF_PLANE: (f64, f64) = (0.04, 0.185);
const CORRELATION: [(f64, f64); 3] = [(0.97, 1.0), (0.85, 0.89), (0.35, 0.50)];
const NO_DEPTH: (f64, f64) = (0.02, 0.09);

fn outside_real_range(s: &TableStats) -> Vec<String> {
    let mut out = Vec::new();
    let mut check = |name: &str, v: f64, (lo, hi): (f64, f64)| {
        if !(lo..=hi).contains(&v) {
            out.push(format!("{name} {v:.4} outside [{lo}, {hi}]"));
        }
    };
    check("residual std (m)", s.residual_std, RESIDUAL_STD_M);
    check("share off the plane", s.off_plane, OFF_PLANE);
    for (k, (c, range)) in s.correlation.iter().zip(CORRELATION).enumerate() {
        check(&format!("correlation at lag {k}"), *c, range);
    }
    check("share without depth", s.no_depth, NO_DEPTH);
    out
}

/// The default cameras, moved along their line of sight so the table's
/// median depth runs from about 0.55 to 0.85 m.
#[test]
fn realistic_depth_has_the_real_table_statistics_from_0_55_to_0_85_m() {
    let target = Point3::new(0.53, 0.0, 0.0);
    let mut failures = Vec::new();
    for (task, seed) in [("spoon_cup", 3), ("hammer_nail", 1), ("clutter", 2)] {
        let synth = generate(task, seed).unwrap();
        for scale in [0.62, 0.78, 0.94] {
            for (i, view) in synth.observation.views.iter().enumerate() {
                let eye0 = Point3::from(view.camera.base_from_camera.translation.vector);
                let eye = target + (eye0 - target) * scale;
                let camera = look_at(&view.camera.name, eye, target);
                let r = render::render(
                    &camera,
                    &synth.primitives,
                    seed + i as u64,
                    DepthNoise::Realistic,
                );
                let s = table_stats(&camera, &r.depth).unwrap();
                eprintln!(
                    "{task} seed {seed} camera {i} at {:.2} m: std {:.2} mm, off {:.1}%, correlation {:.2} / {:.2} / {:.2}, no depth {:.1}%",
                    s.table_depth,
                    s.residual_std * 1e3,
                    s.off_plane * 100.0,
                    s.correlation[0],
                    s.correlation[1],
                    s.correlation[2],
                    s.no_depth * 100.0
                );
                assert!((0.5..0.9).contains(&s.table_depth), "{s:?}");
                for why in outside_real_range(&s) {
                    failures.push(format!(
                        "{task} seed {seed} camera {i} at {:.2} m: {why}",
                        s.table_depth
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// SHA-256 of the depth images as 16UC1 millimetres (0 = missing).
fn depth_hash(views: &[&DepthImage]) -> String {
    let mut h = Sha256::new();
    for d in views {
        for &m in &d.data {
            let mm = if m.is_finite() {
                (m * 1000.0).round() as u16
            } else {
                0
            };
            h.update(mm.to_le_bytes());
        }
    }
    format!("{:x}", h.finalize())
}

/// Hashes of the depth of `copac scene synth` before issue 20 (commit
/// 3421283, whose recordings `--depth-noise ideal` reproduced byte for
/// byte), both cameras: the ideal model must reproduce them exactly.
#[test]
fn ideal_depth_is_the_old_model_bit_for_bit() {
    for (task, seed, old) in [
        (
            "spoon_cup",
            3,
            "a067b2a6ceec87cabac9e52a80959bd74434b0e8e86391dba35fe2368a3ede4f",
        ),
        (
            "hammer_nail",
            1,
            "79755c8a9d4e8ac7f1f62c53f9c099a53fa099f3d7948e5a09a0024df2f27508",
        ),
    ] {
        let synth = generate_with(task, seed, DepthNoise::Ideal).unwrap();
        let views: Vec<&DepthImage> = synth
            .observation
            .views
            .iter()
            .filter_map(|v| v.depth.as_ref())
            .collect();
        assert_eq!(depth_hash(&views), old, "{task} seed {seed}");
    }
}

#[test]
fn only_the_depth_differs_between_the_models() {
    let real = generate_with("press_button", 2, DepthNoise::Realistic).unwrap();
    let ideal = generate_with("press_button", 2, DepthNoise::Ideal).unwrap();
    for (a, b) in real.observation.views.iter().zip(&ideal.observation.views) {
        assert_eq!(a.rgb, b.rgb);
        assert_eq!(a.labels, b.labels);
        assert_ne!(a.depth, b.depth);
    }
}
