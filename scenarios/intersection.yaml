name: intersection
description: Unprotected four-way crossing with priority traffic; the command (random per seed) says left, straight or right (highway-env intersection-v0).
backend: highway
map: intersection
duration_s: 15
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 10]
command: random
traffic:
  initial_vehicle_count: 10
  spawn_probability: 0.6
