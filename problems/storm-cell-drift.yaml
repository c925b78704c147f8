name: storm-cell-drift
description: 'A thunderstorm cell (a soft risk zone, linear) drifting north at 12 m/s and growing 0.5
  m/s across the route (assumed nowcast-like track), and a town south of the route (linear): cross the
  cell, cross ahead of it, wait for it to pass, or go round.'
units: m
terrain: {x: [0, 600], y: [-450, 450]}
zones:
  - {center: [300, -380], radius: 120, weight: 1, profile: linear, velocity: [0, 12], growth: 0.5, name: storm cell}
  - {center: [300, -170], radius: 70, weight: 1, profile: linear, name: town}
start: [0, 0]
goal: [600, 0]
altitude: 40
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
