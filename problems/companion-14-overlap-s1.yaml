name: companion-14-overlap-s1
description: Layout of the paper's companion SwarmLab code (REFERENCE §1).
units: m
terrain: {x: [-50, 350], y: [-50, 400]}
zones:
  - {center: [37.5, 37.5], radius: 46.40704925526557, weight: 1, profile: linear}
  - {center: [112.5, 37.5], radius: 58.268166253171216, weight: 1, profile: linear}
  - {center: [187.5, 37.5], radius: 39.643100241693034, weight: 1, profile: linear}
  - {center: [262.5, 37.5], radius: 58.20663428937617, weight: 1, profile: linear}
  - {center: [75, 112.5], radius: 42.46581645187455, weight: 1, profile: linear}
  - {center: [150, 112.5], radius: 44.576386234803515, weight: 1, profile: linear}
  - {center: [225, 112.5], radius: 54.378441360861785, weight: 1, profile: linear}
  - {center: [37.5, 187.5], radius: 44.29742561427728, weight: 1, profile: linear}
  - {center: [112.5, 187.5], radius: 47.235027319434685, weight: 1, profile: linear}
  - {center: [187.5, 187.5], radius: 37.89159705532819, weight: 1, profile: linear}
  - {center: [262.5, 187.5], radius: 52.26971958537657, weight: 1, profile: linear}
  - {center: [75, 262.5], radius: 46.9809268655843, weight: 1, profile: linear}
  - {center: [150, 262.5], radius: 42.79109266298974, weight: 1, profile: linear}
  - {center: [225, 262.5], radius: 53.24139004601441, weight: 1, profile: linear}
start: [-32.6, -45.6]
goal: [332.5, 389.5]
altitude: 46
vehicle: swarmlab-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
