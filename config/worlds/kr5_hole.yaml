# A square hole for the KUKA KR5 holding a peg (robot kuka_kr5_peg, a cylinder 20 mm across):
# the peg-in-hole of hybrid force/position control (notes 001). A plate 3 cm thick, made of
# four boxes around a square hole 21 mm wide (0.5 mm of clearance each side of the peg, no
# chamfer), centred at x = 0, y = 0.6 m, lies on a table whose top, z = 0.39 m, is the hole's
# bottom: the hole's rim is at z = 0.42 m. Stiffer than kr5_table (1e5 N/m: 0.1 mm under 10 N,
# small beside the clearance), with the same friction.
frame: base_link
objects:
  - name: table
    shape: box
    size: [1.2, 0.5, 0.05]
    pose: {xyz: [0.0, 0.75, 0.365]}
    stiffness: 1.0e+5
    damping: 1.0e+2
    friction: 0.5
  - name: wall_minus_y     # the hole's side at y = 0.6 - 0.0105
    shape: box
    size: [0.1, 0.0395, 0.03]
    pose: {xyz: [0.0, 0.56975, 0.405]}
    stiffness: 1.0e+5
    damping: 1.0e+2
    friction: 0.5
  - name: wall_plus_y      # at y = 0.6 + 0.0105
    shape: box
    size: [0.1, 0.0395, 0.03]
    pose: {xyz: [0.0, 0.63025, 0.405]}
    stiffness: 1.0e+5
    damping: 1.0e+2
    friction: 0.5
  - name: wall_minus_x     # at x = -0.0105, between the two above
    shape: box
    size: [0.0395, 0.021, 0.03]
    pose: {xyz: [-0.03025, 0.6, 0.405]}
    stiffness: 1.0e+5
    damping: 1.0e+2
    friction: 0.5
  - name: wall_plus_x      # at x = +0.0105
    shape: box
    size: [0.0395, 0.021, 0.03]
    pose: {xyz: [0.03025, 0.6, 0.405]}
    stiffness: 1.0e+5
    damping: 1.0e+2
    friction: 0.5
