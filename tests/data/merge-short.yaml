name: merge-short
description: A 6-second merge for fast tests.
backend: highway
map: merge
duration_s: 6
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 30]
command: straight
ego_speed: 25
road:
  lanes_count: 2
traffic:
  vehicles_count: 6
  ramp_vehicles: 4
  ramp_spacing: 22
