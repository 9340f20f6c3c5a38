# Press the button with the stick: post-grasp scene. The 25 cm stick is held
# 5 cm from its back end, horizontal along +x; the button sits on a 3 cm box.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.40, 0.0, 0.25], rpy_deg: [180, 0, 0]}
  gripper: closed
held: {object: stick, part: shaft}
objects:
  - name: stick
    mark: 1
    parts:
      - name: shaft
        mark: 1
        vector: {tail: [0.35, 0.0, 0.25], head: [0.60, 0.0, 0.25]}
    collision:
      - cylinder: {pose: {position: [0.475, 0.0, 0.25], rpy_deg: [0, 90, 0]}, radius: 0.008, height: 0.25}
  - name: button
    mark: 2
    parts:
      - name: top
        mark: 2
        surface: {center: [0.55, 0.20, 0.035], normal: [0, 0, 1]}
    collision:
      - box: {pose: {position: [0.55, 0.20, 0.015]}, size: [0.08, 0.08, 0.03]}
      - cylinder: {pose: {position: [0.55, 0.20, 0.0325]}, radius: 0.015, height: 0.005}
