schema_version: 1
id: bad
title: bad input
cockpit: ../../procedures/cockpits/a320_single_seat.yaml
steps:
  - {id: up1, action: set, component: LDG_LEVER, args: {position: UP}}
  - {id: up2, action: set, component: LDG_LEVER, args: {position: UP}}
