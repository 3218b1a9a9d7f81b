# OMPL's LTLWithTriangulation demo (demos/LTLWithTriangulation.cpp), rebuilt as a car scene.
#
# The demo plans for a kinematic car in [0, 2] x [0, 2] (SE(2) bounds), with one obstacle, the
# rectangle (0, 0.9)-(1.1, 1.1), and three propositions, p0 (0.9, 0.3)-(1.1, 0.5),
# p1 (1.5, 1.6)-(1.6, 1.7) and p2 (0.2, 1.7)-(0.3, 1.8). Controls (v, ω) lie in [-0.5, 0.5]^2, a
# propagation step is 0.025 s and the car starts at (0.2, 0.2), yaw 0. The task is a co-safe
# sequence automaton "visit p2, then p0" with a safety automaton "never visit p1": in our syntax
# F (p2 & F p0) & G !p1. No collision-free way is blocked: the car goes round the obstacle's
# right end (x > 1.1) to reach p2 and back.
name: car-ltl-demo
workspace: [0.0, 0.0, 2.0, 2.0]
robot:
  model: car
  radius: 0.0
  start: [0.2, 0.2, 0.0]
  max_speed: 0.5
bodies:
  - {name: obstacle, movable: false, box: {center: [0.55, 1.0], size: [1.1, 0.2], height: 0.5}}
regions:
  - {name: p0, polygon: [[0.9, 0.3], [1.1, 0.3], [1.1, 0.5], [0.9, 0.5]]}
  - {name: p1, polygon: [[1.5, 1.6], [1.6, 1.6], [1.6, 1.7], [1.5, 1.7]]}
  - {name: p2, polygon: [[0.2, 1.7], [0.3, 1.7], [0.3, 1.8], [0.2, 1.8]]}
formula: "F (p2 & F p0) & G !p1"
