//! Background seen over the table's edge is not an object.
//!
//! A chair or a cart behind the table shows in the image just past the
//! table's far edge, and the pixel test keeps what lies within a margin of
//! the extent. Such a cluster straddles the extent's edge: a good part of
//! it is off the extent, hardly any of it well inside, and it touches
//! nothing on the table. An object on the table stands inside the extent,
//! and one hanging over the edge (a bag) leans on its neighbours. So a
//! cluster is background when all three hold: it touches no other object,
//! at least a quarter of it lies off the extent, and less than half of it
//! lies farther inside than `EDGE_BAND`.

use super::objects::NO_OBJECT;
use super::table_map::TableMap;
use super::voxels::VoxelGrid;

/// Width of the band along the extent's edge where background shows, m.
const EDGE_BAND: f64 = 0.05;

/// Drops from `object_of` (object per voxel, `count` objects) the objects
/// that are background by the test above, and numbers the rest from 0
/// again; without a table map nothing is dropped. Returns the new object
/// count.
pub fn drop_background(
    grid: &VoxelGrid,
    object_of: &mut [u32],
    count: usize,
    map: Option<&TableMap>,
) -> usize {
    let Some(map) = map else { return count };
    let mut touches = vec![false; count];
    let mut inside = vec![0usize; count];
    let mut size = vec![0usize; count];
    let mut outside = vec![0usize; count];
    for (a, &o) in object_of.iter().enumerate() {
        if o == NO_OBJECT {
            continue;
        }
        let o = o as usize;
        size[o] += 1;
        let c = grid.voxels[a].centroid;
        inside[o] += map.contains(c.x, c.y, -EDGE_BAND) as usize;
        outside[o] += !map.contains(c.x, c.y, 0.0) as usize;
        touches[o] |= grid.neighbours(a).iter().any(|&b| {
            let other = object_of[b as usize];
            other != NO_OBJECT && other as usize != o
        });
    }
    let background: Vec<bool> = (0..count)
        .map(|o| !touches[o] && 2 * inside[o] < size[o] && 4 * outside[o] >= size[o])
        .collect();
    let mut renumber = vec![NO_OBJECT; count];
    let mut kept = 0u32;
    for o in 0..count {
        if !background[o] {
            renumber[o] = kept;
            kept += 1;
        }
    }
    for o in object_of.iter_mut().filter(|o| **o != NO_OBJECT) {
        *o = renumber[*o as usize];
    }
    kept as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::rng::Rng;
    use crate::perception::segment::table_map::TablePixel;
    use crate::perception::segment::voxels::VoxelInput;
    use nalgebra::{Point3, Vector3};

    /// Points of a 4 cm cube from `min`, 1 mm apart on its top face.
    fn block(min: (f64, f64), out: &mut Vec<VoxelInput>) {
        for i in 0..40 {
            for k in 0..40 {
                out.push(VoxelInput {
                    position: Point3::new(min.0 + i as f64 * 1e-3, min.1 + k as f64 * 1e-3, 0.04),
                    rgb: [0.8, 0.2, 0.2],
                    to_camera: Vector3::z(),
                });
            }
        }
    }

    #[test]
    fn a_cluster_across_the_far_edge_is_background_and_one_on_the_table_is_not() {
        let mut rng = Rng::new(4);
        // The table: x in [0.2, 1.0] m, y in [-0.4, 0.4] m.
        let pixels: Vec<TablePixel> = (0..20000)
            .map(|_| TablePixel {
                x: rng.range(0.2, 1.0),
                y: rng.range(-0.4, 0.4),
                height: 0.002 * rng.normal(),
                chroma: [0.4, 0.33],
                depth: 0.7,
            })
            .collect();
        let map = TableMap::learn(&pixels, |_| 0.002).expect("a table map");
        let mut pts = Vec::new();
        block((0.5, 0.0), &mut pts); // on the table
        block((0.98, 0.1), &mut pts); // straddling the far edge
        block((0.62, -0.38), &mut pts); // near the side edge, wholly on the table
        let (grid, of_input) = VoxelGrid::build(&pts, 0.005, 3, (0.05, 0.25));
        let third = of_input.len() / 3;
        // Each voxel's block, by where it lies.
        let mut object_of: Vec<u32> = grid
            .voxels
            .iter()
            .map(|v| match (v.centroid.x > 0.9, v.centroid.y < -0.3) {
                (true, _) => 1,
                (false, true) => 2,
                (false, false) => 0,
            })
            .collect();
        let kept = drop_background(&grid, &mut object_of, 3, Some(&map));
        assert_eq!(kept, 2);
        let at = |i: usize| object_of[of_input[i] as usize];
        assert_eq!(at(0), 0);
        assert_eq!(at(third), NO_OBJECT, "the block across the edge is dropped");
        assert_eq!(
            at(2 * third),
            1,
            "a block near an edge, on the table, stays"
        );
    }
}
