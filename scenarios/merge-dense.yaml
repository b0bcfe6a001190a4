name: merge-dense
description: "A busy on-ramp merge; a dense stream of aggressive ramp vehicles cuts in around the ego while main-road traffic keeps the ego boxed in (highway-env merge)."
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
  other_vehicles_type: highway_env.vehicle.behavior.AggressiveVehicle
  vehicles_count: 12
  main_speed: 22
  ramp_vehicles: 6
  ramp_offset: 40
  ramp_spacing: 15
