# Put the glasses onto the shelf: post-grasp scene. The glasses are held by
# the frame's top bar (along y), lenses hanging below it and facing +x; the
# shelf top is 20 cm above the table.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.40, -0.10, 0.22], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: glasses, part: frame}
objects:
  - name: glasses
    mark: 2
    parts:
      - name: frame
        mark: 3
        vector: {tail: [0.40, -0.17, 0.22], head: [0.40, -0.03, 0.22]}
      - name: lenses
        mark: 2
        surface: {center: [0.40, -0.10, 0.20], normal: [1, 0, 0]}
    collision:
      - box: {pose: {position: [0.40, -0.10, 0.20]}, size: [0.01, 0.14, 0.05]}
  - name: shelf
    mark: 1
    parts:
      - name: top
        mark: 1
        surface: {center: [0.60, 0.15, 0.20], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.60, 0.15, 0.10]}, size: [0.20, 0.30, 0.20]}
