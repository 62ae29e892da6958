# A UR5e with a Robotiq Hand-E and the 3D-printed finger tool, in front of the A320 single-seat simulator.
# Copy this file for your cell and check every value against the pendant before the first run
# (see docs/real-robot.md, "What to check first").
schema_version: 1
id: example-ur5e-hande
description: Example cell; the values are typical, not measured on your robot.

robot:
  host: 192.168.1.10          # must match the host in --robot ur://HOST?station=THIS_FILE
  model: UR5e
  # serial_number: "20235500001"  # uncomment to refuse running on any other arm

tool:
  name: Robotiq Hand-E + 3D-printed finger tool
  # Flange -> TCP pose [x, y, z, rx, ry, rz] (m, rotation vector). The planner models the TCP straight along
  # the flange z, so x, y and the rotation must be 0 and z must equal the cockpit's robot.tcp_offset_m.
  tcp_offset: [0.0, 0.0, 0.200, 0.0, 0.0, 0.0]
  payload_kg: 1.10            # Hand-E ~1.0 kg + coupling + finger tool: weigh yours
  payload_cog_m: [0.0, 0.0, 0.055]

gripper:
  type: hande                 # Robotiq URCap socket on the controller
  port: 63352
  timeout_s: 2.0
  activation_timeout_s: 10.0
  move_timeout_s: 5.0

motion:
  speed_factor: 0.25          # ceiling: no streamed joint may exceed 25 % of 180 deg/s
  servo_lookahead_s: 0.1      # servoJ lookahead, 0.03-0.2 s
  servo_gain: 300             # servoJ gain, 100-2000

force:
  max_force_n: 40             # station ceiling (the F/T sensor range is 50 N)
  max_torque_nm: 3.0
  damping: 0.005              # forceModeSetDamping, 0-1
  gain_scaling: 1.0           # forceModeSetGainScaling, at most 1 here

connection:
  watchdog_min_hz: 10         # the controller stops the program if no command arrives for 100 ms
  connect_attempts: 3
  connect_retry_s: 2.0
