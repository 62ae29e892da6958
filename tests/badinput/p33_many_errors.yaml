schema_version: 1
id: bad
title: bad input
cockpit: ../../procedures/cockpits/a320_single_seat.yaml
steps:
  - {id: a, action: press, component: NOPE}
  - {id: b, action: set, component: FLAP, args: {position: "7"}}
  - {id: c, action: rotate, component: FCU_SPD, args: {detents: 0}}
