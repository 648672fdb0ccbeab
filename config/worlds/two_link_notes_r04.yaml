# The obstacle of notes 003 ("Obstacles in configuration space") for the two-link arm
# (l1 = l2 = 1 m): the smaller variant, a circle of radius 0.4 m at (-1, 1) in the arm's plane.
# two_link_planar.urdf puts the notes' plane upright: their x is base_link's x, their y is
# base_link's z, and the arm moves in the plane y = 0. The circle is a cylinder normal to
# that plane (rpy turns its z axis onto -y), 0.5 m long, centred on the plane.
frame: base_link
objects:
  - name: notes_obstacle
    shape: cylinder
    radius: 0.4
    length: 0.5
    pose: {xyz: [-1.0, 0.0, 1.0], rpy: [1.5707963267948966, 0.0, 0.0]}
