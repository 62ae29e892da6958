schema_version: 1
id: bad
title: bad input
cockpit: c01_unknown_type.yaml
steps: [{id: a, action: press, component: AUTOBRAKE_LO}]
