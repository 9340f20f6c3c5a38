# Hammer the nail: post-grasp scene. The 30 cm hammer is held by its handle,
# horizontal along +x; its head is a 10 cm bar along y whose striking face
# looks +y. The nail (5 cm) stands on a 5 cm wood block.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.38, 0.10, 0.30], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: hammer, part: handle}
objects:
  - name: hammer
    mark: 1
    parts:
      - name: handle
        mark: 1
        vector: {tail: [0.33, 0.10, 0.30], head: [0.60, 0.10, 0.30]}
      - name: face
        mark: 3
        surface: {center: [0.62, 0.15, 0.30], normal: [0, 1, 0]}
    collision:
      - cylinder: {pose: {position: [0.465, 0.10, 0.30], rpy_deg: [0, 90, 0]}, radius: 0.015, height: 0.27}
      - box: {pose: {position: [0.62, 0.10, 0.30]}, size: [0.03, 0.10, 0.03]}
  - name: nail
    mark: 2
    parts:
      - name: head
        mark: 4
        surface: {center: [0.55, -0.15, 0.10], normal: [0, 0, 1]}
    collision:
      - cylinder: {pose: {position: [0.55, -0.15, 0.075]}, radius: 0.003, height: 0.05}
  - name: block
    mark: 3
    parts:
      - name: top
        mark: 2
        surface: {center: [0.55, -0.15, 0.05], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.55, -0.15, 0.025]}, size: [0.10, 0.10, 0.05]}
