//! Scoring proposals against ground truth, for `copac bench segmentation`
//! only: the segmenter never sees these labels.
//!
//! Masks are compared pixel by pixel, pooled over all cameras. An object's
//! mask is the union of its labels (own label and parts). Each
//! ground-truth object is matched to the proposed object of highest IoU;
//! each ground-truth part to the proposed part (of any object) of highest
//! IoU. Ground-truth masks under `min_pixels` in total are not scored
//! (too little of them is visible to judge) and are counted apart.

use crate::sensor::camera::LabelImage;
use crate::sensor::observation::LabelMap;
use std::collections::HashMap;

/// The best proposal for one ground-truth mask.
#[derive(Clone, Debug, PartialEq)]
pub struct Match {
    /// `object` or `object.part` in the ground truth.
    pub name: String,
    /// The ground-truth object (`object`, for a part too).
    pub object: String,
    pub pixels: usize,
    /// Intersection over union with the best proposal, 0 if none overlaps.
    pub iou: f64,
    /// The best proposal's label (a part label for a part), if any overlaps.
    pub best: Option<u16>,
    /// Share of the ground-truth mask the best proposal covers: low when
    /// the truth is split over several proposals.
    pub covered: f64,
    /// Share of the best proposal that lies inside the ground-truth mask:
    /// low when the proposal also holds a neighbour (a merge).
    pub inside: f64,
    /// Share of the ground-truth mask that carries any proposal label:
    /// low when the segmenter dropped most of it (holes, lost pieces).
    pub labelled: f64,
}

/// Every scored object and part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Score {
    pub objects: Vec<Match>,
    pub parts: Vec<Match>,
    /// Ground-truth objects and parts too small to score.
    pub unscored: Vec<String>,
}

/// Pixel counts: per (truth, proposal) label pair, and per label.
struct Overlap {
    pairs: HashMap<(u16, u16), usize>,
    truth: HashMap<u16, usize>,
    found: HashMap<u16, usize>,
}

impl Overlap {
    fn new(truth: &[&LabelImage], found: &[&LabelImage]) -> Self {
        let mut o = Overlap {
            pairs: HashMap::new(),
            truth: HashMap::new(),
            found: HashMap::new(),
        };
        for (t, f) in truth.iter().zip(found) {
            for (&a, &b) in t.data.iter().zip(&f.data) {
                if a != 0 {
                    *o.truth.entry(a).or_default() += 1;
                }
                if b != 0 {
                    *o.found.entry(b).or_default() += 1;
                }
                if a != 0 && b != 0 {
                    *o.pairs.entry((a, b)).or_default() += 1;
                }
            }
        }
        o
    }

    /// Pixels of the union of `truth` labels, of the union of `found`
    /// labels, and of their intersection.
    fn sizes(&self, truth: &[u16], found: &[u16]) -> (usize, usize, usize) {
        let size = |m: &HashMap<u16, usize>, ids: &[u16]| {
            ids.iter().filter_map(|i| m.get(i)).sum::<usize>()
        };
        let mut inter = 0;
        for &a in truth {
            for &b in found {
                inter += self.pairs.get(&(a, b)).copied().unwrap_or(0);
            }
        }
        (size(&self.truth, truth), size(&self.found, found), inter)
    }

    /// IoU of the union of `truth` labels with the union of `found` labels.
    fn iou(&self, truth: &[u16], found: &[u16]) -> f64 {
        let (t, f, inter) = self.sizes(truth, found);
        let union = t + f - inter;
        if union == 0 {
            0.0
        } else {
            inter as f64 / union as f64
        }
    }

    /// A [`Match`] of `truth` with its best proposal `best` (label ids).
    fn matched(
        &self,
        (object, part): (&str, Option<&str>),
        truth: &[u16],
        best: Option<&[u16]>,
    ) -> Match {
        let name = match part {
            Some(p) => format!("{object}.{p}"),
            None => object.to_string(),
        };
        let object = object.to_string();
        let (t, _, _) = self.sizes(truth, &[]);
        let any: usize = self
            .pairs
            .iter()
            .filter(|((a, _), _)| truth.contains(a))
            .map(|(_, n)| n)
            .sum();
        let share = |k: usize, n: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        let labelled = share(any, t);
        let Some(found) = best else {
            return Match {
                name,
                object,
                pixels: t,
                iou: 0.0,
                best: None,
                covered: 0.0,
                inside: 0.0,
                labelled,
            };
        };
        let (_, f, inter) = self.sizes(truth, found);
        Match {
            name,
            object,
            pixels: t,
            iou: self.iou(truth, found),
            best: found.first().copied(),
            covered: share(inter, t),
            inside: share(inter, f),
            labelled,
        }
    }
}

/// Object names in table order, each with all its label ids.
fn objects_of(map: &LabelMap) -> Vec<(String, Vec<u16>)> {
    let mut out: Vec<(String, Vec<u16>)> = Vec::new();
    for e in &map.entries {
        match out.iter_mut().find(|(n, _)| *n == e.object) {
            Some((_, ids)) => ids.push(e.id),
            None => out.push((e.object.clone(), vec![e.id])),
        }
    }
    out
}

/// The highest IoU and its label; (0, None) when nothing overlaps.
fn best_of(candidates: impl Iterator<Item = (f64, u16)>) -> (f64, Option<u16>) {
    candidates
        .filter(|(iou, _)| *iou > 0.0)
        .fold(
            (0.0, None),
            |acc, (iou, id)| {
                if iou > acc.0 {
                    (iou, Some(id))
                } else {
                    acc
                }
            },
        )
}

/// Scores the proposals `found` against the ground truth `truth`.
pub fn score(
    truth_images: &[&LabelImage],
    truth: &LabelMap,
    found_images: &[&LabelImage],
    found: &LabelMap,
    min_pixels: usize,
) -> Score {
    let overlap = Overlap::new(truth_images, found_images);
    let pixels = |ids: &[u16]| {
        ids.iter()
            .filter_map(|i| overlap.truth.get(i))
            .sum::<usize>()
    };
    let proposals = objects_of(found);
    let part_ids: Vec<u16> = found
        .entries
        .iter()
        .filter(|e| e.part.is_some())
        .map(|e| e.id)
        .collect();
    let mut out = Score::default();
    for (name, ids) in objects_of(truth) {
        let px = pixels(&ids);
        if px < min_pixels {
            out.unscored.push(name);
            continue;
        }
        let (_, best) = best_of(
            proposals
                .iter()
                .enumerate()
                .map(|(k, (_, f))| (overlap.iou(&ids, f), k as u16)),
        );
        let best = best.map(|k| proposals[k as usize].1.as_slice());
        out.objects.push(overlap.matched((&name, None), &ids, best));
    }
    for e in truth.entries.iter() {
        let Some(part) = &e.part else { continue };
        let px = pixels(&[e.id]);
        if px < min_pixels {
            out.unscored.push(format!("{}.{part}", e.object));
            continue;
        }
        let (_, best) = best_of(part_ids.iter().map(|&f| (overlap.iou(&[e.id], &[f]), f)));
        let best = best.map(|f| [f]);
        let best = best.as_ref().map(|b| b.as_slice());
        out.parts
            .push(overlap.matched((&e.object, Some(part)), &[e.id], best));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::observation::LabelEntry;

    fn entry(id: u16, object: &str, part: Option<&str>) -> LabelEntry {
        LabelEntry {
            id,
            object: object.into(),
            part: part.map(Into::into),
        }
    }

    #[test]
    fn iou_of_shifted_masks() {
        // Truth: a 4-px-wide object split into two 2-px parts; proposal:
        // the same object shifted right by one pixel, as one part.
        let mut t = LabelImage::new(6, 1);
        t.data = vec![1, 1, 2, 2, 0, 0];
        let mut f = LabelImage::new(6, 1);
        f.data = vec![0, 7, 7, 7, 7, 0];
        let truth = LabelMap {
            entries: vec![entry(1, "a", Some("x")), entry(2, "a", Some("y"))],
        };
        let found = LabelMap {
            entries: vec![entry(7, "object1", Some("part1"))],
        };
        let s = score(&[&t], &truth, &[&f], &found, 1);
        assert_eq!(s.objects.len(), 1);
        assert!((s.objects[0].iou - 3.0 / 5.0).abs() < 1e-12);
        assert!((s.parts[0].iou - 1.0 / 5.0).abs() < 1e-12);
        assert!((s.parts[1].iou - 2.0 / 4.0).abs() < 1e-12);
        assert_eq!(s.parts[1].best, Some(7));
        // Part y: the proposal covers both its pixels, half of it is y.
        assert_eq!((s.parts[1].covered, s.parts[1].inside), (1.0, 0.5));
        assert_eq!((s.objects[0].covered, s.objects[0].inside), (0.75, 0.75));
        let s = score(&[&t], &truth, &[&f], &found, 3);
        assert_eq!(s.unscored, vec!["a.x".to_string(), "a.y".to_string()]);
    }
}
