name: companion-14-fixed
description: Layout of the paper's companion SwarmLab code (REFERENCE §1).
units: m
terrain: {x: [-50, 350], y: [-50, 400]}
zones:
  - {center: [37.5, 37.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [112.5, 37.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [187.5, 37.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [262.5, 37.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [75, 112.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [150, 112.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [225, 112.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [37.5, 187.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [112.5, 187.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [187.5, 187.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [262.5, 187.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [75, 262.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [150, 262.5], radius: 37.5, weight: 1, profile: linear}
  - {center: [225, 262.5], radius: 37.5, weight: 1, profile: linear}
start: [-32.6, -45.6]
goal: [332.5, 389.5]
altitude: 46
vehicle: swarmlab-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
