# Pour water from the kettle to the funnel: post-grasp scene. The gripper
# holds the kettle's upright side handle from behind (approach +x, fingers
# closing along y), so turning the hand about its approach axis tilts the
# kettle. The spout points −y and up, so a positive turn (right-handed about
# the approach axis) tips it down. The funnel sits on a 20 cm bottle.
frame: panda_link0
table: {point: [0.5, 0.0, 0.0], normal: [0, 0, 1]}
robot:
  tcp: {position: [0.35, 0.10, 0.22], rpy_deg: [0, 90, 0]}
  gripper: closed
held: {object: kettle, part: handle}
objects:
  - name: kettle
    mark: 1
    parts:
      - name: handle
        mark: 2
        vector: {tail: [0.35, 0.10, 0.18], head: [0.35, 0.10, 0.26]}
      - name: spout
        mark: 3
        vector: {tail: [0.43, 0.03, 0.20], head: [0.43, -0.03, 0.25]}
    collision:
      - cylinder: {pose: {position: [0.43, 0.10, 0.21]}, radius: 0.07, height: 0.16}
  - name: funnel
    mark: 2
    parts:
      - name: mouth
        mark: 1
        surface: {center: [0.50, -0.20, 0.26], normal: [0, 0, 1]}
    collision:
      - cylinder: {pose: {position: [0.50, -0.20, 0.10]}, radius: 0.04, height: 0.20}
      - cylinder: {pose: {position: [0.50, -0.20, 0.23]}, radius: 0.05, height: 0.06}
