name: hard-nofly
description: 'Hard no-fly zones are obstacles, never penalties: a prohibited event area across the line
  ST (every strategy goes round it or reports infeasible, naming EVT-1), a heliport whose ceiling (20
  m) is below the flight (it does not block), a crane zone active only later (planned as always active)
  and a soft residential zone (the only risk counted).'
units: m
terrain: {x: [0, 400], y: [0, 200]}
zones:
  - {center: [150, 100], radius: 40, weight: 1, profile: linear, hard: true, identifier: EVT-1, name: stadium event, restriction: PROHIBITED}
  - {center: [260, 95], radius: 30, weight: 1, profile: linear, ceiling: 20, hard: true, identifier: HEL-2, name: hospital heliport (up to 20 m), restriction: PROHIBITED}
  - {center: [330, 70], radius: 20, weight: 1, profile: linear, hard: true, active: [[600, 3600]], identifier: CRN-3, name: 'crane, from 10 min after departure', restriction: PROHIBITED}
  - {center: [300, 135], radius: 25, weight: 0.2, profile: linear, name: residential}
start: [0, 100]
goal: [400, 100]
altitude: 30
vehicle: rpg-quad
objective: {risk: 1, time: 1, energy: 0, per: distance}
