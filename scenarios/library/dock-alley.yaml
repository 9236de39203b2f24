# The alley dock (issue "The alley dock", item 5): forward past the stall, one cusp, reverse in.
name: dock-alley
description: >-
  The default rig docks with the alley dock: the target stall is 3.6 m wide with three
  stalls on each side occupied by parked trailers, the apron is 36 m deep, every body keeps
  0.3 m from them and from the apron's wall. The truck starts at rest in the aisle, tractor
  rear axle 30 m to the left of the slot centre line and 18 m in front of the stall entrance
  line, heading parallel to the dock face towards the slot; it pulls past the stall, swings
  away, stops and reverses with the trailer turning 90° into it. The slot defines the end, so
  there is no goal.
start: {x_m: -30.0, y_m: 18.0, heading_deg: 0.0, hitch_deg: 0.0, steer_deg: 0.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
planner:
  manoeuvre: alley-dock
  min_radius_m: 15.0
  max_legs: 4
  end_hitch_deg: 1.0
  cusp_steering: at-rest
yard:
  clearance_m: 0.3
  apron_depth_m: 36.0
  apron_half_width_m: 60.0
  stalls: {left: 3, right: 3, occupied: [-3, -2, -1, 1, 2, 3], parked: trailer}
