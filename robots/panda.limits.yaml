# Acceleration (rad/s²) and jerk (rad/s³) limits of the Panda arm joints, from the
# current Franka documentation (REFERENCE §2). URDF has no standard field for them.
# Position and velocity limits come from the URDF. Used by panda.urdf and panda_mbm.urdf.
joints:
  panda_joint1: { acceleration: 15.0, jerk: 7500.0 }
  panda_joint2: { acceleration: 7.5, jerk: 3750.0 }
  panda_joint3: { acceleration: 10.0, jerk: 5000.0 }
  panda_joint4: { acceleration: 12.5, jerk: 6250.0 }
  panda_joint5: { acceleration: 15.0, jerk: 7500.0 }
  panda_joint6: { acceleration: 20.0, jerk: 10000.0 }
  panda_joint7: { acceleration: 20.0, jerk: 10000.0 }
  panda_finger_joint1: { acceleration: 1.0, jerk: 100.0 }
  panda_finger_joint2: { acceleration: 1.0, jerk: 100.0 }
