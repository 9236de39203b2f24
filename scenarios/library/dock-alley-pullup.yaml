# The alley dock at the end of a dead-end aisle (issue "The alley dock", item 2: more legs when
# one cusp is not enough).
name: dock-alley-pullup
description: >-
  The target stall is the last one of a dead-end aisle: the aisle's end wall stands 2.1 m
  from the slot's centre line (0.3 m beyond the slot's far side), so the truck cannot pull
  past the stall. Three stalls on the near side hold parked trailers, the apron is 36 m
  deep, every body keeps 0.3 m from them and from the walls. The truck stops in the aisle,
  tractor rear axle 30 m before the slot's centre line and 12 m in front of the stall
  entrance line, heading towards the end wall. One cusp cannot dock from there: the forward
  leg that swings the trailer round in line with the slot needs more run than the 30 m
  before the end wall leaves. The planner backs up a few metres first, then drives forward
  to a cusp near the end wall and reverses into the stall (three legs, two cusps).
start: {x_m: -30.0, y_m: 12.0, heading_deg: 0.0, hitch_deg: 0.0, steer_deg: 0.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
planner:
  manoeuvre: alley-dock
  min_radius_m: 15.0
  max_legs: 4
  end_hitch_deg: 1.0
  cusp_steering: at-rest
yard:
  clearance_m: 0.3
  # the drivable area (world, counter-clockwise): the apron up to the end wall at x = 2.1 m,
  # the three near-side stalls; the target slot is added to it
  boundary: [[2.1, 36.0], [-60.0, 36.0], [-60.0, 0.0], [-12.6, 0.0], [-12.6, -16.0],
             [1.8, -16.0], [1.8, 0.0], [2.1, 0.0]]
  stalls: {width_m: 3.6, left: 3, right: 0, occupied: [1, 2, 3], parked: trailer}
