# Put the spoon into the cup: post-grasp scene. The spoon is held by its
# handle, horizontal; the bowl end (head) points +x. The cup is 10 cm tall.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.40, 0.05, 0.20], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: spoon, part: handle}
objects:
  - name: spoon
    mark: 2
    parts:
      - name: handle
        mark: 2
        vector: {tail: [0.35, 0.05, 0.20], head: [0.50, 0.05, 0.20]}
      - name: bowl
        mark: 3
        surface: {center: [0.53, 0.05, 0.20], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.44, 0.05, 0.20]}, size: [0.18, 0.012, 0.004]}
  - name: cup
    mark: 1
    parts:
      - name: rim
        mark: 1
        surface: {center: [0.55, -0.15, 0.10], normal: [0, 0, 1]}
    collision:
      - cylinder: {pose: {position: [0.55, -0.15, 0.05]}, radius: 0.04, height: 0.10}
