# Scenario A of the paper (Fig. 3 A, Sec. 5), rebuilt from its text.
#
# Four rooms in the corners of a 10 m x 10 m workspace, the robot (green sphere) in the central
# hall. Every room holds one propositional region (yellow in the paper) and no collision-free way
# leads into any of them:
# - room 1 (p1, bottom left) is entered through a channel 0.8 m wide and 1.0 m long; box-1 lies in
#   it lengthwise, 1.0 m long, so it is longer than its entrance is wide. The channel walls fill
#   the box's x-side manipulation regions, so only pushes along y remain: box-1 starts
#   constraint-oriented, and becomes freely movable once pushed into the open room;
# - rooms 2 (p2, bottom right) and 4 (p4, top right) are entered through 0.8 m doors in 0.2 m walls;
#   box-2 and box-3 (0.6 m wide) sit in the doors with 0.1 m to spare on either side: the robot
#   (0.4 m across) cannot pass, and the door jambs fill their x-side manipulation regions;
# - room 3 (p3, top left) is closed by fixed walls: p3 is not accessible (reason "enclosed").
# The task is the paper's: visit p1, then p2, then p3 or p4. Reasoning simplifies it to
# F (p1 & F (p2 & F p4)).
# Boxes: 1 kg on a floor with friction 0.5, i.e. about 4.9 N to slide, below the robot's 10 N.
name: scenario-a
workspace: [0.0, 0.0, 10.0, 10.0]
robot:
  model: sphere
  radius: 0.2
  mass: 1.0
  start: [5.0, 5.0, 0.0]
  max_force: 10.0
  max_speed: 1.0
bodies:
  # room 1: x in [0, 3.2], y in [0, 3.2]; top wall with the channel x in [1.1, 1.9], y in [3.0, 4.0]
  - {name: r1-top-left, movable: false, box: {center: [0.55, 3.1], size: [1.1, 0.2], height: 0.5}}
  - {name: r1-top-right, movable: false, box: {center: [2.55, 3.1], size: [1.3, 0.2], height: 0.5}}
  - {name: r1-channel-left, movable: false, box: {center: [1.0, 3.6], size: [0.2, 1.0], height: 0.5}}
  - {name: r1-channel-right, movable: false, box: {center: [2.0, 3.6], size: [0.2, 1.0], height: 0.5}}
  - {name: r1-side, movable: false, box: {center: [3.1, 1.5], size: [0.2, 3.0], height: 0.5}}
  # room 2: x in [6.8, 10], y in [0, 3.2]; door x in [8.1, 8.9] in the top wall
  - {name: r2-top-left, movable: false, box: {center: [7.45, 3.1], size: [1.3, 0.2], height: 0.5}}
  - {name: r2-top-right, movable: false, box: {center: [9.45, 3.1], size: [1.1, 0.2], height: 0.5}}
  - {name: r2-side, movable: false, box: {center: [6.9, 1.5], size: [0.2, 3.0], height: 0.5}}
  # room 3: x in [0, 3.2], y in [6.8, 10]; closed
  - {name: r3-bottom, movable: false, box: {center: [1.6, 6.9], size: [3.2, 0.2], height: 0.5}}
  - {name: r3-side, movable: false, box: {center: [3.1, 8.5], size: [0.2, 3.0], height: 0.5}}
  # room 4: x in [6.8, 10], y in [6.8, 10]; door x in [8.1, 8.9] in the bottom wall
  - {name: r4-bottom-left, movable: false, box: {center: [7.45, 6.9], size: [1.3, 0.2], height: 0.5}}
  - {name: r4-bottom-right, movable: false, box: {center: [9.45, 6.9], size: [1.1, 0.2], height: 0.5}}
  - {name: r4-side, movable: false, box: {center: [6.9, 8.5], size: [0.2, 3.0], height: 0.5}}
  # the boxes that block the entrances
  - name: box-1
    movable: true
    box: {center: [1.5, 3.5], size: [0.6, 1.0], height: 0.3, yaw: 0.0}
    mass: 1.0
    friction: 0.5
  - name: box-2
    movable: true
    box: {center: [8.5, 3.1], size: [0.6, 0.4], height: 0.3, yaw: 0.0}
    mass: 1.0
    friction: 0.5
  - name: box-3
    movable: true
    box: {center: [8.5, 6.9], size: [0.6, 0.4], height: 0.3, yaw: 0.0}
    mass: 1.0
    friction: 0.5
regions:
  - {name: p1, polygon: [[0.3, 0.3], [1.0, 0.3], [1.0, 1.0], [0.3, 1.0]]}
  - {name: p2, polygon: [[9.0, 0.3], [9.7, 0.3], [9.7, 1.0], [9.0, 1.0]]}
  - {name: p3, polygon: [[0.3, 9.0], [1.0, 9.0], [1.0, 9.7], [0.3, 9.7]]}
  - {name: p4, polygon: [[9.0, 9.0], [9.7, 9.0], [9.7, 9.7], [9.0, 9.7]]}
formula: "F (p1 & F (p2 & F (p3 | p4)))"
