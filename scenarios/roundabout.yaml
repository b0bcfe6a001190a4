name: roundabout
description: Enter a two-lane roundabout from the south, yield to circulating traffic, exit north (highway-env roundabout-v0).
backend: highway
map: roundabout
duration_s: 20
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 16]
command: straight
ego_speed: 8
