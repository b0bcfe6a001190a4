name: highway
description: Four-lane motorway in dense traffic (highway-env highway-v0); keep up with traffic, change lanes safely.
backend: highway
map: highway
duration_s: 30
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 30]
command: straight
ego_speed: 25
road:
  lanes_count: 4
traffic:
  vehicles_count: 40
  vehicles_density: 1.3
