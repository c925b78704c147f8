name: paper-fig10-sparse
description: 'Paper Fig. 10 (bottom): pairwise disjoint zones; Algorithm 2 has zero risk (Theorem 5).'
units: m
terrain: {x: [0, 300], y: [0, 300]}
zones:
  - {center: [60, 60], radius: 25, weight: 1, profile: linear}
  - {center: [130, 120], radius: 30, weight: 1, profile: linear}
  - {center: [200, 210], radius: 28, weight: 1, profile: linear}
  - {center: [255, 250], radius: 18, weight: 1, profile: linear}
  - {center: [220, 80], radius: 35, weight: 1, profile: linear}
  - {center: [80, 220], radius: 30, weight: 1, profile: linear}
start: [0, 0]
goal: [300, 300]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
