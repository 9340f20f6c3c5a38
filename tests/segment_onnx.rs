//! The learned segmenter (`--segmenter onnx:MODEL.onnx`, issue 14).
//!
//! Without the `onnx` feature: masks given directly (the ground truth's,
//! shuffled, as a perfect model would give them) go through the same
//! tree, cross-camera fusion and numbering, and `onnx:` is refused with an
//! error naming the feature. With it: tiny ONNX models written here byte
//! by byte (fixed-weight 1×1 convolutions on colour, min/max of
//! half-planes: one mask per object colour of `press_button`, plus masks
//! the segmenter must drop) run through tract on synthetic recordings, and
//! malformed models give clear errors. No weights are shipped or fetched.

#[path = "support/onnx_proto.rs"]
mod onnx_proto;

#[cfg(feature = "onnx")]
#[path = "support/tiny_models.rs"]
mod tiny_models;

use copac::perception::learned::{self, LearnedOptions, ViewMasks};
use copac::perception::recording::{read_observation, Segmenter, SensorOptions};
use copac::perception::segment::{score, SegmentOptions, Segmented};
use copac::sensor::camera::LabelImage;
use copac::sensor::mcap::reader::Recording;
use copac::sensor::observation::{LabelMap, Observation};
use copac::synth::{self, SynthOutput};
use std::path::Path;

/// A synthetic recording read back with its labels ignored.
fn unlabelled(
    task: &str,
    seed: u64,
) -> (
    SynthOutput,
    Observation,
    SensorOptions,
    Vec<copac::perception::arm::Capsule>,
) {
    let synth = synth::generate(task, seed).expect("synth");
    let bytes = synth.to_ros2_bag().expect("bag");
    let rec = Recording::from_bytes(&bytes, Path::new("synth.mcap")).expect("read");
    let sensors = SensorOptions {
        segmenter: Segmenter::Geometric,
        ..copac::robot::panda_sensor_options()
    };
    let (obs, capsules, _) = read_observation(&rec, &sensors).expect("observation");
    assert!(obs.views.iter().all(|v| v.labels.is_none()));
    (synth, obs, sensors, capsules)
}

/// Scores the segmentation against the synthetic ground truth.
fn score_of(synth: &SynthOutput, images: &[LabelImage], found: &LabelMap) -> score::Score {
    let truth: Vec<&LabelImage> = synth
        .observation
        .views
        .iter()
        .filter_map(|v| v.labels.as_ref())
        .collect();
    let found_images: Vec<&LabelImage> = images.iter().collect();
    score::score(&truth, &synth.observation.labels, &found_images, found, 200)
}

/// The found object covering most of ground-truth object `name` in `view`.
fn dominant(synth: &SynthOutput, seg: &Segmented, name: &str, view: usize) -> Option<String> {
    let truth = synth.observation.views[view].labels.as_ref()?;
    let ids: Vec<u16> = synth.observation.labels.ids_of_object(name).collect();
    let found = seg.table.label_map();
    let mut counts: Vec<(String, usize)> = Vec::new();
    for (t, f) in truth.data.iter().zip(&seg.images[view].data) {
        if !ids.contains(t) || *f == 0 {
            continue;
        }
        let Some(e) = found.get(*f) else { continue };
        match counts.iter_mut().find(|(n, _)| *n == e.object) {
            Some(c) => c.1 += 1,
            None => counts.push((e.object.clone(), 1)),
        }
    }
    counts.into_iter().max_by_key(|c| c.1).map(|c| c.0)
}

/// The ground truth as a model's output: per camera one mask per object
/// (the union of its labels) and one per part, in a shuffled order.
fn truth_masks(synth: &SynthOutput) -> Vec<ViewMasks> {
    let map = &synth.observation.labels;
    let mut objects: Vec<&str> = map.entries.iter().map(|e| e.object.as_str()).collect();
    objects.dedup();
    synth
        .observation
        .views
        .iter()
        .map(|v| {
            let l = v.labels.as_ref().expect("ground truth labels");
            let mut masks: Vec<Vec<bool>> = Vec::new();
            for o in &objects {
                let ids: Vec<u16> = map.ids_of_object(o).collect();
                masks.push(l.data.iter().map(|p| ids.contains(p)).collect());
            }
            for e in map.entries.iter().filter(|e| e.part.is_some()) {
                masks.push(l.data.iter().map(|p| *p == e.id).collect());
            }
            // Parts before objects, the order of no one's choosing.
            masks.reverse();
            let k = masks.len() / 2;
            masks.rotate_left(k);
            ViewMasks {
                width: l.width,
                height: l.height,
                masks,
                scores: None,
            }
        })
        .collect()
}

#[test]
fn ground_truth_masks_become_the_same_objects_and_parts_in_every_camera() {
    let (mut objects, mut good_objects, mut parts, mut good_parts) = (0, 0, 0, 0);
    for task in ["hammer_nail", "press_button", "spoon_cup", "glasses_shelf"] {
        let (synth, obs, sensors, capsules) = unlabelled(task, 1);
        let seg = learned::segment_masks(
            &obs,
            &capsules,
            &truth_masks(&synth),
            &LearnedOptions::default(),
            &SegmentOptions::default(),
            &sensors.perception,
        )
        .expect("segment");
        let s = score_of(&synth, &seg.images, &seg.table.label_map());
        for m in &s.objects {
            objects += 1;
            good_objects += (m.iou >= 0.8) as usize;
            assert!(m.iou >= 0.6, "{task}: object {} IoU {:.2}", m.name, m.iou);
            // One object, one name, in both cameras.
            let names: Vec<Option<String>> = (0..obs.views.len())
                .map(|v| dominant(&synth, &seg, &m.name, v))
                .collect();
            assert!(
                names
                    .windows(2)
                    .all(|w| w[0] == w[1] || w[0].is_none() || w[1].is_none()),
                "{task}: {} is {names:?} in the cameras",
                m.name
            );
        }
        for m in &s.parts {
            parts += 1;
            good_parts += (m.iou >= 0.6) as usize;
        }
        // Set-of-Mark names, largest first, each label once.
        for (k, o) in seg.table.objects.iter().enumerate() {
            assert_eq!(o.name, format!("object{}", k + 1));
            for (j, p) in o.parts.iter().enumerate() {
                assert_eq!(p.name, format!("part{}", j + 1));
            }
        }
        let table = copac::sensor::segmentation::SegmentationTable::from_json(&seg.table.to_json());
        assert!(table.is_ok(), "{task}: {table:?}");
    }
    eprintln!("objects {good_objects}/{objects} at IoU 0.8, parts {good_parts}/{parts} at 0.6");
    assert!(
        good_objects * 100 >= objects * 90,
        "{good_objects}/{objects}"
    );
    assert!(good_parts * 100 >= parts * 80, "{good_parts}/{parts}");
}

#[test]
fn masks_of_the_table_and_of_low_score_are_dropped() {
    let (synth, obs, sensors, capsules) = unlabelled("press_button", 2);
    let mut masks = truth_masks(&synth);
    for m in &mut masks {
        let n = m.masks[0].len();
        // The whole image (the table's mask) and a mask of all objects
        // with a low score: each would swallow every object if kept.
        let all_objects: Vec<bool> = (0..n).map(|i| m.masks.iter().any(|k| k[i])).collect();
        m.masks.push(vec![true; n]);
        m.masks.push(all_objects);
        let mut scores = vec![0.9; m.masks.len()];
        *scores.last_mut().unwrap() = 0.2;
        m.scores = Some(scores);
    }
    let seg = learned::segment_masks(
        &obs,
        &capsules,
        &masks,
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &sensors.perception,
    )
    .expect("segment");
    let s = score_of(&synth, &seg.images, &seg.table.label_map());
    let truth_objects = s.objects.len();
    assert!(truth_objects >= 3, "{s:?}");
    assert!(seg.table.objects.len() >= truth_objects, "{:?}", seg.table);
    for m in &s.objects {
        assert!(m.iou >= 0.8, "{} IoU {:.2}", m.name, m.iou);
    }
    // Mismatched sizes are an error, not a panic.
    let mut bad = masks.clone();
    bad[0].masks[0].pop();
    let e = learned::segment_masks(
        &obs,
        &capsules,
        &bad,
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &sensors.perception,
    );
    assert!(e.is_err());
}

#[cfg(not(feature = "onnx"))]
#[test]
fn without_the_feature_onnx_and_sam_are_refused_with_a_clear_error() {
    let e = Segmenter::parse("onnx:model.onnx").unwrap_err();
    assert!(
        e.contains("`onnx` feature") && e.contains("model.onnx"),
        "{e}"
    );
    let e = Segmenter::parse("sam:e.onnx,d.onnx").unwrap_err();
    assert!(
        e.contains("`onnx` feature") && e.contains("sam:e.onnx,d.onnx"),
        "{e}"
    );
    let (_, obs, sensors, capsules) = unlabelled("press_button", 1);
    let model = learned::ModelHandle::new(learned::ModelSpec::Onnx("model.onnx".into()));
    let e = learned::segment(
        &obs,
        &capsules,
        &model,
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &sensors.perception,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--features onnx"), "{e}");
}

#[test]
fn a_depth_hole_inside_a_mask_does_not_cut_it() {
    // Every object of camera 0 loses its depth but for a 4 px rim (depth
    // 0, as a RealSense reports dropouts): more than the geometric path's
    // hole filling (2 passes from the rim) reaches. The masks show the
    // objects whole, so the label images must too.
    let (synth, mut obs, sensors, capsules) = unlabelled("press_button", 1);
    let truth = synth.observation.views[0].labels.clone().expect("truth");
    let w = truth.width as usize;
    let same = |i: usize, dx: i64, dy: i64| {
        let (x, y) = ((i % w) as i64 + dx, (i / w) as i64 + dy);
        x >= 0
            && y >= 0
            && x < w as i64
            && truth.data.get(y as usize * w + x as usize) == Some(&truth.data[i])
    };
    let punched: Vec<usize> = (0..truth.data.len())
        .filter(|&i| truth.data[i] != 0)
        .filter(|&i| {
            (1..=4).all(|d| same(i, d, 0) && same(i, -d, 0) && same(i, 0, d) && same(i, 0, -d))
        })
        .collect();
    assert!(punched.len() > 1000, "{}", punched.len());
    let depth = obs.views[0].depth.as_mut().expect("depth");
    for &i in &punched {
        depth.data[i] = 0.0;
    }
    let seg = learned::segment_masks(
        &obs,
        &capsules,
        &truth_masks(&synth),
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &sensors.perception,
    )
    .expect("segment");
    let found = seg.table.label_map();
    let names = &synth.observation.labels;
    let mut kept = 0;
    for &i in &punched {
        let Some(t) = names.get(truth.data[i]) else {
            continue;
        };
        let expected = dominant(&synth, &seg, &t.object, 0);
        let got = found.get(seg.images[0].data[i]).map(|e| e.object.clone());
        kept += (got.is_some() && got == expected) as usize;
    }
    eprintln!("{kept}/{} punched pixels keep their object", punched.len());
    // Measured 3557/4542, 3401/4542 since flying pixels at depth edges are
    // holes too (issue 20): holes whose row or column has table pixels of
    // the mask on one side only (next to the table contact) stay unlabelled.
    assert!(kept * 100 >= punched.len() * 70, "{kept}/{}", punched.len());
    let s = score_of(&synth, &seg.images, &found);
    for m in &s.objects {
        // Most of camera 0's depth is gone: a lower floor than the others.
        assert!(m.iou >= 0.6, "{} IoU {:.2}", m.name, m.iou);
    }
}

#[cfg(feature = "onnx")]
#[path = "segment_onnx/models.rs"]
mod models;

#[cfg(feature = "onnx")]
#[path = "segment_onnx/yolo_models.rs"]
mod yolo_models;

#[cfg(feature = "onnx")]
#[path = "segment_onnx/sam_models.rs"]
mod sam_models;
