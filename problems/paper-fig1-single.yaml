name: paper-fig1-single
description: 'Paper Fig. 1: one rectilinear crossing of one circular zone, at distance h = 10 m from its
  source.'
units: m
terrain: {x: [0, 100], y: [-50, 50]}
zones:
  - {center: [50, 10], radius: 30, weight: 1, profile: linear}
start: [0, 0]
goal: [100, 0]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
