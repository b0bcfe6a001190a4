# The evaluation grid behind the README leaderboard (run by benchmarks/leaderboard_grid.sh).
agents: [pdm-closed, idm, constant-velocity]
scenarios: [highway, merge, roundabout, intersection, sumo-merge, sumo-intersection]
episodes: 50
first_seed: 1000
workers: 2
