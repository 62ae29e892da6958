# FCU knobs through their detents and the autobrake push-buttons.
schema_version: 1
id: a320_fcu_autobrake
title: A320 FCU selector knobs and autobrake push-buttons
cockpit: cockpits/a320_single_seat.yaml
requirements:
  - {id: FCU-01, text: "The FCU SPD, HDG and ALT knobs click through their detents in both directions"}
  - {id: AB-01, text: "The AUTO/BRK LO, MED and MAX push-buttons latch when pressed and release when pressed again"}
steps:
  - {id: spd_up_1, action: rotate, component: FCU_SPD, args: {detents: 1}, requirement: FCU-01}
  - {id: hdg_left_2, action: rotate, component: FCU_HDG, args: {detents: -2}, requirement: FCU-01}
  - {id: alt_up_3, action: rotate, component: FCU_ALT, args: {detents: 3}, requirement: FCU-01}
  - {id: alt_down_2, action: rotate, component: FCU_ALT, args: {detents: -2}, requirement: FCU-01}
  - {id: ab_lo, action: press, component: AUTOBRAKE_LO, requirement: AB-01}
  - {id: ab_med, action: press, component: AUTOBRAKE_MED, requirement: AB-01}
  - {id: ab_max, action: press, component: AUTOBRAKE_MAX, requirement: AB-01}
  - {id: ab_max_off, action: press, component: AUTOBRAKE_MAX, requirement: AB-01, retries: 1,
     note: "second press releases the latch"}
