//! `copac.Scene`: a scene and, when it came from cameras, the observation
//! (colour, depth, masks) the grasp stage and `copac.run` need.
//!
//! Three ways in: a file of any format ([`copac::perception::load`]), numpy
//! RGB-D frames ([`crate::frames`], perceived as a recording is), or one of
//! the ten paper tasks rendered synthetically (the recording of
//! `copac scene synth TASK --seed N`, perceived). No file is written.

use crate::errors::scene_error;
use crate::frames::{self, Frame};
use copac::perception::recording::{from_observation, from_recording, SensorScene};
use copac::scene::model::Scene as CoreScene;
use copac::sensor::mcap::reader::Recording;
use copac::sensor::observation::Observation;
use numpy::ndarray::{Array2, Array3};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// A scene copac can plan in (SI units, robot base frame `panda_link0`).
#[pyclass(module = "copac._copac", frozen)]
pub struct Scene {
    pub scene: CoreScene,
    pub observation: Option<Observation>,
    warnings: Vec<String>,
}

impl Scene {
    fn sensed(s: SensorScene) -> Scene {
        Scene {
            scene: s.scene,
            observation: Some(s.observation),
            warnings: s.warnings,
        }
    }
}

#[pymethods]
impl Scene {
    /// Reads a scene file: `.yaml`/`.yml` (hand-written), `.json` (scene
    /// model) or `.mcap` (a recording, perceived). Raises `SceneError`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        crate::guard(|| {
            let loaded = py
                .detach(|| {
                    copac::perception::load::load_scene_file(
                        &path,
                        &copac::robot::panda_sensor_options(),
                    )
                })
                .map_err(|e| scene_error(&e.to_string()))?;
            Ok(Scene {
                scene: loaded.scene,
                observation: loaded.observation,
                warnings: loaded.warnings,
            })
        })
    }

    /// Builds a scene in memory from RGB-D frames: one camera, or a list
    /// per argument for several (same order). `color`: (H, W, 3) uint8 RGB.
    /// `depth`: (H, W), uint16 millimetres or float32 metres, aligned to
    /// colour, 0 = no measurement (NaN, infinities and negative values are
    /// refused). `K`: 3×3 intrinsics [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
    /// (pixels). `T_base_camera`: 4×4 rigid pose of the optical frame (z
    /// forward, x right, y down) in the base frame (m). `labels`:
    /// {"object.part": bool mask (H, W)} per camera ("object" for pixels of
    /// no named part); None segments geometrically. `joint_positions`: the
    /// Panda's 7 joints (rad) at capture time (the arm is masked out and
    /// planning starts there). Perceived as a recording is; no file is
    /// written. Raises `SceneError` naming the argument, camera and problem.
    #[staticmethod]
    #[pyo3(signature = (color, depth, K, T_base_camera, labels=None, joint_positions=None))]
    #[allow(non_snake_case)]
    fn from_rgbd(
        py: Python<'_>,
        color: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        K: &Bound<'_, PyAny>,
        T_base_camera: &Bound<'_, PyAny>,
        labels: Option<&Bound<'_, PyAny>>,
        joint_positions: Option<Vec<f64>>,
    ) -> PyResult<Scene> {
        crate::guard(|| {
            let observation = (|| {
                let colors = frames::per_camera("color", color, None)?;
                let n = Some(colors.len());
                let depths = frames::per_camera("depth", depth, n)?;
                let ks = frames::per_camera("K", K, n)?;
                let ts = frames::per_camera("T_base_camera", T_base_camera, n)?;
                let labels = match labels {
                    Some(l) => frames::per_camera("labels", l, n)?
                        .into_iter()
                        .map(|m| (!m.is_none()).then_some(m))
                        .collect(),
                    None => vec![None; colors.len()],
                };
                let frames: Vec<Frame<'_>> = colors
                    .into_iter()
                    .zip(depths)
                    .zip(ks)
                    .zip(ts)
                    .zip(labels)
                    .map(|((((color, depth), k), t), labels)| Frame {
                        color,
                        depth,
                        k,
                        t,
                        labels,
                    })
                    .collect();
                if let Some(q) = &joint_positions {
                    if q.len() != 7 {
                        return Err(format!(
                            "joint_positions: {} values for the Panda's 7 joints (radians)",
                            q.len()
                        ));
                    }
                }
                frames::observation(&frames, joint_positions.clone())
            })()
            .map_err(|e| scene_error(&e))?;
            let sensed = py
                .detach(|| from_observation(observation, &copac::robot::panda_sensor_options()))
                .map_err(|e| scene_error(&format!("perception: {e}")))?;
            Ok(Scene::sensed(sensed))
        })
    }

    /// One of the ten paper tasks rendered from two virtual D435s (the
    /// recording `copac scene synth TASK --seed SEED --depth-noise D`
    /// writes), perceived. `depth_noise` is `realistic` or `ideal`.
    #[staticmethod]
    #[pyo3(signature = (task, seed=1, depth_noise="realistic"))]
    fn synthetic(py: Python<'_>, task: String, seed: u64, depth_noise: &str) -> PyResult<Scene> {
        crate::guard(|| {
            let Some(noise) = copac::synth::DepthNoise::from_name(depth_noise) else {
                return Err(scene_error(&format!(
                    "depth_noise: `{depth_noise}` (expected realistic or ideal)"
                )));
            };
            let sensed = py
                .detach(|| -> Result<SensorScene, String> {
                    let synth = copac::synth::generate_with(&task, seed, noise)
                        .map_err(|e| e.to_string())?;
                    let bag = synth.to_ros2_bag().map_err(|e| e.to_string())?;
                    let recording = Recording::from_bytes(&bag, Path::new(&format!("{task}.mcap")))
                        .map_err(|e| e.to_string())?;
                    from_recording(&recording, &copac::robot::panda_sensor_options())
                        .map_err(|e| e.to_string())
                })
                .map_err(|e| scene_error(&format!("synthetic scene `{task}` seed {seed}: {e}")))?;
            Ok(Scene::sensed(sensed))
        })
    }

    /// The objects' names, in scene order.
    #[getter]
    fn objects(&self) -> Vec<String> {
        self.scene.objects.iter().map(|o| o.name.clone()).collect()
    }

    /// `{object: [part, ...]}`.
    #[getter]
    fn parts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for o in &self.scene.objects {
            let parts: Vec<&str> = o.parts.iter().map(|p| p.name.as_str()).collect();
            d.set_item(&o.name, parts)?;
        }
        Ok(d)
    }

    /// What perception warned about (dropped masks, segmentation used).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// True when the scene came from cameras (needed by `copac.run`).
    #[getter]
    fn has_observation(&self) -> bool {
        self.observation.is_some()
    }

    /// The robot's TCP pose in the base frame, 4×4.
    #[getter]
    fn tcp<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        crate::job::homogeneous(py, &self.scene.robot.tcp)
    }

    /// Each camera's frame as arrays: `color` (H, W, 3) uint8, `depth`
    /// (H, W) float32 metres with 0 where nothing was measured, `labels`
    /// (H, W) uint16 or None, `K` (3, 3), `T_base_camera` (4, 4).
    fn cameras<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let Some(obs) = &self.observation else {
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        for v in &obs.views {
            let c = &v.camera;
            let (w, h) = (c.width as usize, c.height as usize);
            let d = PyDict::new(py);
            d.set_item("name", &c.name)?;
            if let Some(rgb) = &v.rgb {
                let a = Array3::from_shape_vec((h, w, 3), rgb.data.clone()).map_err(shape_bug)?;
                d.set_item("color", a.into_pyarray(py))?;
            }
            if let Some(depth) = &v.depth {
                let m: Vec<f32> = depth
                    .data
                    .iter()
                    .map(|x| if x.is_finite() { *x } else { 0.0 })
                    .collect();
                d.set_item(
                    "depth",
                    Array2::from_shape_vec((h, w), m)
                        .map_err(shape_bug)?
                        .into_pyarray(py),
                )?;
            }
            match &v.labels {
                Some(l) => d.set_item(
                    "labels",
                    Array2::from_shape_vec((h, w), l.data.clone())
                        .map_err(shape_bug)?
                        .into_pyarray(py),
                )?,
                None => d.set_item("labels", py.None())?,
            }
            let k = [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0];
            d.set_item(
                "K",
                Array2::from_shape_vec((3, 3), k.to_vec())
                    .map_err(shape_bug)?
                    .into_pyarray(py),
            )?;
            d.set_item(
                "T_base_camera",
                crate::job::homogeneous(py, &c.base_from_camera),
            )?;
            out.push(d);
        }
        Ok(out)
    }

    /// The label table: `{id: "object.part"}` (or `"object"`).
    fn label_names(&self) -> std::collections::BTreeMap<u16, String> {
        let Some(obs) = &self.observation else {
            return Default::default();
        };
        obs.labels
            .entries
            .iter()
            .map(|e| {
                let name = match &e.part {
                    Some(p) => format!("{}.{p}", e.object),
                    None => e.object.clone(),
                };
                (e.id, name)
            })
            .collect()
    }

    /// The scene model as JSON (the `.json` scene format).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.scene)
            .map_err(|e| crate::errors::copac_error(&format!("cannot encode the scene: {e}")))
    }

    fn __repr__(&self) -> String {
        let parts: usize = self.scene.objects.iter().map(|o| o.parts.len()).sum();
        format!(
            "Scene({} objects, {parts} parts, {} camera(s))",
            self.scene.objects.len(),
            self.observation.as_ref().map_or(0, |o| o.views.len())
        )
    }
}

fn shape_bug(e: numpy::ndarray::ShapeError) -> PyErr {
    crate::errors::copac_error(&format!(
        "internal error: image size does not match its data: {e}"
    ))
}
