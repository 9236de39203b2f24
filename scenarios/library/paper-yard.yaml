# The paper's task (as paper-perpendicular) in a dock yard: 3.6 m stalls, three occupied each side.
name: paper-yard
description: >-
  The paper's perpendicular parking task (Table 1, start heading 0°) in a dock yard: the slot
  is one of seven 3.6 m stalls, the three neighbours on each side hold parked trailers, every
  body keeps 0.3 m from them and from the apron's wall, and the apron is as deep as the
  paper's manoeuvre needs (straightening only as far as the trailer needs).
start: {x_m: -10.0, y_m: 10.0, heading_deg: 0.0, hitch_deg: 0.0, steer_deg: 0.0}
goal: {x_m: 0.0, y_m: 50.0, heading_deg: 90.0, heading_tolerance_deg: 5.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
tracker:
  # The trailer's rear stops 1.3 m before the back wall: the clearance plus what a trailer
  # 10 % (1 m) longer than the controller's model would reach beyond the nominal stop.
  stop_margin_m: 1.3
yard:
  clearance_m: 0.3
  apron_depth_m: 77.0
  apron_half_width_m: 25.0
  stalls: {width_m: 3.6, left: 3, right: 3, occupied: [-3, -2, -1, 1, 2, 3], parked: trailer}
