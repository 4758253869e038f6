# A table fixed in the world (odom), 1 m ahead of a robot that starts at the odom origin:
# the experiment's table-base-on scene (src/sim/scenario.rs: 0.6 m deep, 0.9 m wide,
# solid from the floor to its top at 0.40 m, near edge at x = 1.0 m). Sizes are full
# box extents (m); the pose is the box centre in `frame` (m, rad).
#   roslaunch whole_body_servo mbot.launch scene:=$(rospack find whole_body_servo)/config/scenes/table.yaml
#   roslaunch whole_body_servo sim.launch scene:=.../table.yaml   (the simulated world)
static_obstacles:
  - name: table
    frame: odom
    shape: box
    size: [0.6, 0.9, 0.40]
    pose: {xyz: [1.3, 0.0, 0.20], rpy: [0.0, 0.0, 0.0]}
