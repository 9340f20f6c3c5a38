# Put the eraser into the drawer: post-grasp scene. The eraser (6 cm) is held
# by its protective sleeve, lying flat; the drawer is open, its bottom 8 cm
# above the table.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.45, 0.0, 0.15], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: eraser, part: cover}
objects:
  - name: eraser
    mark: 2
    parts:
      - name: cover
        mark: 3
        surface: {center: [0.44, 0.0, 0.14], normal: [0, 0, 1]}
      - name: body
        mark: 4
        surface: {center: [0.47, 0.0, 0.14], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.45, 0.0, 0.14]}, size: [0.06, 0.025, 0.012]}
  - name: drawer
    mark: 1
    parts:
      - name: interior
        mark: 1
        surface: {center: [0.60, 0.20, 0.08], normal: [0, 0, 1]}
      - name: front
        mark: 2
        surface: {center: [0.48, 0.20, 0.10], normal: [-1, 0, 0]}
    collision:
      - box: {pose: {position: [0.60, 0.20, 0.07]}, size: [0.24, 0.30, 0.02]}
      - box: {pose: {position: [0.48, 0.20, 0.10]}, size: [0.02, 0.30, 0.08]}
