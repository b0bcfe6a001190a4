name: sumo-merge-dense
description: "The SUMO on-ramp merge in heavy traffic; the ego must merge from a busy ramp into a two-lane highway carrying 1,600 vehicles per hour per lane, without cutting anyone off (SUMO)."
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
  vehicles_per_hour_per_lane: 1600
  lane_vehicles_per_hour:
    ramp_0: 500
    hw_acc_0: 300
