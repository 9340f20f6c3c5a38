//! A transform tree: the newest transform per child frame, looked up as
//! `target_from_source` by walking both frames to their common root.

use super::messages::FrameTransform;
use crate::scene::error::SceneError;
use nalgebra::Isometry3;
use std::collections::HashMap;

/// Frames and their parents.
#[derive(Clone, Debug, Default)]
pub struct TfTree {
    parent_of: HashMap<String, (String, Isometry3<f64>)>,
}

impl TfTree {
    /// Later transforms of the same child replace earlier ones. Transforms
    /// with an invalid quaternion are skipped and reported.
    pub fn new(transforms: &[FrameTransform]) -> (Self, Vec<String>) {
        let mut tree = TfTree::default();
        let mut warnings = Vec::new();
        for t in transforms {
            let (parent, child) = (strip(&t.parent), strip(&t.child));
            match t.isometry() {
                Some(iso) if parent != child => {
                    tree.parent_of.insert(child.into(), (parent.into(), iso));
                }
                _ => warnings.push(format!(
                    "transform {} -> {} skipped: invalid rotation or translation",
                    t.parent, t.child
                )),
            }
        }
        (tree, warnings)
    }

    /// All frame names, sorted.
    pub fn frames(&self) -> Vec<String> {
        let mut f: Vec<String> = self
            .parent_of
            .iter()
            .flat_map(|(c, (p, _))| [c.clone(), p.clone()])
            .collect();
        f.sort();
        f.dedup();
        f
    }

    /// Pose of `frame` in its tree's root, and the root's name.
    fn root_from(&self, frame: &str) -> (String, Isometry3<f64>) {
        let mut pose = Isometry3::identity();
        let mut current = frame.to_string();
        for _ in 0..256 {
            match self.parent_of.get(&current) {
                Some((parent, parent_from_child)) => {
                    pose = parent_from_child * pose;
                    current = parent.clone();
                }
                None => break,
            }
        }
        (current, pose)
    }

    /// `target_from_source`: maps source-frame points into the target frame.
    pub fn lookup(&self, target: &str, source: &str) -> Result<Isometry3<f64>, SceneError> {
        let (target, source) = (strip(target), strip(source));
        let (root_t, root_from_target) = self.root_from(target);
        let (root_s, root_from_source) = self.root_from(source);
        if root_t != root_s {
            let frames = self.frames();
            return Err(SceneError::MissingTransform {
                from: source.into(),
                to: target.into(),
                detail: if frames.is_empty() {
                    "the recording has no /tf or /tf_static transforms".into()
                } else {
                    format!(
                        "they are in unconnected trees (roots `{root_s}` and `{root_t}`); known frames: {}",
                        frames.join(", ")
                    )
                },
            });
        }
        Ok(root_from_target.inverse() * root_from_source)
    }

    /// True if the frame appears in the tree.
    pub fn has(&self, frame: &str) -> bool {
        let f = strip(frame);
        self.parent_of.contains_key(f) || self.parent_of.values().any(|(p, _)| p == f)
    }
}

/// tf2 ignores a leading slash.
fn strip(frame: &str) -> &str {
    frame.strip_prefix('/').unwrap_or(frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Translation3};

    #[test]
    fn chains_and_inverts() {
        let a = Isometry3::from_parts(Translation3::new(1.0, 0.0, 0.0), Default::default());
        let b = Isometry3::from_parts(Translation3::new(0.0, 2.0, 0.0), Default::default());
        let (tree, w) = TfTree::new(&[
            FrameTransform::from_isometry("base", "mid", &a),
            FrameTransform::from_isometry("mid", "cam", &b),
            FrameTransform::from_isometry("base", "other", &b),
        ]);
        assert!(w.is_empty());
        let p = tree.lookup("base", "cam").unwrap() * Point3::origin();
        assert!((p - Point3::new(1.0, 2.0, 0.0)).norm() < 1e-12);
        let q = tree.lookup("other", "cam").unwrap() * Point3::origin();
        assert!((q - Point3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        let e = tree.lookup("base", "nowhere").unwrap_err().to_string();
        assert!(e.contains("nowhere") && e.contains("known frames"), "{e}");
    }
}
