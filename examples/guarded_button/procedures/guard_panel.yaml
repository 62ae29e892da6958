# A one-panel cockpit with two guarded push-buttons, for the example plugin.
schema_version: 1
id: guard_panel
title: Guarded push-button test panel
robot: {model: UR5e, tcp_offset_m: 0.20, home_q_deg: [-90, -100, 110, -100, -90, 0]}
workspace: {min: [-0.85, -0.10, -0.25], max: [0.40, 0.75, 0.75]}
panels:
  - {id: panel, center: [-0.25, 0.72, 0.15], size: [1.0, 0.04, 0.5]}
components:
  - id: ENG1_MASTER_PB
    type: guarded_button
    panel: panel
    position: [-0.300, 0.690, 0.100]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.030, 0.030, 0.010], offset: [0, 0, -0.005]}
    max_force_n: 30
    params: {travel_m: 0.004, snap_at_m: 0.0025, actuation_force_n: 8.0, snap_drop: 0.35, latching: true,
             command_force_n: 14, bore_diameter_m: 0.016, recess_m: 0.004, cap_size_m: 0.012}
    state: "off"
  - id: ENG2_MASTER_PB
    type: guarded_button
    panel: panel
    position: [-0.360, 0.690, 0.100]
    normal: [0, -1, 0]
    x_axis: [-1, 0, 0]
    body: {size: [0.030, 0.030, 0.010], offset: [0, 0, -0.005]}
    max_force_n: 30
    params: {travel_m: 0.004, snap_at_m: 0.0025, actuation_force_n: 8.0, snap_drop: 0.35, latching: true,
             command_force_n: 14, bore_diameter_m: 0.016, recess_m: 0.004, cap_size_m: 0.012}
    state: "off"
