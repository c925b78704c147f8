name: paper-fig10-overlap
description: 'Paper Fig. 10 (top): overlapping zones along the diagonal; Algorithm 2''s arcs cross other
  zones.'
units: m
terrain: {x: [0, 300], y: [0, 300]}
zones:
  - {center: [75, 112.5], radius: 40, weight: 1, profile: linear}
  - {center: [110, 85], radius: 35, weight: 1, profile: linear}
  - {center: [175, 165], radius: 40, weight: 1, profile: linear}
  - {center: [215, 205], radius: 30, weight: 1, profile: linear}
  - {center: [255, 250], radius: 22, weight: 1, profile: linear}
start: [0, 0]
goal: [300, 300]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
