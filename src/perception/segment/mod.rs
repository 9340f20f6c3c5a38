//! Built-in segmentation: objects and part proposals from a plain RGB-D
//! recording, for when it carries no label topic.
//!
//! The stages work on the fused cloud of all cameras and project the
//! result back into each image, so every camera's masks agree:
//!
//! 1. [`foreground`]: drop the robot arm's pixels, fit the table plane by
//!    RANSAC, keep what stands on it.
//! 2. [`voxels`]: a voxel grid over the kept points in the table frame, with
//!    colour and a normal per voxel.
//! 3. [`objects`]: Euclidean clustering, split where colour and normal say
//!    two objects touch.
//! 4. [`parts`]: region growing on normals and colour inside each object,
//!    split at concavities and steps; [`boundaries`] joins regions again
//!    across boundaries that are no real edge, [`thin`] splits off long
//!    thin limbs (the aspect rule), [`bars`] joins a bar's pieces again,
//!    then [`rims`] makes a round opening's rim a part of its own, down
//!    to the points at the rim's face.
//! 5. [`masks`]: label images per camera and the label table, numbered
//!    Set-of-Mark style (largest first): `object1`, `object1.part2`, ….
//!
//! The output is the same as a recorded segmentation (label images plus a
//! [`SegmentationTable`]), so perception decides surface or vector with the
//! paper's aspect rule and everything after it sees no difference.
//! [`score`] compares proposals with ground truth for the benchmark only.

pub mod bars;
pub mod boundaries;
pub mod contraction;
pub mod disjoint;
pub mod extent;
pub mod foreground;
pub mod grounded;
pub mod halo;
mod held;
mod joins;
pub mod masks;
mod necks;
pub mod neighbourhood;
#[cfg(test)]
mod noisy_surfaces;
pub mod objects;
pub mod parts;
pub mod rims;
pub mod score;
pub mod table_map;
#[cfg(test)]
mod test_surfaces;
pub mod thin;
pub mod voxels;

use crate::perception::{arm::Capsule, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::sensor::camera::LabelImage;
use crate::sensor::observation::Observation;
use crate::sensor::segmentation::SegmentationTable;
use std::time::Instant;

/// Thresholds of the geometric segmenter (SI: metres, radians).
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentOptions {
    /// Voxel edge, m.
    pub voxel: f64,
    /// Voxels with fewer points are noise.
    pub min_voxel_points: u32,
    /// The points of such a voxel still take the label of the nearest
    /// kept voxel whose centroid lies within this reach, so masks keep
    /// thinly sampled rims and limbs (0: off), m.
    pub sparse_reach: f64,
    /// A point counts as standing on the table above this height, m …
    pub min_height: f64,
    /// … or above this many σ of depth noise at its depth, if higher.
    pub noise_sigmas: f64,
    /// A pixel also stands on the table when most of its 3×3 neighbours
    /// are higher than this, m …
    pub vote_height: f64,
    /// … or than this many σ of depth noise, if higher.
    pub vote_sigmas: f64,
    /// Points higher than this above the table are ignored, m.
    pub max_height: f64,
    /// A pixel with neighbours both nearer and farther than this share of
    /// its depth is a flying pixel at a depth edge and counts as a hole.
    pub flying_jump: f64,
    /// A piece of the table's colour whose median height over the table's
    /// local height is lower than this is table (depth noise, a rim, a
    /// stereo halo beside a tall object), m.
    pub flat_height: f64,
    /// Depth halos ([`halo`]): the table grows into what stands on it for
    /// at most this many pixels while it keeps its colour (0: off).
    pub halo_pixels: usize,
    /// A halo pixel's chromaticity lies within this share of the table
    /// map's colour tolerance there (1: what counts as the table's colour).
    pub halo_colour: f64,
    /// A halo pixel's brightness lies within this many robust spreads of
    /// the table's (`halo_brightness_floor` at least).
    pub halo_sigmas: f64,
    /// Smallest |ln brightness ratio| to the table's median that a halo
    /// pixel may have whatever the table's spread.
    pub halo_brightness_floor: f64,
    /// A measured pixel too low to be kept is kept after all when it is
    /// reached from a kept pixel through pixels higher than the table's
    /// local height whose colour is at least this far from the table's (in
    /// units of the table map's colour tolerance; 0: off).
    pub grow_colour: f64,
    /// Split touching objects at colour + normal + concave boundaries.
    pub split_touching: bool,
    /// Chromaticity distance that counts as a colour change between objects.
    pub object_chroma: f64,
    /// |ln brightness ratio| that counts as a colour change between objects.
    pub object_brightness: f64,
    /// Normal turn at a boundary between two objects, rad.
    pub object_split_angle: f64,
    /// Share of the contacts between two touching pieces that must fold in
    /// for them to be two objects.
    pub object_split_share: f64,
    /// A piece whose lowest voxel is lower than this stands on the table, m.
    pub support_height: f64,
    /// Two touching pieces of different colour that both stand on the
    /// table, this tall or taller, are two objects side by side (a can
    /// beside a bowl), m.
    pub standing_height: f64,
    /// Share of their contacts that must be a concave crease as well (0:
    /// none; real normals are too noisy to find the crease reliably).
    pub standing_crease_share: f64,
    /// A face within this angle of vertical can carry another object, rad.
    pub support_angle: f64,
    /// Weight of an "apart" between touching pieces against their joins,
    /// per contact: clusters join while their contacts outweigh this many
    /// times their contacts found apart (0: a third piece touching both
    /// joins any two pieces; very large: "apart" is never overruled).
    pub apart_weight: f64,
    /// A piece this tall from its lowest to its highest voxel stands on the
    /// table even where its foot is hidden (0: off), m.
    pub tall_span: f64,
    /// A voxel of the table's colour lower than this over the table is
    /// unsure of its colour: it joins the piece closest in colour but links
    /// none (0: off), m.
    pub table_level: f64,
    /// A colour piece is cut where its voxel graph narrows to a neck of
    /// lower conductance than this, between two sides of different colour
    /// that stand or lie on the table (0: off; [`necks`]).
    pub neck_conductance: f64,
    /// Tolerance of the concavity test (unit-length form).
    pub concave_tolerance: f64,
    /// A fragment closer than this through empty space to another cluster
    /// joins it, m.
    pub object_gap: f64,
    /// Clusters with less surface than this are fragments, which bridge
    /// gaps; larger ones never do, m² (`fragment_area_cm2`).
    pub fragment_area: f64,
    /// Clusters with fewer voxels are noise.
    pub min_object_voxels: usize,
    /// Largest chromaticity distance inside one part.
    pub part_chroma: f64,
    /// Largest |ln brightness ratio| between neighbours inside one part.
    pub part_brightness: f64,
    /// Surface variation under which a voxel is flat.
    pub flat_curvature: f64,
    /// Largest normal turn between neighbours of a smooth part, rad.
    pub smooth_angle: f64,
    /// Largest offset of a neighbour from a voxel's tangent plane inside a
    /// smooth part, m.
    pub step_offset: f64,
    /// Largest normal turn between neighbours of a curved part (rods), rad.
    pub curved_angle: f64,
    /// Concave folds sharper than this split curved parts, rad.
    pub concave_angle: f64,
    /// Waves of growth from flat seeds into curved voxels.
    pub grow_waves: usize,
    /// Regions with less surface merge into a neighbour, m²
    /// (`min_part_area_cm2`; a surface voxel holds about one voxel face).
    pub min_part_area: f64,
    /// Regions with less surface than this join a neighbour across a
    /// colour change when the boundary is no crease, step or concave fold
    /// (print and texture on one face), m² (`texture_area_cm2`).
    pub texture_area: f64,
    /// Join touching regions across boundaries that are no real edge
    /// ([`boundaries`]).
    pub merge_boundaries: bool,
    /// Radius of the one-sided normal fit along a boundary, m.
    pub boundary_support: f64,
    /// Median normal turn across a boundary under which it is no crease, rad.
    pub boundary_angle: f64,
    /// A boundary is a step when its median offset off the tangent planes
    /// exceeds this many RMS residuals of the one-sided fits (or
    /// `step_offset`, if larger).
    pub boundary_noise_sigmas: f64,
    /// Merge planar regions of one object, colour and plane.
    pub merge_coplanar: bool,
    /// Largest angle between the normals of coplanar regions, rad.
    pub coplanar_angle: f64,
    /// Largest offset between, and thickness of, coplanar regions, m.
    pub coplanar_distance: f64,
    /// Limbs narrower than a disc of this radius split off a part, m …
    pub thin_radius: f64,
    /// … when their footprint is longer than this many times its width …
    pub thin_aspect: f64,
    /// … and under this share of their cells touch the rest of the part.
    pub thin_contact: f64,
    /// Join two side-by-side strips of one bar ([`bars`]).
    pub merge_bars: bool,
    /// Largest angle between the axes of two strips of one bar, rad.
    pub bar_angle: f64,
    /// Share of the shorter strip's length the two must lie side by side.
    pub bar_overlap: f64,
    /// Make an object's round rim a part of its own ([`rims`]).
    pub split_rims: bool,
    /// Depth of an object's top layer searched for a rim, m.
    pub rim_band: f64,
    /// Smallest rim radius, m.
    pub rim_radius: f64,
    /// Largest distance of a rim voxel from the fitted circle, m.
    pub rim_width: f64,
    /// Largest distance of a rim's point from its face's height (depth
    /// noise), m.
    pub rim_depth: f64,
    /// Regions under this many pixels in their best camera are no part
    /// of their own (perception's minimum mask).
    pub min_part_pixels: usize,
    /// Passes of depth-hole filling at mask borders.
    pub fill_passes: usize,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            voxel: 0.005,
            min_voxel_points: 3,
            sparse_reach: 0.0075,
            min_height: 0.0035,
            noise_sigmas: 2.5,
            vote_height: 0.002,
            vote_sigmas: 1.5,
            max_height: 0.6,
            flying_jump: 0.012,
            flat_height: 0.012,
            halo_pixels: 24,
            halo_colour: 0.5,
            halo_sigmas: 3.0,
            halo_brightness_floor: 0.15,
            grow_colour: 0.7,
            split_touching: true,
            object_chroma: 0.1,
            object_brightness: 0.5,
            object_split_angle: 50f64.to_radians(),
            object_split_share: 0.5,
            support_height: 0.010,
            support_angle: 45f64.to_radians(),
            standing_height: 0.04,
            standing_crease_share: 0.0,
            apart_weight: 3.0,
            tall_span: 0.15,
            table_level: 0.003,
            neck_conductance: 0.009,
            concave_tolerance: 0.1,
            object_gap: 0.025,
            fragment_area: 0.002,
            min_object_voxels: 40,
            part_chroma: 0.05,
            part_brightness: 0.25,
            flat_curvature: 0.0075,
            smooth_angle: 15f64.to_radians(),
            step_offset: 0.0025,
            curved_angle: 30f64.to_radians(),
            concave_angle: 25f64.to_radians(),
            grow_waves: 1000,
            min_part_area: 2e-4,
            texture_area: 15e-4,
            merge_boundaries: true,
            boundary_support: 0.010,
            boundary_angle: 40f64.to_radians(),
            boundary_noise_sigmas: 2.0,
            merge_coplanar: true,
            coplanar_angle: 10f64.to_radians(),
            coplanar_distance: 0.004,
            thin_radius: 0.015,
            thin_aspect: 3.0,
            thin_contact: 0.3,
            merge_bars: true,
            bar_angle: 15f64.to_radians(),
            bar_overlap: 0.5,
            split_rims: true,
            rim_band: 0.005,
            rim_radius: 0.015,
            rim_width: 0.0075,
            rim_depth: 0.008,
            min_part_pixels: PerceptionOptions::default().min_mask_pixels,
            fill_passes: 2,
        }
    }
}

impl SegmentOptions {
    /// Largest (chromaticity, |ln brightness ratio|) difference inside a part.
    pub fn colour_limit(&self) -> (f64, f64) {
        (self.part_chroma, self.part_brightness)
    }

    /// Voxels of `voxel` edge that hold `area` of surface (at least one).
    pub fn voxels_for_area(area: f64, voxel: f64) -> usize {
        ((area / (voxel * voxel)).round() as usize).max(1)
    }

    /// Smallest part region in voxels of `voxel` edge.
    pub fn min_part_voxels(&self, voxel: f64) -> usize {
        Self::voxels_for_area(self.min_part_area, voxel)
    }

    /// Sets one threshold from `NAME=VALUE` text, the unit in the name
    /// (`voxel_mm=4`, `smooth_angle_deg=25`, `split_touching=false`).
    pub fn set(&mut self, assignment: &str) -> Result<(), String> {
        let (name, value) = assignment
            .split_once('=')
            .ok_or_else(|| format!("`{assignment}`: expected NAME=VALUE"))?;
        let (name, value) = (name.trim(), value.trim());
        let flag = |value: &str| {
            value
                .parse::<bool>()
                .map_err(|_| format!("{name}: `{value}` is not true or false"))
        };
        match name {
            "split_touching" => return Ok(self.split_touching = flag(value)?),
            "merge_coplanar" => return Ok(self.merge_coplanar = flag(value)?),
            "merge_bars" => return Ok(self.merge_bars = flag(value)?),
            "merge_boundaries" => return Ok(self.merge_boundaries = flag(value)?),
            "split_rims" => return Ok(self.split_rims = flag(value)?),
            _ => {}
        }
        let v: f64 = value
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| format!("{name}: `{value}` is not a non-negative number"))?;
        let count = v.round() as usize;
        match name {
            "voxel_mm" if v > 0.0 => self.voxel = v / 1000.0,
            "min_voxel_points" => self.min_voxel_points = count as u32,
            "sparse_reach_mm" => self.sparse_reach = v / 1000.0,
            "min_height_mm" => self.min_height = v / 1000.0,
            "noise_sigmas" => self.noise_sigmas = v,
            "max_height_mm" => self.max_height = v / 1000.0,
            "flying_jump" => self.flying_jump = v,
            "flat_height_mm" => self.flat_height = v / 1000.0,
            "vote_height_mm" => self.vote_height = v / 1000.0,
            "vote_sigmas" => self.vote_sigmas = v,
            "halo_pixels" => self.halo_pixels = count,
            "halo_colour" => self.halo_colour = v,
            "halo_sigmas" => self.halo_sigmas = v,
            "halo_brightness_floor" => self.halo_brightness_floor = v,
            "grow_colour" => self.grow_colour = v,
            "object_chroma" => self.object_chroma = v,
            "object_brightness" => self.object_brightness = v,
            "object_split_angle_deg" => self.object_split_angle = v.to_radians(),
            "object_split_share" => self.object_split_share = v,
            "support_height_mm" => self.support_height = v / 1000.0,
            "support_angle_deg" => self.support_angle = v.to_radians(),
            "standing_height_mm" => self.standing_height = v / 1000.0,
            "standing_crease_share" => self.standing_crease_share = v,
            "apart_weight" => self.apart_weight = v,
            "tall_span_mm" => self.tall_span = v / 1000.0,
            "table_level_mm" => self.table_level = v / 1000.0,
            "neck_conductance" => self.neck_conductance = v,
            "concave_tolerance" => self.concave_tolerance = v,
            "object_gap_mm" => self.object_gap = v / 1000.0,
            "fragment_area_cm2" => self.fragment_area = v / 1e4,
            "min_object_voxels" => self.min_object_voxels = count,
            "part_chroma" => self.part_chroma = v,
            "part_brightness" => self.part_brightness = v,
            "flat_curvature" => self.flat_curvature = v,
            "smooth_angle_deg" => self.smooth_angle = v.to_radians(),
            "step_offset_mm" => self.step_offset = v / 1000.0,
            "curved_angle_deg" => self.curved_angle = v.to_radians(),
            "concave_angle_deg" => self.concave_angle = v.to_radians(),
            "grow_waves" => self.grow_waves = count,
            "min_part_area_cm2" => self.min_part_area = v / 1e4,
            "texture_area_cm2" => self.texture_area = v / 1e4,
            "boundary_support_mm" => self.boundary_support = v / 1000.0,
            "boundary_angle_deg" => self.boundary_angle = v.to_radians(),
            "boundary_noise_sigmas" => self.boundary_noise_sigmas = v,
            "coplanar_angle_deg" => self.coplanar_angle = v.to_radians(),
            "coplanar_distance_mm" => self.coplanar_distance = v / 1000.0,
            "thin_radius_mm" => self.thin_radius = v / 1000.0,
            "thin_aspect" => self.thin_aspect = v,
            "thin_contact" => self.thin_contact = v,
            "bar_angle_deg" => self.bar_angle = v.to_radians(),
            "bar_overlap" => self.bar_overlap = v,
            "rim_band_mm" => self.rim_band = v / 1000.0,
            "rim_radius_mm" => self.rim_radius = v / 1000.0,
            "rim_width_mm" => self.rim_width = v / 1000.0,
            "rim_depth_mm" => self.rim_depth = v / 1000.0,
            "min_part_pixels" => self.min_part_pixels = count,
            "fill_passes" => self.fill_passes = count,
            _ => return Err(format!(
                "unknown or invalid segmentation option `{name}` (voxel_mm > 0, min_voxel_points, sparse_reach_mm, min_height_mm, noise_sigmas, vote_height_mm, vote_sigmas, max_height_mm, flying_jump, flat_height_mm, halo_pixels, halo_colour, halo_sigmas, halo_brightness_floor, grow_colour, split_touching, object_chroma, object_brightness, object_split_angle_deg, object_split_share, support_height_mm, support_angle_deg, standing_height_mm, standing_crease_share, apart_weight, tall_span_mm, table_level_mm, neck_conductance, concave_tolerance, object_gap_mm, fragment_area_cm2, min_object_voxels, part_chroma, part_brightness, flat_curvature, smooth_angle_deg, step_offset_mm, curved_angle_deg, concave_angle_deg, grow_waves, min_part_area_cm2, texture_area_cm2, merge_boundaries, boundary_support_mm, boundary_angle_deg, boundary_noise_sigmas, merge_coplanar, coplanar_angle_deg, coplanar_distance_mm, thin_radius_mm, thin_aspect, thin_contact, merge_bars, bar_angle_deg, bar_overlap, split_rims, rim_band_mm, rim_radius_mm, rim_width_mm, rim_depth_mm, min_part_pixels, fill_passes)"
            )),
        }
        Ok(())
    }
}

/// The segmenter's output: what a recorded segmentation would hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Segmented {
    /// One label image per view of the observation, in order.
    pub images: Vec<LabelImage>,
    pub table: SegmentationTable,
    /// Wall time of each stage, s.
    pub stages: Vec<(&'static str, f64)>,
}

impl Segmented {
    /// Total wall time, s.
    pub fn seconds(&self) -> f64 {
        self.stages.iter().map(|(_, s)| s).sum()
    }
}

/// Segments `obs` (its label images, if any, are ignored).
pub fn segment(
    obs: &Observation,
    capsules: &[Capsule],
    opts: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<Segmented, SceneError> {
    let mut stages = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
        stages.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    crate::perception::check_views(obs)?;
    let (fg, map) = foreground::foreground_and_map(obs, capsules, opts, perception)?;
    lap("foreground", &mut stages);
    let inputs: Vec<voxels::VoxelInput> = fg.samples.iter().map(|s| s.input).collect();
    let (grid, mut voxel_of) = voxels::VoxelGrid::build(
        &inputs,
        opts.voxel,
        opts.min_voxel_points,
        opts.colour_limit(),
    );
    grid.adopt_sparse(&inputs, &mut voxel_of, opts.sparse_reach);
    lap("voxels", &mut stages);
    let over = over_table(&grid, map.as_ref());
    let (mut object_of, count) = objects::cluster_objects_on(&grid, opts, &over);
    grounded::drop_background(&grid, &mut object_of, count, map.as_ref());
    lap("objects", &mut stages);
    let mut regions = parts::grow_parts(&grid, &object_of, opts);
    if opts.split_rims {
        rims::carve_rims(
            &grid,
            &object_of,
            &mut regions,
            &inputs,
            &mut voxel_of,
            opts,
        );
    }
    lap("parts", &mut stages);
    let (images, table) = masks::label_images(
        &fg,
        &voxel_of,
        &regions,
        &obs.views,
        opts.min_part_pixels,
        opts.fill_passes,
    );
    lap("masks", &mut stages);
    Ok(Segmented {
        images,
        table,
        stages,
    })
}

/// Each voxel's colour and height against the table map.
fn over_table(
    grid: &voxels::VoxelGrid,
    map: Option<&table_map::TableMap>,
) -> Vec<objects::OverTable> {
    let Some(map) = map else {
        return Vec::new();
    };
    grid.voxels
        .iter()
        .map(|v| {
            let c = v.centroid;
            let chroma = table_map::chromaticity(v.rgb.map(|x| x as f32));
            objects::OverTable {
                table_colour: map.colour_distance(c.x, c.y, chroma, foreground::COLOUR_FLOOR) < 1.0,
                height: c.z - map.height_at(c.x, c.y),
            }
        })
        .collect()
}

/// Puts the segmentation into the observation, as if it had been recorded.
pub fn apply(obs: &mut Observation, seg: &Segmented) {
    for (view, img) in obs.views.iter_mut().zip(&seg.images) {
        view.labels = Some(img.clone());
    }
    obs.labels = seg.table.label_map();
}
