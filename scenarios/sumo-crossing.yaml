name: sumo-crossing
description: "Unsignalized four-way crossing; the ego comes from the side road and must find a gap in busy main-road traffic that does not yield; the command (random per seed) says left, straight or right (SUMO)."
backend: sumo
map: sumo-crossing
duration_s: 20
physics_hz: 10
replan_period_s: 0.5
speed_range: [0, 14]
command: random
ego_speed: 10
road:
  ego_route:
    left: [s_in, w_out]
    straight: [s_in, n_out]
    right: [s_in, e_out]
  ego_depart_pos: 90
traffic:
  vehicles_per_hour_per_lane: 200
  lane_vehicles_per_hour:
    e_in_0: 800
    w_in_0: 800
  turn_weights: {r: 0.25, s: 0.5, l: 0.25}
