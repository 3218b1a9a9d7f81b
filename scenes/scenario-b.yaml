# Scenario B of the paper (Fig. 3 B, Sec. 5), rebuilt from its text.
#
# An open 8 m x 8 m workspace with four propositional regions. p1 and p3 are occupied: box-1 covers
# p1 and box-2 covers p3 (each box 0.8 m square over a 0.5 m region), so the robot's centre cannot
# enter either region until the box is pushed off it. Both boxes start freely movable.
# box-2 stands 2 m to the right of box-1 and 1.0 m higher (0.2 m of floor between their faces):
# pushing box-1 along +x slides it under box-2, into box-2's manipulation region beside its -y face
# (for pushes along +y; regions are as deep as the robot is wide, 0.4 m). Reasoning then
# deactivates that region, and box-1's own region beside its +y face (now under box-2), and both
# boxes become constraint-oriented; pushing box-1 on restores them (INFERENCE).
# The task is the paper's: visit p1, p3, p2 and p4 in that order.
name: scenario-b
workspace: [0.0, 0.0, 8.0, 8.0]
robot:
  model: sphere
  radius: 0.2
  mass: 1.0
  start: [1.5, 2.0, 0.0]
  max_force: 10.0
  max_speed: 1.0
bodies:
  - name: box-1
    movable: true
    box: {center: [3.0, 4.0], size: [0.8, 0.8], height: 0.3, yaw: 0.0}
    mass: 1.0
    friction: 0.5
  - name: box-2
    movable: true
    box: {center: [5.0, 5.0], size: [0.8, 0.8], height: 0.3, yaw: 0.0}
    mass: 1.0
    friction: 0.5
regions:
  - {name: p1, polygon: [[2.75, 3.75], [3.25, 3.75], [3.25, 4.25], [2.75, 4.25]]}
  - {name: p2, polygon: [[6.5, 1.0], [7.3, 1.0], [7.3, 1.8], [6.5, 1.8]]}
  - {name: p3, polygon: [[4.75, 4.75], [5.25, 4.75], [5.25, 5.25], [4.75, 5.25]]}
  - {name: p4, polygon: [[6.5, 6.5], [7.3, 6.5], [7.3, 7.3], [6.5, 7.3]]}
formula: "F (p1 & F (p3 & F (p2 & F p4)))"
