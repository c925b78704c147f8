name: prohibited-first-40s
description: 'An event area prohibited for the first 40 s of the flight across the route, a farm and a
  town beside it: wait for it to open, or go round (past the farm or the town).'
units: m
terrain: {x: [0, 600], y: [-350, 350]}
zones:
  - {center: [300, 0], radius: 120, weight: 1, profile: linear, hard: true, active: [[0, 40]], name: event area, restriction: PROHIBITED}
  - {center: [300, 175], radius: 60, weight: 1, profile: linear, name: farm}
  - {center: [300, -190], radius: 80, weight: 1, profile: linear, name: town}
start: [0, 0]
goal: [600, 0]
altitude: 40
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
