//! Perception: an [`Observation`] (calibrated RGB-D views with label
//! images) to the shared [`Scene`], on its own floor above the scene model
//! and the sensor input (recording → sensor → perception → scene).
//!
//! - [`recording`]: a recording or frames in memory, perceived end to end;
//!   [`load`] reads a scene file of any format (YAML, JSON, MCAP).
//! - [`segmenter`], [`segment`], [`learned`]: masks when a recording has
//!   none, geometric or from a model.
//! - [`table`], [`plane`], [`rect`], [`parts`], [`arm`]: the supporting
//!   plane, geometry, part modeling and the arm filter.
//! - [`annotate`]: Set-of-Mark and part annotation images.
//!
//! This file's steps: drop arm pixels ([`arm`]), back-project every labelled
//! pixel into the base frame, fit the table plane by RANSAC over the
//! unlabelled background (never a hard-coded plane), model every part
//! ([`parts`]), give each object voxelised cloud points as collision
//! geometry, and number objects and parts Set-of-Mark style (largest mask
//! first, in the first camera). Bad parts become warnings; inconsistent
//! input (a label with no pixel, mismatched image sizes, no depth) is an
//! error.

pub mod annotate;
pub mod arm;
pub mod learned;
pub mod load;
pub mod parts;
pub mod plane;
pub mod recording;
pub mod rect;
pub mod rng;
pub mod segment;
pub mod segmenter;
pub mod table;

pub use table::fit_table;

use crate::scene::error::SceneError;
use crate::scene::model::{
    CollisionGeometry, GripperState, Object, Part, PartGeometry, RobotState, Scene,
};
use crate::sensor::observation::{CloudPoint, Observation};
use arm::Capsule;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, HashMap};

/// Thresholds of perception; the defaults are the paper's where it has one.
#[derive(Clone, Debug)]
pub struct PerceptionOptions {
    /// Masks smaller than this in their best view are dropped (paper: 200 px).
    pub min_mask_pixels: usize,
    /// Parts with fewer valid depth points are dropped.
    pub min_depth_points: usize,
    /// Min-area-rectangle aspect ratio above which a part is a vector (paper: 3).
    pub vector_aspect: f64,
    /// A part under the aspect rule with this share of its points along one
    /// line (within `surface_threshold`), which pass the rule, is a vector.
    pub vector_line_share: f64,
    /// Fraction of the length each vector end point is pulled in (paper: 5%).
    pub endpoint_pull: f64,
    /// RANSAC inlier distance for surfaces, m (paper: 5 mm).
    pub surface_threshold: f64,
    /// Below this inlier fraction a surface is dropped as non-planar.
    pub surface_min_inlier_ratio: f64,
    pub ransac_iterations: usize,
    /// RANSAC inlier distance for the table, m.
    pub table_threshold: f64,
    /// The table normal must be within this angle of base +z, degrees.
    pub table_max_tilt_deg: f64,
    /// The arm's collision capsules in the base frame at capture time.
    pub arm_capsules: Vec<Capsule>,
    /// Voxel size of objects' collision points, m.
    pub collision_voxel: f64,
    /// Radius each collision point is inflated by, m.
    pub collision_point_radius: f64,
    pub seed: u64,
}

impl Default for PerceptionOptions {
    fn default() -> Self {
        PerceptionOptions {
            min_mask_pixels: 200,
            min_depth_points: 30,
            vector_aspect: 3.0,
            vector_line_share: 0.6,
            endpoint_pull: 0.05,
            surface_threshold: 0.005,
            surface_min_inlier_ratio: 0.5,
            ransac_iterations: 200,
            table_threshold: 0.01,
            table_max_tilt_deg: 30.0,
            arm_capsules: Vec::new(),
            collision_voxel: 0.01,
            collision_point_radius: 0.005,
            seed: 7,
        }
    }
}

/// How one part was modeled, for `copac scene inspect`.
#[derive(Clone, Debug, PartialEq)]
pub struct PartReport {
    pub object: String,
    pub part: String,
    pub label: u16,
    /// Mask pixels over all views (after arm filtering).
    pub pixels: usize,
    /// Valid depth points over all views.
    pub points: usize,
    pub best_view: Option<usize>,
    pub aspect: f64,
    pub inlier_ratio: f64,
    pub geometry: Option<PartGeometry>,
}

/// Perception's result.
#[derive(Clone, Debug)]
pub struct Perceived {
    pub scene: Scene,
    pub parts: Vec<PartReport>,
    pub warnings: Vec<String>,
    /// Pixels removed as robot arm, per view.
    pub arm_pixels: Vec<usize>,
}

/// Pixels and points of one label.
#[derive(Default)]
struct LabelData {
    /// Per view: pixel coordinates.
    pixels: Vec<Vec<(u32, u32)>>,
    points: Vec<Point3<f64>>,
    /// View of each point.
    point_views: Vec<u16>,
    raw_pixels: usize,
}

/// Checks that every view's images match its camera.
pub fn check_views(obs: &Observation) -> Result<(), SceneError> {
    if obs.views.is_empty() {
        return Err(SceneError::NoCameras {
            detail: "the observation has no camera views".into(),
        });
    }
    for v in &obs.views {
        let c = &v.camera;
        let n = c.width as usize * c.height as usize;
        let mismatch = |what: &str, w: u32, h: u32, len: usize| {
            (w != c.width || h != c.height || len != n).then(|| {
                SceneError::invalid(format!(
                    "camera `{}`: {what} is {w}×{h} ({len} values) but the camera is {}×{}",
                    c.name, c.width, c.height
                ))
            })
        };
        if let Some(d) = &v.depth {
            if let Some(e) = mismatch("the depth image", d.width, d.height, d.data.len()) {
                return Err(e);
            }
        }
        if let Some(l) = &v.labels {
            if let Some(e) = mismatch("the label image", l.width, l.height, l.data.len()) {
                return Err(e);
            }
        }
        if let Some(rgb) = &v.rgb {
            if let Some(e) = mismatch(
                "the colour image",
                rgb.width,
                rgb.height,
                rgb.data.len() / 3,
            ) {
                return Err(e);
            }
        }
        if !(c.fx > 0.0 && c.fy > 0.0 && c.fx.is_finite() && c.fy.is_finite()) {
            return Err(SceneError::MissingCalibration {
                camera: c.name.clone(),
                detail: format!(
                    "focal lengths fx = {}, fy = {} are not positive",
                    c.fx, c.fy
                ),
            });
        }
    }
    Ok(())
}

/// Per-view arm masks (empty when no capsules are known).
pub fn arm_masks(obs: &Observation, capsules: &[Capsule]) -> Vec<Option<Vec<bool>>> {
    use rayon::prelude::*;
    obs.views
        .par_iter()
        .map(|v| {
            (!capsules.is_empty()).then(|| {
                arm::render_arm_mask(
                    &v.camera,
                    capsules,
                    v.depth.as_ref().map(|d| d.data.as_slice()),
                )
            })
        })
        .collect()
}

/// The fused labelled cloud of an observation (every valid depth pixel
/// with a label, plus every `background_stride`-th unlabelled one), arm
/// pixels excluded.
pub fn fused_cloud(
    obs: &Observation,
    capsules: &[Capsule],
    background_stride: usize,
) -> Vec<CloudPoint> {
    let masks = arm_masks(obs, capsules);
    let mut out = Vec::new();
    for (vi, v) in obs.views.iter().enumerate() {
        let Some(depth) = &v.depth else { continue };
        let w = v.camera.width as usize;
        for (i, &d) in depth.data.iter().enumerate() {
            if !(d.is_finite() && d > 0.0)
                || masks[vi].as_ref().is_some_and(|m| m.get(i) == Some(&true))
            {
                continue;
            }
            let label = v.label_at(i);
            if label == 0 && i % background_stride.max(1) != 0 {
                continue;
            }
            out.push(CloudPoint {
                position: v.camera.back_project(
                    (i % w) as f64 + 0.5,
                    (i / w) as f64 + 0.5,
                    d as f64,
                ),
                normal: None,
                label,
                view: vi as u16,
            });
        }
    }
    out
}

/// Models the whole scene from an observation.
pub fn model_scene(obs: &Observation, opts: &PerceptionOptions) -> Result<Perceived, SceneError> {
    check_views(obs)?;
    let mut warnings = Vec::new();
    if obs.views.iter().all(|v| v.depth.is_none()) {
        return Err(SceneError::invalid("no camera has a depth image"));
    }
    let masks = arm_masks(obs, &opts.arm_capsules);
    let slot: HashMap<u16, usize> = obs
        .labels
        .entries
        .iter()
        .enumerate()
        .map(|(i, e)| (e.id, i))
        .collect();
    // Dense label → slot + 1 table: the pixel loop's hot lookup.
    let mut slot_of = vec![0u32; 65536];
    for (&id, &k) in &slot {
        slot_of[id as usize] = k as u32 + 1;
    }
    let nviews = obs.views.len();
    let mut data: Vec<LabelData> = (0..obs.labels.entries.len())
        .map(|_| LabelData {
            pixels: vec![Vec::new(); nviews],
            ..Default::default()
        })
        .collect();
    let mut background = Vec::new();
    let mut unknown: BTreeMap<u16, usize> = BTreeMap::new();
    let mut arm_pixels = vec![0; nviews];
    for (vi, v) in obs.views.iter().enumerate() {
        let w = v.camera.width as usize;
        let n = w * v.camera.height as usize;
        let depth = v.depth.as_ref().map(|d| d.data.as_slice());
        for i in 0..n {
            let label = v.labels.as_ref().map_or(0, |l| l.data[i]);
            let d = depth.map_or(f32::NAN, |d| d[i]);
            let valid = d.is_finite() && d > 0.0;
            let s = slot_of[label as usize].checked_sub(1).map(|s| s as usize);
            if let Some(s) = s {
                data[s].raw_pixels += 1;
            } else if label != 0 {
                *unknown.entry(label).or_default() += 1;
            }
            if masks[vi].as_ref().is_some_and(|m| m[i]) {
                arm_pixels[vi] += 1;
                continue;
            }
            let (x, y) = ((i % w) as u32, (i / w) as u32);
            let point = || {
                v.camera
                    .back_project(x as f64 + 0.5, y as f64 + 0.5, d as f64)
            };
            match s {
                Some(s) => {
                    data[s].pixels[vi].push((x, y));
                    if valid {
                        data[s].points.push(point());
                        data[s].point_views.push(vi as u16);
                    }
                }
                None if label == 0 && valid && (x % 4 == 0) && (y % 4 == 0) => {
                    background.push(point())
                }
                None => {}
            }
        }
    }
    for (id, count) in &unknown {
        warnings.push(format!(
            "label {id} ({count} px) is not in the label table; ignored"
        ));
    }
    for (e, d) in obs.labels.entries.iter().zip(&data) {
        if d.raw_pixels == 0 {
            let what = match &e.part {
                Some(p) => format!("{}.{p}", e.object),
                None => e.object.clone(),
            };
            return Err(SceneError::EmptyMask { id: e.id, what });
        }
    }
    for (vi, &n) in arm_pixels.iter().enumerate() {
        if n > 0 {
            warnings.push(format!(
                "camera `{}`: {n} px covered by the robot arm removed from masks and cloud",
                obs.views[vi].camera.name
            ));
        }
    }
    let table = fit_table(&background, opts)?;
    // Points far below the table are depth noise, not objects.
    let below = |p: &Point3<f64>| (p - table.point).dot(&table.normal) < -opts.table_threshold;
    for d in &mut data {
        let keep: Vec<bool> = d.points.iter().map(|p| !below(p)).collect();
        let mut k = keep.iter();
        d.points.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        d.point_views.retain(|_| *k.next().unwrap_or(&true));
    }
    let camera_centers: Vec<Point3<f64>> = obs
        .views
        .iter()
        .map(|v| Point3::from(v.camera.base_from_camera.translation.vector))
        .collect();

    let mut reports = Vec::new();
    let mut objects: Vec<Object> = Vec::new();
    for (e, d) in obs.labels.entries.iter().zip(&data) {
        let oi = match objects.iter().position(|o| o.name == e.object) {
            Some(i) => i,
            None => {
                objects.push(Object {
                    name: e.object.clone(),
                    mark: None,
                    parts: Vec::new(),
                    collision: Vec::new(),
                });
                objects.len() - 1
            }
        };
        let Some(part_name) = &e.part else { continue };
        let full = format!("{}.{part_name}", e.object);
        let best = (0..nviews)
            .max_by_key(|&vi| d.pixels[vi].len())
            .filter(|&vi| !d.pixels[vi].is_empty());
        let pixels: usize = d.pixels.iter().map(Vec::len).sum();
        let mut report = PartReport {
            object: e.object.clone(),
            part: part_name.clone(),
            label: e.id,
            pixels,
            points: d.points.len(),
            best_view: best,
            aspect: 0.0,
            inlier_ratio: 0.0,
            geometry: None,
        };
        let Some(bv) = best else {
            warnings.push(format!(
                "part {full}: its whole mask lies on the robot arm; dropped"
            ));
            reports.push(report);
            continue;
        };
        let model = parts::model_part(
            &parts::PartInput {
                name: &full,
                pixels: &d.pixels[bv],
                points: &d.points,
                point_views: &d.point_views,
                camera_centers: &camera_centers,
                best_view: bv,
            },
            opts,
        );
        warnings.extend(model.warnings);
        report.aspect = model.aspect;
        report.inlier_ratio = model.inlier_ratio;
        report.geometry = model.geometry.clone();
        if let Some(geometry) = model.geometry {
            objects[oi].parts.push(Part {
                name: part_name.clone(),
                mark: None,
                geometry,
            });
        }
        reports.push(report);
    }
    for o in &mut objects {
        let pts: Vec<Point3<f64>> = obs
            .labels
            .ids_of_object(&o.name)
            .filter_map(|id| slot.get(&id))
            .flat_map(|&s| data[s].points.iter().copied())
            .collect();
        let points = voxel_downsample(&pts, opts.collision_voxel);
        if !points.is_empty() {
            o.collision.push(CollisionGeometry::Points {
                points,
                radius: opts.collision_point_radius,
            });
        }
    }
    assign_marks(&mut objects, obs, &data, &slot);
    let tcp = obs.tcp.unwrap_or_else(|| {
        warnings.push(
            "no TCP pose recorded (no panda_hand_tcp or panda_hand transform on /tf); assuming the Panda ready pose"
                .into(),
        );
        ready_tcp()
    });
    let scene = Scene {
        frame: obs.frame.clone(),
        table,
        objects,
        robot: RobotState {
            tcp,
            gripper: GripperState::Open,
            joints: obs.joints.clone(),
        },
        held: None,
    };
    Ok(Perceived {
        scene,
        parts: reports,
        warnings,
        arm_pixels,
    })
}

/// The Panda TCP at the ready pose q = (0, −π/4, 0, −3π/4, 0, π/2, π/4):
/// 0.307 m forward, 0.487 m up, pointing down.
pub fn ready_tcp() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.307, 0.0, 0.4869),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// One point per occupied voxel (the mean of its points), in voxel order.
/// Voxel indices are packed 21 bits per axis (±10 km at 1 cm voxels).
pub fn voxel_downsample(points: &[Point3<f64>], voxel: f64) -> Vec<Point3<f64>> {
    let axis =
        |v: f64| (((v / voxel).floor() as i64).clamp(-(1 << 20), (1 << 20) - 1) + (1 << 20)) as u64;
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| ((axis(p.x) << 42) | (axis(p.y) << 21) | axis(p.z), i as u32))
        .collect();
    keyed.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i;
        let mut sum = Vector3::zeros();
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            sum += points[keyed[j].1 as usize].coords;
            j += 1;
        }
        out.push(Point3::from(sum / (j - i) as f64));
        i = j;
    }
    out
}

/// Set-of-Mark numbers: objects and (separately) parts, largest mask in
/// the first camera first, ties by total area, then by name.
fn assign_marks(
    objects: &mut [Object],
    obs: &Observation,
    data: &[LabelData],
    slot: &HashMap<u16, usize>,
) {
    let area = |ids: &mut dyn Iterator<Item = u16>| {
        let mut first = 0usize;
        let mut total = 0usize;
        for id in ids {
            if let Some(&s) = slot.get(&id) {
                first += data[s].pixels.first().map_or(0, Vec::len);
                total += data[s].pixels.iter().map(Vec::len).sum::<usize>();
            }
        }
        (first, total)
    };
    let mut order: Vec<(usize, (usize, usize))> = objects
        .iter()
        .enumerate()
        .map(|(i, o)| (i, area(&mut obs.labels.ids_of_object(&o.name))))
        .collect();
    order.sort_by(|a, b| {
        b.1.cmp(&a.1)
            .then(objects[a.0].name.cmp(&objects[b.0].name))
    });
    for (k, (i, _)) in order.iter().enumerate() {
        objects[*i].mark = Some(k as u32 + 1);
    }
    let mut parts: Vec<(usize, usize, (usize, usize))> = Vec::new();
    for (oi, o) in objects.iter().enumerate() {
        for (pi, p) in o.parts.iter().enumerate() {
            let id = obs.labels.id_of(&o.name, &p.name);
            parts.push((oi, pi, area(&mut id.into_iter())));
        }
    }
    parts.sort_by(|a, b| b.2.cmp(&a.2));
    for (k, (oi, pi, _)) in parts.iter().enumerate() {
        objects[*oi].parts[*pi].mark = Some(k as u32 + 1);
    }
}
