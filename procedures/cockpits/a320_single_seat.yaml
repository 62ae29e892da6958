# Captain station of the A320 single-seat simulator, as seen from the UR5e mounted on the pilot's seat.
#
# Frame: the UR base frame (the controller's, not ROS base_link). +y points forward to the main instrument panel,
# +x to the captain's left, +z up; the base sits on a plinth on the seat, so the pedestal top is below it (z < 0).
# Every component's +z (normal) points out of its panel along the actuation direction; levers travel along their
# x axis and `offsets_m` gives the handle's displacement in each position. Positions are contact points in metres;
# the TCP is 0.20 m beyond the flange (Hand-E + 3D-printed finger tool), so flange targets stay well inside the
# 850 mm reach. Mechanical figures are within MIL-STD-1472 ranges (buttons/toggles 3-15 N, rotary detents
# 0.1-0.7 N m); lever unlock forces are plausible estimates (no public figures exist).
schema_version: 1
id: a320_single_seat
title: Airbus A320 single-seat simulator, captain station
robot:
  model: UR5e
  tcp_offset_m: 0.20
  home_q_deg: [-90, -100, 110, -100, -90, 0]
workspace:
  min: [-0.85, -0.10, -0.25]
  max: [0.40, 0.75, 0.75]

panels:
  - {id: main_panel, description: "main instrument panel (captain + centre)", center: [-0.25, 0.72, 0.15], size: [1.30, 0.04, 0.50]}
  - {id: fcu, description: "flight control unit on the glareshield", center: [-0.30, 0.63, 0.43], size: [0.60, 0.06, 0.08]}
  - {id: glareshield, description: "glareshield coaming above the FCU", center: [-0.25, 0.66, 0.50], size: [1.30, 0.20, 0.06]}
  - {id: pedestal, description: "centre pedestal (flaps, speed brake, ATC)", center: [-0.50, 0.38, -0.17], size: [0.28, 0.60, 0.10]}

components:
  # ---- centre instrument panel: autobrake push-buttons (latching, lit when armed) ----
  - id: AUTOBRAKE_LO
    name: AUTO/BRK LO
    type: button
    panel: main_panel
    position: [-0.460, 0.694, 0.080]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.022, 0.022, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 25
    params: {travel_m: 0.004, snap_at_m: 0.0025, actuation_force_n: 6.0, snap_drop: 0.35, latching: true, command_force_n: 10}
    state: "off"
  - id: AUTOBRAKE_MED
    name: AUTO/BRK MED
    type: button
    panel: main_panel
    position: [-0.490, 0.694, 0.080]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.022, 0.022, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 25
    params: {travel_m: 0.004, snap_at_m: 0.0025, actuation_force_n: 6.0, snap_drop: 0.35, latching: true, command_force_n: 10}
    state: "off"
  - id: AUTOBRAKE_MAX
    name: AUTO/BRK MAX
    type: button
    panel: main_panel
    position: [-0.520, 0.694, 0.080]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.022, 0.022, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 25
    params: {travel_m: 0.004, snap_at_m: 0.0025, actuation_force_n: 6.0, snap_drop: 0.35, latching: true, command_force_n: 10}
    state: "off"
  # ---- main panel toggles ----
  - id: ANTI_SKID
    name: A/SKID & N/W STRG
    type: switch
    panel: main_panel
    position: [-0.250, 0.690, -0.040]
    normal: [0, -1, 0]
    x_axis: [0, 0, 1]
    body: {size: [0.008, 0.008, 0.010], offset: [0, 0, -0.005]}
    max_force_n: 25
    params: {positions: ["OFF", "ON"], throw_force_n: 5.0, throw_angle_deg: 25, bat_length_m: 0.018, command_force_n: 9}
    state: "ON"
  - id: ANN_LT
    name: ANN LT
    type: switch
    panel: main_panel
    position: [0.050, 0.690, 0.000]
    normal: [0, -1, 0]
    x_axis: [0, 0, 1]
    body: {size: [0.008, 0.008, 0.010], offset: [0, 0, -0.005]}
    max_force_n: 25
    params: {positions: ["DIM", "BRT", "TEST"], throw_force_n: 4.0, throw_angle_deg: 25, bat_length_m: 0.018, command_force_n: 8}
    state: "BRT"
  # ---- FCU rotary knobs (endless encoders with detents) ----
  - id: FCU_SPD
    name: FCU SPD/MACH knob
    type: knob
    panel: fcu
    position: [-0.180, 0.580, 0.430]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.026, 0.026, 0.020], offset: [0, 0, -0.010]}
    max_force_n: 20
    max_torque_nm: 1.5
    params: {detents: 36, detent_angle_deg: 10, detent_torque_nm: 0.25, friction_nm: 0.03, end_stops: false, command_torque_nm: 0.45, diameter_m: 0.024}
    state: 0
  - id: FCU_HDG
    name: FCU HDG/TRK knob
    type: knob
    panel: fcu
    position: [-0.300, 0.580, 0.430]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.026, 0.026, 0.020], offset: [0, 0, -0.010]}
    max_force_n: 20
    max_torque_nm: 1.5
    params: {detents: 36, detent_angle_deg: 10, detent_torque_nm: 0.25, friction_nm: 0.03, end_stops: false, command_torque_nm: 0.45, diameter_m: 0.024}
    state: 0
  - id: FCU_ALT
    name: FCU ALT knob
    type: knob
    panel: fcu
    position: [-0.420, 0.580, 0.430]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.026, 0.026, 0.020], offset: [0, 0, -0.010]}
    max_force_n: 20
    max_torque_nm: 1.5
    params: {detents: 36, detent_angle_deg: 10, detent_torque_nm: 0.30, friction_nm: 0.03, end_stops: false, command_torque_nm: 0.55, diameter_m: 0.024}
    state: 0
  # ---- pedestal: ATC transponder panel ----
  - id: ATC_KEY_1
    name: ATC key 1
    type: button
    panel: pedestal
    position: [-0.420, 0.140, -0.114]
    normal: [0, 0, 1]
    x_axis: [0, 1, 0]
    body: {size: [0.012, 0.012, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 20
    params: {travel_m: 0.002, snap_at_m: 0.0012, actuation_force_n: 3.0, snap_drop: 0.4, latching: false, command_force_n: 6}
    state: "off"
  - id: ATC_KEY_2
    name: ATC key 2
    type: button
    panel: pedestal
    position: [-0.450, 0.140, -0.114]
    normal: [0, 0, 1]
    x_axis: [0, 1, 0]
    body: {size: [0.012, 0.012, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 20
    params: {travel_m: 0.002, snap_at_m: 0.0012, actuation_force_n: 3.0, snap_drop: 0.4, latching: false, command_force_n: 6}
    state: "off"
  - id: ATC_CLR
    name: ATC CLR key
    type: button
    panel: pedestal
    position: [-0.480, 0.140, -0.114]
    normal: [0, 0, 1]
    x_axis: [0, 1, 0]
    body: {size: [0.012, 0.012, 0.006], offset: [0, 0, -0.003]}
    max_force_n: 20
    params: {travel_m: 0.002, snap_at_m: 0.0012, actuation_force_n: 3.0, snap_drop: 0.4, latching: false, command_force_n: 6}
    state: "off"
  - id: ATC_ALT_RPTG
    name: ATC ALT RPTG
    type: switch
    panel: pedestal
    position: [-0.410, 0.100, -0.110]
    normal: [0, 0, 1]
    x_axis: [0, 1, 0]
    body: {size: [0.008, 0.008, 0.010], offset: [0, 0, -0.005]}
    max_force_n: 25
    params: {positions: ["OFF", "ON"], throw_force_n: 5.0, throw_angle_deg: 25, bat_length_m: 0.015, command_force_n: 9}
    state: "ON"
  - id: ATC_MODE
    name: ATC mode selector (STBY/AUTO/ON)
    type: knob
    panel: pedestal
    position: [-0.500, 0.110, -0.100]
    normal: [0, 0, 1]
    x_axis: [0, 1, 0]
    body: {size: [0.030, 0.030, 0.020], offset: [0, 0, -0.010]}
    max_force_n: 20
    max_torque_nm: 2.0
    params: {detents: 3, detent_angle_deg: 45, detent_torque_nm: 0.45, friction_nm: 0.05, end_stops: true, command_torque_nm: 0.8, diameter_m: 0.028}
    state: 1
  # ---- levers ----
  - id: FLAP
    name: FLAPS lever
    type: flap
    panel: pedestal
    position: [-0.580, 0.320, -0.050]
    normal: [0, 0, 1]
    x_axis: [0, -1, 0]
    body: {size: [0.045, 0.025, 0.030], offset: [0, 0, -0.005]}
    max_force_n: 70
    params: {positions: ["0", "1", "2", "3", "FULL"], offsets_m: [0.0, 0.025, 0.050, 0.075, 0.100], gate_force_n: 25, lift_m: 0.012, detent_force_n: 12, friction_n: 4, command_force_n: 38}
    state: "0"
  - id: SPEED_BRAKE
    name: SPEED BRAKE lever
    type: speedbrake
    panel: pedestal
    position: [-0.420, 0.320, -0.060]
    normal: [0, 0, 1]
    x_axis: [0, -1, 0]
    body: {size: [0.040, 0.020, 0.025], offset: [0, 0, -0.005]}
    max_force_n: 60
    params: {positions: ["RET", "1/2", "FULL"], offsets_m: [0.0, 0.040, 0.080], unlock_force_n: 15, lift_m: 0.008, detent_force_n: 8, friction_n: 3, command_force_n: 22}
    state: "RET"
  - id: LDG_LEVER
    name: landing gear lever
    type: ldg
    panel: main_panel
    position: [-0.370, 0.640, 0.130]
    normal: [0, -1, 0]
    x_axis: [0, 0, -1]
    body: {size: [0.040, 0.030, 0.035], offset: [0, 0, 0.0]}
    max_force_n: 90
    params: {positions: ["UP", "DOWN"], offsets_m: [0.0, 0.100], unlock_force_n: 30, pull_out_m: 0.015, spring_force_n: 15, command_force_n: 45}
    state: "DOWN"
