name: plume-release
description: 'A chemical release: a plume of three truncated Gaussian zones (profile gaussian, density
  w exp(-d²/(2 sigma²)) inside r) drifting east from the source at (120, 100), wider and weaker downwind,
  and a school (linear profile) south of the corridor; the drone flies west to east across the plume''s
  path.'
units: m
terrain: {x: [0, 400], y: [0, 200]}
zones:
  - {center: [120, 100], radius: 30, weight: 3, profile: gaussian, sigma: 10}
  - {center: [175, 110], radius: 45, weight: 2, profile: gaussian, sigma: 18}
  - {center: [240, 122], radius: 60, weight: 1, profile: gaussian}
  - {center: [300, 55], radius: 25, weight: 1, profile: linear}
start: [0, 100]
goal: [400, 100]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
