# A table under the KUKA KR5 in front of it, and a box on it.
# Example 1 takes the tool from its start [0.001, 0.560, 0.790] by [-0.3, 0.2, -0.3] to
# [-0.299, 0.760, 0.490] m; the table top is 0.10 m below that goal, at z = 0.39 m, so a
# tool coming down from the goal meets it. The box stands on the table between the start
# and the goal of Example 1, so a path from one to the other has to go around it.
frame: base_link
objects:
  - name: table
    shape: box
    size: [1.2, 0.5, 0.05]
    pose: {xyz: [0.0, 0.75, 0.365]}
    stiffness: 1.0e4
    damping: 1.0e2
    friction: 0.5
  - name: box
    shape: box
    size: [0.1, 0.1, 0.25]
    pose: {xyz: [-0.1, 0.7, 0.515]}
    friction: 0.4
