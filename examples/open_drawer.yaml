# Open the drawer: post-grasp scene. The gripper holds the drawer's bar
# handle (along y) from the front, approach +x, fingers closing along z. The
# drawer front faces the robot (normal −x). The held "object" is the drawer:
# its parts move with the hand.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.58, 0.0, 0.15], rpy_deg: [90, 0, 90]}
  gripper: closed
held: {object: drawer, part: handle}
objects:
  - name: drawer
    mark: 1
    parts:
      - name: front
        mark: 1
        surface: {center: [0.60, 0.0, 0.15], normal: [-1, 0, 0]}
      - name: handle
        mark: 2
        vector: {tail: [0.58, -0.05, 0.15], head: [0.58, 0.05, 0.15]}
    collision:
      # Only the front panel: the drawer's body slides inside the cabinet.
      - box: {pose: {position: [0.60, 0.0, 0.15]}, size: [0.01, 0.30, 0.10]}
  - name: cabinet
    mark: 2
    parts:
      - name: top
        mark: 3
        surface: {center: [0.75, 0.0, 0.30], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.79, 0.0, 0.15]}, size: [0.32, 0.34, 0.30]}
