//! `copac bench real DIR`: the geometric segmenter on real RGB-D frames,
//! scored against object boxes drawn by hand.
//!
//! A folder holds frames as `NAME-color.png` + `NAME-depth.png` (16-bit
//! millimetres), one intrinsics file for all (`camera_params.json`,
//! `intrinsics.json`, `camera_info.json` or `.yaml`), optionally
//! `NAME-pose.json` (the camera in the base frame; without it the base
//! frame is made from the table), and `boxes.json`: per frame, each drawn
//! object's pixel box `[x0, y0, x1, y1]` (format `boxes/1`).
//!
//! Scoring, per frame ([`score_frame`]): a drawn object is *found* when a
//! predicted object's pixel box has IoU ≥ 0.5 with it, one to one (greedy,
//! highest IoU first). A predicted object is a *merge* when its box covers
//! (≥ 70% of the area of) two or more drawn boxes not found by another
//! prediction, and *spurious* when it is neither a match nor a merge
//! (bare table, floor, wall, a mount). The folder's frames are never
//! copied anywhere; only the annotated images the CLI writes are derived.

use crate::perception::segment::{self, SegmentOptions, Segmented};
use crate::perception::{self, table, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::sensor::observation::{LabelMap, Observation};
use crate::sensor::rgbd;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// IoU a predicted box must reach with a drawn one.
pub const MATCH_IOU: f64 = 0.5;
/// Share of a drawn box a prediction must cover to be counted as holding it.
pub const COVER_SHARE: f64 = 0.7;

/// A pixel box `[x0, y0, x1, y1]` (x1, y1 exclusive).
pub type PixelBox = [f64; 4];

/// One frame of a folder.
#[derive(Clone, Debug)]
pub struct FrameFiles {
    pub name: String,
    pub color: PathBuf,
    pub depth: PathBuf,
    pub pose: Option<PathBuf>,
}

/// A folder of frames with its intrinsics and drawn boxes.
#[derive(Clone, Debug)]
pub struct Folder {
    pub frames: Vec<FrameFiles>,
    pub intrinsics: rgbd::Intrinsics,
    /// Frame name → (object name → box); empty without `boxes.json`.
    pub boxes: BTreeMap<String, BTreeMap<String, PixelBox>>,
}

const INTRINSICS_FILES: &[&str] = &[
    "camera_params.json",
    "intrinsics.json",
    "camera_info.json",
    "camera_info.yaml",
    "intrinsics.yaml",
];

fn bad(path: &Path, what: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(format!("{}: {what}", path.display()))
}

/// Finds the frames, intrinsics and boxes of `dir`.
pub fn read_folder(dir: &Path) -> Result<Folder, SceneError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| bad(dir, format!("cannot read the folder: {e}")))?;
    let mut frames = Vec::new();
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(name) = file.strip_suffix("-color.png") else {
            continue;
        };
        let depth = dir.join(format!("{name}-depth.png"));
        if !depth.is_file() {
            return Err(bad(
                &depth,
                "missing: every NAME-color.png needs its NAME-depth.png",
            ));
        }
        let pose = dir.join(format!("{name}-pose.json"));
        frames.push(FrameFiles {
            name: name.to_string(),
            color: entry.path(),
            depth,
            pose: pose.is_file().then_some(pose),
        });
    }
    frames.sort_by(|a, b| a.name.cmp(&b.name));
    if frames.is_empty() {
        return Err(bad(
            dir,
            "no frames: expected NAME-color.png + NAME-depth.png pairs",
        ));
    }
    let intrinsics_path = INTRINSICS_FILES
        .iter()
        .map(|f| dir.join(f))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            bad(
                dir,
                format!(
                    "no intrinsics file (one of {})",
                    INTRINSICS_FILES.join(", ")
                ),
            )
        })?;
    let text = std::fs::read_to_string(&intrinsics_path)
        .map_err(|e| bad(&intrinsics_path, format!("cannot read: {e}")))?;
    let intrinsics = rgbd::parse_intrinsics(&text).map_err(|e| bad(&intrinsics_path, e))?;
    let boxes_path = dir.join("boxes.json");
    let boxes = if boxes_path.is_file() {
        read_boxes(&boxes_path)?
    } else {
        BTreeMap::new()
    };
    Ok(Folder {
        frames,
        intrinsics,
        boxes,
    })
}

fn read_boxes(path: &Path) -> Result<BTreeMap<String, BTreeMap<String, PixelBox>>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
    let doc: Value =
        serde_json::from_str(&text).map_err(|e| bad(path, format!("not JSON: {e}")))?;
    let frames = doc
        .get("frames")
        .and_then(Value::as_object)
        .ok_or_else(|| {
            bad(
                path,
                "expected an object `frames`: {frame: {object: [x0, y0, x1, y1]}}",
            )
        })?;
    let mut out = BTreeMap::new();
    for (frame, objects) in frames {
        let objects = objects.as_object().ok_or_else(|| {
            bad(
                path,
                format!("frame `{frame}`: expected an object of boxes"),
            )
        })?;
        let mut boxes = BTreeMap::new();
        for (name, b) in objects {
            let v: Option<Vec<f64>> = b
                .as_array()
                .map(|a| a.iter().filter_map(Value::as_f64).collect());
            match v {
                Some(v) if v.len() == 4 && v[2] > v[0] && v[3] > v[1] => {
                    boxes.insert(name.clone(), [v[0], v[1], v[2], v[3]]);
                }
                _ => {
                    return Err(bad(
                        path,
                        format!("frame `{frame}`, object `{name}`: a box is [x0, y0, x1, y1] with x1 > x0, y1 > y0"),
                    ))
                }
            }
        }
        out.insert(frame.clone(), boxes);
    }
    Ok(out)
}

/// A frame read into an observation (base frame from the table when the
/// frame has no pose file).
pub fn observe(folder: &Folder, frame: &FrameFiles) -> Result<Observation, SceneError> {
    let f = rgbd::read_frame(&frame.color, &frame.depth, 0.001, folder.intrinsics)?;
    let pose = match &frame.pose {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| bad(p, format!("cannot read: {e}")))?;
            rgbd::parse_pose(&text).map_err(|e| bad(p, e))?
        }
        None => table::camera_pose_from_table(&f).map_err(|e| bad(&frame.color, e))?,
    };
    Ok(Observation {
        frame: "panda_link0".into(),
        views: vec![f.view("/camera/camera/color/image_raw", pose)],
        labels: LabelMap::default(),
        joints: None,
        tcp: None,
    })
}

/// Pixel box of every predicted object in view 0, by object name.
pub fn predicted_boxes(seg: &Segmented) -> Vec<(String, PixelBox)> {
    let Some(img) = seg.images.first() else {
        return Vec::new();
    };
    let map = seg.table.label_map();
    let w = img.width as usize;
    let mut boxes: BTreeMap<String, PixelBox> = BTreeMap::new();
    let object_of: BTreeMap<u16, &str> = map
        .entries
        .iter()
        .map(|e| (e.id, e.object.as_str()))
        .collect();
    for (i, &l) in img.data.iter().enumerate() {
        let Some(&name) = object_of.get(&l) else {
            continue;
        };
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        let b = boxes
            .entry(name.to_string())
            .or_insert([x, y, x + 1.0, y + 1.0]);
        b[0] = b[0].min(x);
        b[1] = b[1].min(y);
        b[2] = b[2].max(x + 1.0);
        b[3] = b[3].max(y + 1.0);
    }
    boxes.into_iter().collect()
}

fn area(b: &PixelBox) -> f64 {
    (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0)
}

fn intersection(a: &PixelBox, b: &PixelBox) -> f64 {
    area(&[
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ])
}

/// Intersection over union of two boxes.
pub fn iou(a: &PixelBox, b: &PixelBox) -> f64 {
    let i = intersection(a, b);
    let u = area(a) + area(b) - i;
    if u > 0.0 {
        i / u
    } else {
        0.0
    }
}

/// A frame's score against its drawn boxes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameScore {
    pub drawn: usize,
    pub predicted: usize,
    /// (drawn name, predicted name, IoU).
    pub found: Vec<(String, String, f64)>,
    /// Predicted name → the drawn objects it holds.
    pub merges: Vec<(String, Vec<String>)>,
    pub spurious: Vec<String>,
    /// Drawn objects not found.
    pub missed: Vec<String>,
}

/// Scores predictions against drawn boxes (see the module docs).
pub fn score_frame(
    drawn: &BTreeMap<String, PixelBox>,
    predicted: &[(String, PixelBox)],
) -> FrameScore {
    let mut pairs: Vec<(f64, &String, &String)> = Vec::new();
    for (dn, db) in drawn {
        for (pn, pb) in predicted {
            let v = iou(db, pb);
            if v >= MATCH_IOU {
                pairs.push((v, dn, pn));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)).then(a.2.cmp(b.2)));
    let mut found = Vec::new();
    let (mut drawn_done, mut pred_done) = (Vec::<&String>::new(), Vec::<&String>::new());
    for (v, dn, pn) in pairs {
        if !drawn_done.contains(&dn) && !pred_done.contains(&pn) {
            drawn_done.push(dn);
            pred_done.push(pn);
            found.push((dn.clone(), pn.clone(), v));
        }
    }
    let matched_to = |dn: &String| found.iter().find(|f| &f.0 == dn).map(|f| f.1.clone());
    let mut merges = Vec::new();
    let mut spurious = Vec::new();
    for (pn, pb) in predicted {
        let held: Vec<String> = drawn
            .iter()
            .filter(|(dn, db)| {
                intersection(pb, db) >= COVER_SHARE * area(db)
                    && matched_to(dn).is_none_or(|m| &m == pn)
            })
            .map(|(dn, _)| dn.clone())
            .collect();
        if held.len() >= 2 {
            merges.push((pn.clone(), held));
        } else if !pred_done.contains(&pn) {
            spurious.push(pn.clone());
        }
    }
    let missed = drawn
        .keys()
        .filter(|d| !drawn_done.contains(d))
        .cloned()
        .collect();
    FrameScore {
        drawn: drawn.len(),
        predicted: predicted.len(),
        found,
        merges,
        spurious,
        missed,
    }
}

/// One frame segmented, perceived and scored.
pub struct FrameResult {
    pub name: String,
    pub observation: Observation,
    pub segmented: Segmented,
    pub perceived: perception::Perceived,
    pub score: Option<FrameScore>,
}

/// Segments one frame geometrically and scores it when boxes are drawn.
pub fn run_frame(
    folder: &Folder,
    frame: &FrameFiles,
    opts: &SegmentOptions,
) -> Result<FrameResult, SceneError> {
    let mut obs = observe(folder, frame)?;
    let popts = PerceptionOptions::default();
    let seg = segment::segment(&obs, &[], opts, &popts)?;
    segment::apply(&mut obs, &seg);
    let perceived = perception::model_scene(&obs, &popts)?;
    let score = folder
        .boxes
        .get(&frame.name)
        .map(|drawn| score_frame(drawn, &predicted_boxes(&seg)));
    Ok(FrameResult {
        name: frame.name.clone(),
        observation: obs,
        segmented: seg,
        perceived,
        score,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(list: &[(&str, PixelBox)]) -> BTreeMap<String, PixelBox> {
        list.iter().map(|(n, b)| (n.to_string(), *b)).collect()
    }

    #[test]
    fn found_merged_and_spurious_are_told_apart() {
        let drawn = boxes(&[
            ("mug", [0.0, 0.0, 10.0, 10.0]),
            ("can", [20.0, 0.0, 30.0, 10.0]),
            ("bowl", [40.0, 0.0, 50.0, 10.0]),
            ("box", [60.0, 0.0, 70.0, 10.0]),
        ]);
        let predicted = vec![
            ("object1".to_string(), [1.0, 0.0, 10.0, 10.0]), // mug, IoU 0.9
            ("object2".to_string(), [20.0, 0.0, 50.0, 10.0]), // can + bowl
            ("object3".to_string(), [90.0, 0.0, 99.0, 9.0]), // nothing
        ];
        let s = score_frame(&drawn, &predicted);
        assert_eq!(s.found.len(), 1);
        assert_eq!(s.found[0].0, "mug");
        assert!((s.found[0].2 - 0.9).abs() < 1e-12);
        assert_eq!(
            s.merges,
            vec![("object2".into(), vec!["bowl".into(), "can".into()])]
        );
        assert_eq!(s.spurious, vec!["object3".to_string()]);
        assert_eq!(s.missed, vec!["bowl", "box", "can"]);
    }

    #[test]
    fn an_object_in_a_bowl_found_apart_is_no_merge() {
        let drawn = boxes(&[
            ("bowl", [0.0, 0.0, 40.0, 30.0]),
            ("can", [10.0, 5.0, 20.0, 25.0]),
        ]);
        let predicted = vec![
            ("object1".to_string(), [0.0, 0.0, 40.0, 30.0]),
            ("object2".to_string(), [10.0, 5.0, 20.0, 24.0]),
        ];
        let s = score_frame(&drawn, &predicted);
        assert_eq!(s.found.len(), 2);
        assert!(s.merges.is_empty() && s.spurious.is_empty(), "{s:?}");
    }
}
