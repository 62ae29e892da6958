schema_version: 1
id: bad
title: bad input
cockpit: ../../procedures/cockpits/a320_single_seat.yaml
steps: [{id: a, action: press, component: AUTOBRAKE_LOW}]
