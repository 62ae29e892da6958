schema_version: 1
id: bad
title: bad input
cockpit: ../../procedures/cockpits/a320_single_seat.yaml
steps: [{id: "1 st", action: press, component: AUTOBRAKE_LO}]
