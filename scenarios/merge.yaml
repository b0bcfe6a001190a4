name: merge
description: Two-lane road with on-ramp vehicles merging in around the ego and main-road traffic at the ego's speed (highway-env merge).
backend: highway
map: merge
duration_s: 18
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 30]
command: straight
ego_speed: 25
road:
  lanes_count: 2
traffic:
  vehicles_count: 8
  main_speed: 25
  ramp_vehicles: 3
  ramp_offset: 30
  ramp_spacing: 30
