name: paper-fig4-strip
description: 'Paper Figs. 3-5: a strip of width 1 between two parallel lines with a handful of zones;
  free entry and exit (Algorithm 1, Corollary 3).'
units: m
terrain: {x: [0, 10], y: [0, 1]}
zones:
  - {center: [1.2, 0.35], radius: 0.3, weight: 1, profile: linear}
  - {center: [2.6, 0.8], radius: 0.35, weight: 1, profile: linear}
  - {center: [4, 0.2], radius: 0.25, weight: 1, profile: linear}
  - {center: [5.1, 0.55], radius: 0.4, weight: 1, profile: linear}
  - {center: [6.7, 0.9], radius: 0.3, weight: 1, profile: linear}
  - {center: [8.3, 0.4], radius: 0.35, weight: 1, profile: linear}
  - {center: [9.4, -0.05], radius: 0.2, weight: 1, profile: linear}
start: {x: x_min}
goal: {x: x_max}
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
