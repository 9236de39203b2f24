# The paper's Table 1: perpendicular parking of a tractor-semitrailer, start heading 0°.
name: paper-perpendicular
description: >-
  The paper's perpendicular parking task (Table 1): tractor rear axle at (-10, 10) heading 0°,
  forward leg to (0, 50) heading 90° ± 5° in front of a slot whose entrance is at the origin,
  R >= 15 m; then straighten and reverse the trailer into the slot.
vehicle:
  tractor_wheelbase_m: 3.8
  coupling_offset_m: 0.3
  trailer_wheelbase_m: 10.0
  max_steer_deg: 35.0
  max_steer_rate_deg_s: 25.0
  max_hitch_deg: 60.0
  forward_speed_kmh: 10.0
  reverse_speed_kmh: 4.0
  max_accel_mps2: 0.5
  tractor: {length_m: 6.2, width_m: 2.5, rear_overhang_m: 1.0}
  trailer: {length_m: 13.6, width_m: 2.55, rear_overhang_m: 2.4}
start: {x_m: -10.0, y_m: 10.0, heading_deg: 0.0, hitch_deg: 0.0, steer_deg: 0.0}
goal: {x_m: 0.0, y_m: 50.0, heading_deg: 90.0, heading_tolerance_deg: 5.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
planner:
  model: hybrid
  continuity: g2
  min_radius_m: 15.0
  max_sharpness_per_m2: null
  weights: {length: 1.0, heading: 10.0, smoothness: 1.0}
tracker:
  dt_s: 0.1
  horizon: 30
  solver: ipopt
plant:
  mismatch: {tractor_wheelbase_scale: 1.0, coupling_offset_scale: 1.0, trailer_wheelbase_scale: 1.0}
  noise: {position_m: 0.0, heading_deg: 0.0, steer_deg: 0.0}
  seed: 0
