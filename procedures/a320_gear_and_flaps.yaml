# Landing gear, flaps and speed brake functional test (demo procedure of the quick start).
schema_version: 1
id: a320_gear_and_flaps
title: A320 landing gear, flaps and speed brake lever functional test
cockpit: cockpits/a320_single_seat.yaml
requirements:
  - {id: LG-01, text: "The landing gear lever unlocks, travels and locks at UP and DOWN"}
  - {id: FL-01, text: "The FLAPS lever unlocks and locks in each gate 0, 1, 2, 3, FULL and back through each gate to 0"}
  - {id: SB-01, text: "The speed brake lever unlocks and locks at 1/2, FULL and RET"}
steps:
  - {id: ldg_up, action: set, component: LDG_LEVER, args: {position: UP}, requirement: LG-01}
  - {id: ldg_down, action: set, component: LDG_LEVER, args: {position: DOWN}, requirement: LG-01}
  - {id: flap_1, action: set, component: FLAP, args: {position: "1"}, requirement: FL-01}
  - {id: flap_2, action: set, component: FLAP, args: {position: "2"}, requirement: FL-01}
  - {id: flap_3, action: set, component: FLAP, args: {position: "3"}, requirement: FL-01}
  - {id: flap_full, action: set, component: FLAP, args: {position: FULL}, requirement: FL-01}
  - {id: flap_3_ret, action: set, component: FLAP, args: {position: "3"}, requirement: FL-01,
     note: "retraction one gate at a time, as in service (the validator is trained on single-gate moves)"}
  - {id: flap_2_ret, action: set, component: FLAP, args: {position: "2"}, requirement: FL-01}
  - {id: flap_1_ret, action: set, component: FLAP, args: {position: "1"}, requirement: FL-01}
  - {id: flap_0, action: set, component: FLAP, args: {position: "0"}, requirement: FL-01}
  - {id: sb_half, action: set, component: SPEED_BRAKE, args: {position: "1/2"}, requirement: SB-01}
  - {id: sb_full, action: set, component: SPEED_BRAKE, args: {position: FULL}, requirement: SB-01}
  - {id: sb_ret, action: set, component: SPEED_BRAKE, args: {position: RET}, requirement: SB-01}
