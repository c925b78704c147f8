name: delivery-corridor
description: 'A 4 km delivery corridor east of Ottawa''s centre: three thunderstorm cells (linear, weight
  2), busy airspace (quadratic) and a bird colony (polygon, uniform, weight 0.5).'
units: m
terrain: {x: [0, 4000], y: [-600, 600]}
zones:
  - {center: [900, 100], radius: 250, weight: 2, profile: linear}
  - {center: [1500, -150], radius: 300, weight: 2, profile: linear}
  - {center: [2600, 50], radius: 350, weight: 2, profile: linear}
  - {center: [2000, 400], radius: 200, weight: 1, profile: quadratic}
  - {polygon: [[3200, -120], [3500, -200], [3600, 50], [3300, 180]], weight: 0.5, profile: uniform}
start: [0, 0]
goal: [4000, 0]
altitude: 60
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
origin: {lat: 45.4215, lon: -75.6972, alt: 70}
