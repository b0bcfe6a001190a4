name: sumo-merge
description: The ego starts on a one-lane on-ramp and must merge into two-lane highway traffic (~30 m/s) through a 250 m acceleration lane (SUMO).
backend: sumo
map: sumo-merge
duration_s: 20
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 30]
command: straight
ego_speed: 20
road:
  ego_route:
    straight: [ramp, hw_acc, hw_out]
  ego_depart_pos: 40
traffic:
  vehicles_per_hour_per_lane: 1000
  lane_vehicles_per_hour:
    ramp_0: 300
    hw_acc_0: 150
