//! Depth halos: table pixels that a stereo camera gives an object's depth.
//!
//! Beside a tall object a real RGB-D camera often reports the table at the
//! object's depth, in a band 5–20 px wide around its silhouette: the
//! projector's pattern is shadowed there, and the depth that the camera
//! fills in, or aligns to the colour image, is the near one. Those pixels
//! stand 20–70 mm above the table and pass every height test, yet their
//! colour is the table's. As one colour piece they glue the objects they
//! touch into one (along a table's back edge, a cup, a brick and a box).
//!
//! The cue is that a halo is a depth edge with no colour edge: in the
//! colour image the table goes on across it. So a kept pixel of the
//! table's colour (its chromaticity within the table map's spread there,
//! its brightness within the table's own range) is table when it is
//! reached from a measured pixel not kept (the table, the floor beyond the
//! table's edge) in at most `halo_pixels` steps through such pixels. Each
//! pixel is compared with the table's colour model, not with its
//! neighbour, so the growth cannot creep along the gradual colour ramp of
//! a blurred object edge. An object of exactly the table's colour and
//! brightness loses a border of that width around its silhouette; one of
//! another colour, or a white one on a grey table, loses nothing.

use super::neighbourhood::four_neighbours;
use crate::perception::parts::quantile;
use std::collections::VecDeque;

/// The table's brightness (mean of the channels, 0–1) in one view: the
/// median and a robust spread of its logarithm over the table's pixels.
#[derive(Clone, Copy, Debug)]
pub struct TableBrightness {
    median: f64,
    spread: f64,
}

impl TableBrightness {
    /// From the brightness of table pixels (None when there are none).
    pub fn of(brightness: impl Iterator<Item = f64>) -> Option<TableBrightness> {
        let mut logs: Vec<f64> = brightness.map(|b| (b + 1e-3).ln()).collect();
        if logs.is_empty() {
            return None;
        }
        let median = quantile(&mut logs, 0.5);
        let mut dev: Vec<f64> = logs.iter().map(|l| (l - median).abs()).collect();
        // MAD to σ of a normal distribution.
        let spread = 1.4826 * quantile(&mut dev, 0.5);
        Some(TableBrightness { median, spread })
    }

    /// True when `brightness` lies within `sigmas` robust spreads of the
    /// table's, or within `floor` in |ln ratio| if that is wider.
    pub fn alike(&self, brightness: f64, sigmas: f64, floor: f64) -> bool {
        ((brightness + 1e-3).ln() - self.median).abs() <= (sigmas * self.spread).max(floor)
    }
}

/// Drops from `keep` the kept pixels of the table's colour (`table_like`)
/// reached from a `measured` pixel not kept in at most `steps`
/// 4-neighbour steps through such pixels, in a row-major image `w` wide.
/// A hole is no seed: an object's own holes would eat it from inside.
/// Returns how many were dropped.
pub fn drop_halos(
    w: usize,
    table_like: impl Fn(usize) -> bool,
    measured: &[bool],
    keep: &mut [bool],
    steps: usize,
) -> usize {
    let n = keep.len();
    if steps == 0 || w == 0 || n != measured.len() {
        return 0;
    }
    let h = n / w;
    let neighbours = |i: usize| four_neighbours(i, w, h);
    // The colour test is asked only of the kept pixels the growth meets,
    // once each: the growth stops at the first pixel of another colour.
    let mut judged: Vec<Option<bool>> = vec![None; n];
    let mut grows = |i: usize| keep[i] && *judged[i].get_or_insert_with(|| table_like(i));
    let mut reached = vec![false; n];
    let mut queue: VecDeque<(usize, usize)> = VecDeque::new();
    for i in 0..n {
        if keep[i] && neighbours(i).any(|j| measured[j] && !keep[j]) && grows(i) {
            reached[i] = true;
            queue.push_back((i, 1));
        }
    }
    while let Some((i, depth)) = queue.pop_front() {
        if depth == steps {
            continue;
        }
        for j in neighbours(i) {
            if !reached[j] && grows(j) {
                reached[j] = true;
                queue.push_back((j, depth + 1));
            }
        }
    }
    let mut dropped = 0;
    for (k, &r) in keep.iter_mut().zip(&reached) {
        if r {
            *k = false;
            dropped += 1;
        }
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 × 20 image kept from column 20, of the table's colour left of
    /// column `edge`.
    fn scene(edge: usize) -> (Vec<bool>, Vec<bool>) {
        let (w, h) = (60, 20);
        let keep = (0..w * h).map(|i| i % w >= 20).collect();
        let table_like = (0..w * h).map(|i| i % w < edge).collect();
        (table_like, keep)
    }

    #[test]
    fn a_band_of_table_colour_at_an_objects_depth_is_dropped() {
        // The colour edge lies 8 px inside the depth edge: a halo.
        let (table_like, mut keep) = scene(28);
        let all = vec![true; 20 * 60];
        assert_eq!(
            drop_halos(60, |i| table_like[i], &all, &mut keep, 16),
            8 * 20
        );
        assert!((0..20 * 60).all(|i| keep[i] == (i % 60 >= 28)));
    }

    #[test]
    fn an_object_of_another_colour_loses_nothing() {
        let (table_like, mut keep) = scene(20);
        let all = vec![true; 20 * 60];
        let before = keep.clone();
        assert_eq!(drop_halos(60, |i| table_like[i], &all, &mut keep, 16), 0);
        assert_eq!(keep, before);
    }

    #[test]
    fn an_object_of_the_tables_colour_loses_only_a_border() {
        let (table_like, mut keep) = scene(60);
        let all = vec![true; 20 * 60];
        assert_eq!(
            drop_halos(60, |i| table_like[i], &all, &mut keep, 12),
            12 * 20
        );
        assert!((0..20 * 60).all(|i| keep[i] == (i % 60 >= 32)));
        // Beside a hole (no depth) instead of the table: nothing.
        let (table_like, mut keep) = scene(60);
        let holes: Vec<bool> = (0..20 * 60).map(|i| i % 60 >= 20).collect();
        assert_eq!(drop_halos(60, |i| table_like[i], &holes, &mut keep, 12), 0);
        // No steps: nothing.
        let (table_like, mut keep) = scene(60);
        assert_eq!(drop_halos(60, |i| table_like[i], &all, &mut keep, 0), 0);
    }

    #[test]
    fn brightness_is_judged_by_the_tables_own_spread() {
        let grey = TableBrightness::of((0..100).map(|k| 0.45 + 0.001 * (k % 10) as f64)).unwrap();
        assert!(grey.alike(0.452, 3.0, 0.1));
        assert!(grey.alike(0.49, 3.0, 0.1), "within the floor");
        assert!(!grey.alike(0.95, 3.0, 0.1), "white on a grey table");
        assert!(TableBrightness::of(std::iter::empty()).is_none());
    }
}
