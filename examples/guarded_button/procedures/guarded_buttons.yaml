schema_version: 1
id: guarded_buttons
title: Guarded push-buttons latch and release
cockpit: guard_panel.yaml
requirements:
  - {id: GB-01, text: "Each guarded push-button latches when pressed through its guard and releases when pressed again"}
steps:
  - {id: eng1_on, action: press, component: ENG1_MASTER_PB, requirement: GB-01}
  - {id: eng2_on, action: press, component: ENG2_MASTER_PB, requirement: GB-01}
  - {id: eng1_off, action: press, component: ENG1_MASTER_PB, requirement: GB-01}
