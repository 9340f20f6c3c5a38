//! Boxes of masks and greedy non-maximum suppression, as SAM's automatic
//! mask generator and Ultralytics' NMS compute them: a box is
//! `[x0, y0, x1, y1]`, its area `(x1 - x0)·(y1 - y0)` (torchvision's
//! `box_area`, no +1), and a box is suppressed by a higher-scored one kept
//! before it when their IoU is above the threshold.

/// `[x0, y0, x1, y1]`, in pixels.
pub type Box4 = [f32; 4];

/// The box of a mask (`width` wide, row-major), SAM's `batched_mask_to_box`:
/// the first and last set column and row (inclusive indices), or all zeros
/// for an empty mask.
pub fn mask_box(mask: &[bool], width: usize) -> Box4 {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, y) = (i % width, i / width);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    if x0 == usize::MAX {
        return [0.0; 4];
    }
    [x0 as f32, y0 as f32, x1 as f32, y1 as f32]
}

fn area(b: &Box4) -> f32 {
    (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0)
}

/// Intersection over union of two boxes (0 when both are empty).
pub fn iou(a: &Box4, b: &Box4) -> f32 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = w * h;
    let union = area(a) + area(b) - inter;
    if union <= 0.0 {
        0.0
    } else {
        inter / union
    }
}

/// Indices kept by greedy NMS, highest score first (ties: lower index
/// first). Boxes of different `classes` never suppress each other (pass
/// one class for class-agnostic NMS).
pub fn nms(boxes: &[Box4], scores: &[f32], classes: &[usize], threshold: f32) -> Vec<usize> {
    let mut order: Vec<usize> = (0..boxes.len().min(scores.len())).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let class = |i: usize| classes.get(i).copied().unwrap_or(0);
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        let suppressed = kept
            .iter()
            .any(|&k| class(k) == class(i) && iou(&boxes[k], &boxes[i]) > threshold);
        if !suppressed {
            kept.push(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mask_box_spans_its_first_and_last_pixels() {
        // 4×3, pixels (1,0), (2,2): box [1, 0, 2, 2].
        let mut m = vec![false; 12];
        m[1] = true;
        m[2 * 4 + 2] = true;
        assert_eq!(mask_box(&m, 4), [1.0, 0.0, 2.0, 2.0]);
        assert_eq!(mask_box(&[false; 6], 3), [0.0; 4]);
    }

    #[test]
    fn iou_and_nms_by_hand() {
        let a = [0.0, 0.0, 10.0, 10.0];
        let b = [5.0, 0.0, 15.0, 10.0]; // overlap 50, union 150
        assert!((iou(&a, &b) - 1.0 / 3.0).abs() < 1e-6);
        let c = [1.0, 0.0, 11.0, 10.0]; // overlap 90, union 110: 0.818
        let boxes = [a, b, c];
        // c (0.9) first, a (0.8) suppressed by it, b (0.7): IoU with c 60/140.
        assert_eq!(nms(&boxes, &[0.8, 0.7, 0.9], &[0, 0, 0], 0.7), vec![2, 1]);
        // a of another class survives c.
        assert_eq!(
            nms(&boxes, &[0.8, 0.7, 0.9], &[1, 0, 0], 0.7),
            vec![2, 0, 1]
        );
        // Exactly at the threshold is kept (suppressed only above it).
        assert_eq!(nms(&[a, a], &[0.5, 0.5], &[0, 0], 1.0), vec![0, 1]);
    }
}
