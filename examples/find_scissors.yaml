# Find scissors: post-grasp scene. The scissors were picked up by the finger
# loops and are lying flat in the hand, 10 cm above the table; a book lies
# next to where they were.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.50, -0.05, 0.10], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: scissors, part: handle}
objects:
  - name: scissors
    mark: 2
    parts:
      - name: handle
        mark: 3
        surface: {center: [0.50, -0.05, 0.095], normal: [0, 0, 1]}
      - name: blades
        mark: 2
        vector: {tail: [0.54, -0.05, 0.095], head: [0.64, -0.05, 0.095]}
    collision:
      - box: {pose: {position: [0.57, -0.05, 0.095]}, size: [0.18, 0.07, 0.01]}
  - name: book
    mark: 1
    parts:
      - name: cover
        mark: 1
        surface: {center: [0.55, 0.15, 0.03], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.55, 0.15, 0.015]}, size: [0.21, 0.15, 0.03]}
