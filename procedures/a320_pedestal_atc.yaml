# Pedestal ATC transponder panel and main-panel toggles.
schema_version: 1
id: a320_pedestal_atc
title: A320 ATC transponder panel, annunciator light and anti-skid switches
cockpit: cockpits/a320_single_seat.yaml
requirements:
  - {id: ATC-01, text: "The ATC code keys and CLR key register a press"}
  - {id: ATC-02, text: "The ATC mode selector and ALT RPTG switch move through their positions"}
  - {id: SW-01, text: "The ANN LT and A/SKID switches move to each position and stay there"}
steps:
  - {id: key_1, action: press, component: ATC_KEY_1, requirement: ATC-01}
  - {id: key_2, action: press, component: ATC_KEY_2, requirement: ATC-01}
  - {id: key_clr, action: press, component: ATC_CLR, args: {force_n: 7}, requirement: ATC-01}
  - {id: mode_on, action: rotate, component: ATC_MODE, args: {detents: 1}, requirement: ATC-02}
  - {id: mode_stby, action: rotate, component: ATC_MODE, args: {detents: -2}, requirement: ATC-02}
  - {id: alt_rptg_off, action: toggle, component: ATC_ALT_RPTG, args: {to: "OFF"}, requirement: ATC-02}
  - {id: alt_rptg_on, action: toggle, component: ATC_ALT_RPTG, args: {to: "ON"}, requirement: ATC-02}
  - {id: ann_lt_test, action: toggle, component: ANN_LT, args: {to: TEST}, requirement: SW-01}
  - {id: ann_lt_dim, action: toggle, component: ANN_LT, args: {to: DIM}, requirement: SW-01}
  - {id: anti_skid_off, action: toggle, component: ANTI_SKID, args: {to: "OFF"}, requirement: SW-01}
  - {id: anti_skid_on, action: toggle, component: ANTI_SKID, args: {to: "ON"}, requirement: SW-01}
