# A wall in front of the KUKA KR5 (its face at y = 0.85 m, beyond Example 1's goal at
# y = 0.76 m) and the floor under the robot's base (z = -0.1 m, the base box's underside).
frame: base_link
objects:
  - name: wall
    shape: box
    size: [2.0, 0.1, 2.0]
    pose: {xyz: [0.0, 0.9, 0.9]}
    stiffness: 5.0e4
    damping: 2.0e2
    friction: 0.3
  - name: floor
    shape: plane
    pose: {xyz: [0.0, 0.0, -0.1]}
