# Put the flower into the vase: post-grasp scene. The 25 cm flower is held
# by its stem, horizontal; the petals are at the tail end, the cut end (head)
# points +x. The vase is 20 cm tall.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.40, 0.10, 0.25], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: flower, part: stem}
objects:
  - name: flower
    mark: 2
    parts:
      - name: stem
        mark: 2
        vector: {tail: [0.35, 0.10, 0.25], head: [0.60, 0.10, 0.25]}
      - name: petals
        mark: 3
        surface: {center: [0.32, 0.10, 0.25], normal: [0, 0, 1]}
    collision:
      - cylinder: {pose: {position: [0.475, 0.10, 0.25], rpy_deg: [0, 90, 0]}, radius: 0.004, height: 0.25}
      - sphere: {center: [0.32, 0.10, 0.25], radius: 0.035}
  - name: vase
    mark: 1
    parts:
      - name: mouth
        mark: 1
        surface: {center: [0.55, -0.20, 0.20], normal: [0, 0, 1]}
    collision:
      - cylinder: {pose: {position: [0.55, -0.20, 0.10]}, radius: 0.05, height: 0.20}
