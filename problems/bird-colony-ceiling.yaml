name: bird-colony-ceiling
description: 'A bird colony (a soft risk zone, linear) up to 60 m, on the route of a flight allowed between
  20 and 120 m (start and goal at 20 m), with a town and a farm beside it: cross it, climb over, or go
  round.'
units: m
terrain: {x: [0, 600], y: [-300, 300]}
zones:
  - {center: [300, 0], radius: 110, weight: 1, profile: linear, ceiling: 60, name: bird colony}
  - {center: [300, -170], radius: 70, weight: 1, profile: linear, name: town}
  - {center: [300, 190], radius: 60, weight: 1, profile: linear, name: farm}
start: [0, 0]
goal: [600, 0]
altitude: {min: 20, max: 120}
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
