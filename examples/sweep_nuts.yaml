# Sweep the nuts aside: post-grasp scene. The rasp has a cranked handle (like
# an offset spatula): the handle runs 4 cm above the blade's plane, so the
# fingers clear the table while the blade is flat on it. It is held by the
# handle, horizontal, blade tip (head) pointing +x; a brush lies on the table
# as a distractor.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.38, 0.0, 0.19], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: rasp, part: handle}
objects:
  - name: rasp
    mark: 2
    parts:
      - name: handle
        mark: 3
        vector: {tail: [0.33, 0.0, 0.19], head: [0.43, 0.0, 0.19]}
      - name: blade
        mark: 2
        vector: {tail: [0.45, 0.0, 0.15], head: [0.63, 0.0, 0.15]}
    collision:
      - cylinder: {pose: {position: [0.38, 0.0, 0.19], rpy_deg: [0, 90, 0]}, radius: 0.012, height: 0.10}
      - box: {pose: {position: [0.44, 0.0, 0.17]}, size: [0.01, 0.01, 0.04]}
      - box: {pose: {position: [0.54, 0.0, 0.15]}, size: [0.18, 0.025, 0.006]}
  - name: nuts
    mark: 1
    parts:
      - name: pile
        mark: 1
        surface: {center: [0.55, 0.10, 0.01], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.55, 0.10, 0.01]}, size: [0.08, 0.08, 0.02]}
  - name: brush
    mark: 3
    parts:
      - name: handle
        mark: 4
        vector: {tail: [0.65, -0.25, 0.02], head: [0.70, -0.15, 0.02]}
    collision:
      - box: {pose: {position: [0.675, -0.20, 0.02], rpy_deg: [0, 0, 63.4]}, size: [0.11, 0.03, 0.04]}
