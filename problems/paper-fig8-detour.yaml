name: paper-fig8-detour
description: 'Paper Fig. 8: one zone across the line ST; Algorithm 2 leaves ST and follows the perimeter,
  clockwise or counter-clockwise.'
units: m
terrain: {x: [0, 200], y: [0, 100]}
zones:
  - {center: [100, 55], radius: 30, weight: 1, profile: linear}
start: [0, 50]
goal: [200, 50]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
