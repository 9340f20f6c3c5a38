//! copac's built-in antipodal grasp sampler over the fused cloud.
//!
//! Seeds are voxels of the object, drawn with a seeded RNG (deterministic
//! per seed) in equal shares per label, so a small part (a stem, a frame)
//! gets as many seeds as a large one. For each seed:
//! 1. approach directions: the inward normal −n, plus samples tilted up to
//!    `max_tilt` around it (one of them exactly top-down when the table is
//!    known and n is within 45° of its normal);
//! 2. for each approach, `rolls` closing directions over a half turn (plus
//!    the seed part's two main principal axes, projected, so the fingers
//!    can close exactly across or along it), and
//!    for each, `depths` (how far the TCP goes beyond the seed), plus, when
//!    the table is known, the depth that leaves the fingertips `table_gap`
//!    above it (see [`skim_depth`]);
//! 3. the points between the open pads give the contact extents along the
//!    closing axis; the hand is centred on them, opened to the object width
//!    plus `finger_clearance` each side (≤ the 8 cm opening);
//! 4. the contacts are the points within 0.6 voxel of the extremes; the pair is
//!    antipodal if both inward contact normals and the contact line lie
//!    within the friction cone (half-angle atan μ) around
//!    the closing axis the pads push along (details, and contacts hidden
//!    from every camera, in [`contact_pair`]);
//! 5. the finger and palm boxes must be free of cloud points and above the
//!    table plane. With a known table, unlabelled cloud points within
//!    `table_band` of it are taken as the table's noisy samples and left to
//!    the plane test, so that thin parts lying flat can be pinched.
//!
//! Score (in [0, 1]) = 0.5 · antipodality (1 − worst cone angle / cone) +
//! 0.25 · clearance (hand-to-cloud gap / margin) + 0.25 · stability (½
//! closeness of the grasp point to the object's centroid, ½ how much the
//! approach points down, so the lift does not fight gravity on the fingers).

use super::candidate::{GraspCandidate, GraspSource};
use super::cloud::{Voxel, VoxelCloud};
use super::hand::{near_floor, PandaHand};
use crate::scene::model::Plane;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use seed::{Context, Scratch, SeedPlan};
use serde::Serialize;

#[path = "sampler_seed.rs"]
mod seed;

/// Sampler parameters. SI units, angles in radians.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SamplerConfig {
    /// Seed voxels drawn on the object.
    pub seeds: usize,
    /// Approach directions per seed (the first is −normal).
    pub approaches_per_seed: usize,
    /// Largest tilt of a sampled approach away from −normal.
    pub max_tilt: f64,
    /// Closing directions per approach, spread over 180°.
    pub rolls: usize,
    /// TCP distances beyond the seed point along the approach, metres.
    pub depths: Vec<f64>,
    /// Coulomb friction coefficient of the finger pads.
    pub friction: f64,
    /// Opening added each side of the object before closing, metres.
    pub finger_clearance: f64,
    /// Penetration below this is noise, not a collision, metres.
    pub collision_tolerance: f64,
    /// Clearance beyond this scores full marks, metres.
    pub clearance_margin: f64,
    /// Gap kept between the fingertips and the table by the extra
    /// table-skimming depth, metres.
    pub table_gap: f64,
    /// With a known table, unlabelled voxels less than this above it are
    /// its noisy samples: the plane stands in for them (the hand must stay
    /// above it), metres. 8 mm is 8σ of a D435's depth noise at 0.6 m; a
    /// lone noisy point makes a voxel of its own, so the band must be wide.
    pub table_band: f64,
    /// RNG seed.
    pub seed: u64,
}

impl Default for SamplerConfig {
    fn default() -> Self {
        SamplerConfig {
            seeds: 96,
            approaches_per_seed: 3,
            max_tilt: 25f64.to_radians(),
            rolls: 6,
            depths: vec![-0.005, 0.0, 0.012, 0.024],
            friction: 0.5,
            finger_clearance: 0.005,
            collision_tolerance: 0.002,
            clearance_margin: 0.01,
            table_gap: 0.002,
            table_band: 0.008,
            seed: 1,
        }
    }
}

/// How many poses the sampler looked at, and why it dropped them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SamplerStats {
    pub seeds: usize,
    pub poses: usize,
    pub empty: usize,
    pub too_wide: usize,
    pub not_antipodal: usize,
    pub colliding: usize,
    pub accepted: usize,
}

/// cos 45°: seeds whose normal is this close to the table normal also get
/// the exact top-down approach (flat parts on a table are pinched from above).
const TOP_DOWN_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// How far a contact normal may lean along the approach axis in a
/// top-down squeeze (see [`contact_pair`]).
const MAX_APPROACH_LEAN: f64 = std::f64::consts::FRAC_PI_3;

/// cos 30°: an approach this close to straight down onto the table is a
/// top-down squeeze.
const TOP_DOWN_SQUEEZE_COS: f64 = 0.866;

/// cos 75°: faces seen more obliquely than this count as unobservable.
const GRAZING_COS: f64 = 0.2588;

/// SplitMix64: small, fast, and stable across platforms and versions.
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A unit vector perpendicular to `a` (unit), and a second completing the basis.
fn basis(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = a.cross(&helper).normalize();
    (e1, a.cross(&e1))
}

/// A neighbour in the approach-aligned frame of one seed: (u, v) across the
/// approach, h along it, relative to the seed.
#[derive(Clone, Copy)]
struct Local {
    u: f64,
    v: f64,
    h: f64,
    index: u32,
}

/// Samples antipodal grasps on the voxels `on_object` accepts.
pub fn sample_grasps(
    cloud: &VoxelCloud,
    on_object: &dyn Fn(&Voxel) -> bool,
    table: Option<&Plane>,
    hand: &PandaHand,
    config: &SamplerConfig,
) -> (Vec<GraspCandidate>, SamplerStats) {
    let mut stats = SamplerStats::default();
    let object: Vec<u32> = (0..cloud.voxels.len() as u32)
        .filter(|&i| on_object(&cloud.voxels[i as usize]))
        .collect();
    if object.is_empty() {
        return (Vec::new(), stats);
    }
    let centroid = Point3::from(
        object
            .iter()
            .map(|&i| cloud.voxels[i as usize].centroid.coords)
            .sum::<Vector3<f64>>()
            / object.len() as f64,
    );
    let radius = object
        .iter()
        .map(|&i| (cloud.voxels[i as usize].centroid - centroid).norm())
        .fold(0.01, f64::max);

    let mut by_label: Vec<(u16, Vec<u32>)> = Vec::new();
    for &i in &object {
        let label = cloud.voxels[i as usize].label;
        match by_label.iter_mut().find(|(l, _)| *l == label) {
            Some((_, v)) => v.push(i),
            None => by_label.push((label, vec![i])),
        }
    }
    // Each labelled part's principal axes (largest first), for rolls that
    // close across or along the part.
    let axes: Vec<(u16, [Vector3<f64>; 2])> = by_label
        .iter()
        .map(|(label, voxels)| (*label, principal_axes(cloud, voxels)))
        .collect();
    let ctx = Context {
        cloud,
        table,
        hand,
        config,
        floor: table.map(|t| (t, config.table_band)),
        axes,
        centroid,
        radius,
    };
    // The random draws, in order (the same sequence as one pass would take).
    let mut rng = SplitMix64::new(config.seed);
    let mut plans = Vec::with_capacity(config.seeds);
    for s in 0..config.seeds {
        let pool = &by_label[s % by_label.len()].1;
        let seed_index = pool[(rng.next_u64() % pool.len() as u64) as usize];
        stats.seeds += 1;
        let Some(normal) = cloud.normal_at(seed_index as usize) else {
            continue;
        };
        let mut approaches = Vec::with_capacity(config.approaches_per_seed.max(1));
        for k in 0..config.approaches_per_seed.max(1) {
            let top_down = table
                .map(|t| t.normal.into_inner())
                .filter(|up| k == 1 && normal.dot(up) > TOP_DOWN_COS);
            let approach = if k == 0 {
                -normal.into_inner()
            } else if let Some(up) = top_down {
                -up
            } else {
                let (e1, e2) = basis(&normal);
                let tilt = config.max_tilt * rng.unit().sqrt();
                let turn = rng.unit() * std::f64::consts::TAU;
                let side = e1 * turn.cos() + e2 * turn.sin();
                -(normal.into_inner() * tilt.cos() + side * tilt.sin())
            };
            approaches.push((approach, rng.unit()));
        }
        plans.push(SeedPlan {
            seed_index,
            approaches,
        });
    }
    // The evaluations are independent: two halves on two threads, joined
    // in seed order, give exactly the sequential result.
    let half = plans.len().div_ceil(2).max(1);
    let (mut out, more) = std::thread::scope(|scope| {
        let workers: Vec<_> = plans
            .chunks(half)
            .map(|chunk| {
                let ctx = &ctx;
                scope.spawn(move || {
                    let mut scratch = Scratch::default();
                    let mut found = (Vec::new(), SamplerStats::default());
                    for plan in chunk {
                        ctx.evaluate_seed(plan, &mut scratch, &mut found.0, &mut found.1);
                    }
                    found
                })
            })
            .collect();
        let mut all = (Vec::new(), SamplerStats::default());
        for w in workers {
            if let Ok((c, s)) = w.join() {
                all.0.extend(c);
                all.1.add(&s);
            }
        }
        all
    });
    stats.add(&more);
    out.shrink_to_fit();
    (out, stats)
}

/// The two largest principal axes of a set of voxels (unit; zero if degenerate).
fn principal_axes(cloud: &VoxelCloud, voxels: &[u32]) -> [Vector3<f64>; 2] {
    let n = voxels.len().max(1) as f64;
    let mean = voxels
        .iter()
        .map(|&i| cloud.voxels[i as usize].centroid.coords)
        .sum::<Vector3<f64>>()
        / n;
    let mut cov = Matrix3::zeros();
    for &i in voxels {
        let d = cloud.voxels[i as usize].centroid.coords - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut order = [0usize, 1, 2];
    order.sort_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
    let axis = |k: usize| {
        let v = eig.eigenvectors.column(order[k]).into_owned();
        if v.iter().all(|x| x.is_finite()) {
            v
        } else {
            Vector3::zeros()
        }
    };
    [axis(0), axis(1)]
}

/// The depth (TCP beyond the seed along the approach) at which the open
/// hand's lowest point is `table_gap` above the table, for approaches that
/// descend (at least 60° towards the table); None otherwise. This is how
/// thin parts lying flat (a spoon handle, a glasses frame) get pinched.
fn skim_depth(
    table: &Plane,
    hand: &PandaHand,
    seed: &Point3<f64>,
    rotation: &UnitQuaternion<f64>,
    config: &SamplerConfig,
) -> Option<f64> {
    let approach = rotation * Vector3::z();
    let descent = -approach.dot(&table.normal);
    if descent < 0.5 {
        return None;
    }
    let at_seed = Isometry3::from_parts(Translation3::from(seed.coords), *rotation);
    let height = hand.height_above(table, &at_seed, hand.max_opening);
    Some((height - config.table_gap) / descent)
}

/// An antipodal contact pair.
struct ContactPair {
    contacts: [Point3<f64>; 2],
    /// Majority label of each contact's voxels.
    labels: [u16; 2],
    /// The worse friction-cone angle among the observed contacts, radians.
    worst_angle: f64,
    /// How many of the two contact faces no camera could see (see below).
    hidden: u8,
}

/// The two contacts (base frame) from the points between the pads
/// (`between`: x, y, z, voxel), if antipodal within `cone`: each inward
/// normal within `cone` of the closing axis (in a top-down squeeze, an
/// inward normal leaning down along the approach by up to 60° is judged by
/// its projection across the approach), and the contact line within `cone`
/// of the closing axis.
///
/// Partial views: the far side of an object faces away from every camera,
/// and a face seen edge-on returns next to no depth, so the extreme points
/// there are silhouette points whose normals say nothing about the face. A
/// contact that fails the cone test counts as *unobservable* when every
/// camera would see its face (outward = ∓closing) from behind or at more
/// than 75° incidence, unless all its points lie on the pads' fingertip or
/// base edge (then the part merely continues past the pads: a cut, not a
/// face); such a contact is judged by the contact line alone,
/// at half the antipodality score (a quarter if both are unobservable).
// One pose's pad geometry; a struct would only rename these arguments.
#[allow(clippy::too_many_arguments)]
fn contact_pair(
    cloud: &VoxelCloud,
    between: &[(f64, f64, f64, u32)],
    y_min: f64,
    y_max: f64,
    closing: &Vector3<f64>,
    approach: &Vector3<f64>,
    up: Option<Vector3<f64>>,
    z_window: (f64, f64),
    cone: f64,
) -> Option<ContactPair> {
    // Points this close to an extreme touch the pad first (centroids of
    // face voxels scatter by well under half a voxel).
    let band = 0.6 * cloud.voxel_size;
    let side = |left: bool| -> Option<(Point3<f64>, Vector3<f64>, u16, bool)> {
        let mut labels: Vec<(u16, usize)> = Vec::new();
        let mut position = Vector3::zeros();
        let mut normal = Vector3::zeros();
        let mut count = 0usize;
        // Does the contact lie only on the pads' fingertip or base edge (the
        // part continues past the window: a cut, not a face)?
        let mut on_window_edge = true;
        for b in between {
            // Only points between the pads (within [y_min, y_max]) touch them.
            let in_band = if left {
                b.1 >= y_min && b.1 <= y_min + band
            } else {
                b.1 <= y_max && b.1 >= y_max - band
            };
            if !in_band {
                continue;
            }
            let voxel = &cloud.voxels[b.3 as usize];
            position += voxel.centroid.coords;
            count += 1;
            on_window_edge &= b.2 < z_window.0 + band || b.2 > z_window.1 - band;
            match labels.iter_mut().find(|l| l.0 == voxel.label) {
                Some(l) => l.1 += 1,
                None => labels.push((voxel.label, 1)),
            }
            if let Some(n) = cloud.normal_at(b.3 as usize) {
                normal += n.into_inner();
            }
        }
        if count == 0 || normal.norm() < 1e-6 {
            return None;
        }
        let label = labels.iter().max_by_key(|l| l.1).map_or(0, |l| l.0);
        Some((
            Point3::from(position / count as f64),
            normal.normalize(),
            label,
            on_window_edge,
        ))
    };
    let (left, left_normal, left_label, left_cut) = side(true)?;
    let (right, right_normal, right_label, right_cut) = side(false)?;
    // Parallel pads push along ±closing: each inward normal must lie in its
    // friction cone around the closing axis, and the contact line too (else
    // the pair twists in the grasp).
    let line = right - left;
    let line_angle = if line.norm() > 1e-4 {
        line.normalize().dot(closing).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    if line_angle > cone {
        return None;
    }
    // A top-down squeeze on a part resting on the table may be judged across
    // the approach: a face leaning up pushes the part down into the table,
    // which backs it, and on a thin part (a 6 mm spoon handle) any normal
    // estimate leans up by 30–45°. The lean is bounded by MAX_APPROACH_LEAN;
    // other approaches use the full 3-D cone.
    let top_down = up.is_some_and(|u| -approach.dot(&u) >= TOP_DOWN_SQUEEZE_COS);
    let cone_angle = |inward: Vector3<f64>, target: Vector3<f64>| {
        let along = inward.dot(approach);
        let judged = if top_down && along > 0.0 && along <= MAX_APPROACH_LEAN.sin() {
            (inward - approach * along).normalize()
        } else {
            inward
        };
        judged.dot(&target).clamp(-1.0, 1.0).acos()
    };
    let angle_left = cone_angle(-left_normal, *closing);
    let angle_right = cone_angle(right_normal, *closing);
    // Seen at more than 75° incidence (or from behind) by every camera: a
    // depth camera returns next to nothing from such a face.
    let unobservable = |contact: &Point3<f64>, outward: &Vector3<f64>| {
        !cloud.origins.is_empty()
            && cloud.origins.iter().all(|o| {
                let to_camera = o - contact;
                to_camera.dot(outward) <= GRAZING_COS * to_camera.norm()
            })
    };
    let left_hidden = angle_left > cone && !left_cut && unobservable(&left, &-closing);
    let right_hidden = angle_right > cone && !right_cut && unobservable(&right, closing);
    let worst_angle = match (left_hidden, right_hidden) {
        (false, false) => angle_left.max(angle_right),
        (true, false) => angle_right,
        (false, true) => angle_left,
        (true, true) => 0.0,
    }
    .max(line_angle);
    let hidden = left_hidden as u8 + right_hidden as u8;
    (worst_angle <= cone).then_some(ContactPair {
        contacts: [left, right],
        labels: [left_label, right_label],
        worst_angle,
        hidden,
    })
}
