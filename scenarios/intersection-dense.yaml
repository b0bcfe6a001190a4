name: intersection-dense
description: "The unprotected crossing at rush hour; aggressive priority traffic arrives almost every second from every arm (highway-env intersection-v0)."
backend: highway
map: intersection
duration_s: 15
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 10]
command: random
traffic:
  other_vehicles_type: highway_env.vehicle.behavior.AggressiveVehicle
  initial_vehicle_count: 16
  spawn_probability: 0.9
