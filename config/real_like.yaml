# The real-robot-like model of the experiment's real-* rows (`experiment`, rows
# real-arm-front, real-base-front, real-base-side and their -hold* variants), in one
# file: every parameter with its physical meaning, unit (REP 103: m, rad, s) and the
# paper's evidence for it ("paper" = /work/shared/docs/paper.txt of the project, the
# MBot thesis: §VIII-B arm on the real robot, §VIII-C its discussion, §VIII-E arm +
# base on the real robot, §VIII-F and §IX-A their discussion).
#
# `cargo run --release -- experiment` uses this file as built in; pass another one with
# `--real-like-config FILE`. Every key is required; unknown keys are errors.
#
# Calibrated so that the three rows with the original node's behaviour (goal dropped
# after 0.3 s unseen, end effector from FK, success at the first tick within the
# tolerances) land within ±10 points of the paper's 80 / 90 / 75 % with its failure
# mix — by physically plausible values, not by fitting: see README "Calibration
# against the paper".

# The marker detector: ar_track_alvar on the head camera's 640×480 colour image.
# Paper §VIII: "we integrated an alvar marker detection off-the-shelf component ...
# the camera located on top of Mbot head"; §VIII-B: "alvar marker detection algorithm
# with unstable position and publication rate ... subject to image noise, blur, and
# network delay ... an unstable (shaky) target pose".
detector:
  # σ of the marker position per axis in the camera frame (m). A ~5 cm marker at
  # 0.5–1.5 m: about a pixel of corner noise, 2–5 mm (mostly along the optical axis;
  # one σ for all axes here).
  position_noise: 0.003
  # σ of the marker orientation per axis (rad) (~1°: "shaky").
  orientation_noise: 0.02
  # Detections per second (Hz): alvar on 640×480 at the camera's 30 fps drops to
  # ~15 Hz on the robot's CPU ("unstable ... publication rate").
  detection_rate: 15.0
  # Period jitter as a fraction: the period is uniform in (1 ± jitter)/rate.
  rate_jitter: 0.3
  # Image to tf (s): detection time plus "network delay" (the head computer to the
  # one running the controller).
  latency: 0.1
  # Random drop-outs of the goal marker (motion blur, glare on the printed marker):
  # visible and hidden spells with exponential durations (s); null: none. A frame or
  # two lost every 20 s on average: the paper blames no failure on them, so they are
  # short enough that the 0.3 s hold of the original node rides through almost all.
  dropout:
    mean_visible: 20.0
    mean_hidden: 0.03

# The head camera (DESIGN §4: on the head pan joint at (0.05, 0, 0.765) m, ±π/2;
# robots/mbot.urdf: 0.15 m above it, pitched 35° down).
camera:
  # Full horizontal and vertical field of view (rad): an Asus Xtion-class RGB-D
  # camera, 58° × 45°. Paper §IX-A: "Another issue is limited camera vision".
  field_of_view: [1.012, 0.785]
  # Largest camera-to-marker distance of a detection (m): a ~6 cm printed marker
  # spans ~14 px at 2.5 m with this lens (f ≈ 577 px), about alvar's limit.
  max_range: 2.5
  # Pan joint limits [lower, upper] (rad): the head turns ±90° (DESIGN §4, URDF).
  # The head is aimed at the goal as last reported and stops here. Paper §VIII-F:
  # "During the side grasp, robots starting head position is already close to its
  # limits, what restrict the marker detection ... the marker was out of the camera
  # cone more often than in the case of the front grasping scenario."
  pan_limits: [-1.5708, 1.5708]

# What hides the goal marker: the robot's own collision primitives (robots/mbot.urdf,
# as the simulator places them on the true robot each step). Paper §VIII-C: "the end
# effector hardware part covers marker and the pose is no longer visible for the
# controller"; §VIII-F: "covering marker by robots own mechanical parts more often
# than in the case of front grasping".
occlusion:
  # URDF links whose collision geometry hides a marker behind it. The gripper is the
  # wrist_roll link's finger box (it carries the end effector); the head is not listed
  # (the camera looks out of it).
  links:
    - left_arm_wrist_roll
    - left_arm_wrist_pitch
    - left_arm_elbow_yaw
    - left_arm_elbow_pitch
    - left_arm_shoulder_yaw
    - left_arm_shoulder_pitch
    - left_arm_shoulder_roll
    - left_arm_base_link
    - torso_link
    - base_link
  # Taken off every side of those collision primitives (m): the public Cyton model's
  # collision boxes are envelopes 1–2 cm larger per side than the parts (compare the
  # URDF's visual geometry: gripper 4 × 6 cm against its 7 × 7 cm collision box,
  # shoulder Ø 6 cm against 8–10 cm boxes); the camera sees the parts.
  envelope_margin: 0.015
  # The last metres of the line of sight that are not tested (m): the marker lies on
  # the object's top, the alvar marker's own border.
  marker_clearance: 0.005
  # Whether the arm can hide the end-effector marker of the -hold-marker rows (the
  # hand carrying it never does).
  ee_marker_occluded: true

# The Cyton Gamma 1500's Dynamixel joints. Paper §VIII-B: "Real robot manipulator
# joints suffer from backlash, and noisy encoder angle feedback".
joints:
  # σ of the encoder reading (rad): 2 counts of the Dynamixel MX series' 4096-count
  # (0.088°) encoder.
  encoder_noise: 0.003
  # Backlash dead band (rad): the Dynamixel MX series' gearbox, 20 arcmin (0.33°,
  # its e-Manual's figure); the output lags the motor by up to half of it.
  backlash: 0.0058

# Calibration error between the controller's model and the true robot, drawn per
# trial. Paper §IX-A: "Failures resulted by inaccurate calibration were revealed by
# running Rviz ... robot reached the goal pose, while in the real world end effector
# was slightly shifted with respect to the marker ... robot 'thinks' that the arm is
# in a different position than in it is in reality."
calibration:
  # σ of each joint's zero offset (rad).
  joint_offset: 0.01
  # σ of the camera-mount position error per axis (m).
  camera_position: 0.01
  # σ of the camera-mount orientation error per axis (rad).
  camera_orientation: 0.01

# How a reported success is judged in the three rows compared with the paper
# (real-arm-front, real-base-front, real-base-side; every other row judges the true
# error against the tolerances to the millimetre). The paper's test script counted a
# trial as reached when the robot's own measured error was within 0.05 m / 0.1 rad
# (§VIII: "if the goal pose was reached [before] the timeout, success counter is
# increased"), and its experimenters marked a calibration failure by eye: "running
# Rviz real-world representation, along with the real arm execution ... robot reached
# the goal pose, while in the real world end effector was slightly shifted with
# respect to the marker" (§IX-A). A reported success is a calibration failure when the
# true error exceeds a tolerance by more than what they could see; within that, an
# observer cannot tell it from one just inside the tolerance.
observer:
  # Position (m): about a centimetre — a 6 cm marker next to the gripper in the head
  # camera's image (~12 px per cm at 0.5 m) and in RViz.
  position_resolution: 0.01
  # Orientation (rad): about 3° of the gripper against the marker's edges.
  orientation_resolution: 0.05
