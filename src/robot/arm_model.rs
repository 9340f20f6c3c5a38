//! The robot as the scene's arm model: the scene masks the arm out of camera
//! images with capsules it gets through [`ArmModel`], a trait it defines and
//! the robot implements here, so `scene` never imports `robot`.

use super::Robot;
use crate::perception::arm::{ArmModel, Capsule};
use crate::perception::recording::SensorOptions;
use nalgebra::Isometry3;
use std::sync::Arc;

impl ArmModel for Robot {
    fn joint_names(&self) -> &[String] {
        Robot::joint_names(self)
    }
    fn tcp(&self, q: &[f64]) -> Isometry3<f64> {
        self.fk_tcp(q)
    }
    fn capsules(&self, q: &[f64]) -> Vec<Capsule> {
        self.collision_capsules(q)
    }
}

/// The default recording options with the embedded Panda as the arm model:
/// what every command reading a recording uses.
pub fn panda_sensor_options() -> SensorOptions {
    SensorOptions::default().with_arm(Arc::new(Robot::panda()))
}
