schema_version: 1
id: bad
title: bad input
cockpit: cockpits/nowhere.yaml
steps: [{id: a, action: press, component: AUTOBRAKE_LO}]
