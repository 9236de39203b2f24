# The paper's Table 1 at the other end of its start-heading range (30°).
name: paper-heading-30
description: The paper's perpendicular task with the tractor starting at 30° heading.
start: {x_m: -10.0, y_m: 10.0, heading_deg: 30.0}
goal: {x_m: 0.0, y_m: 50.0, heading_deg: 90.0, heading_tolerance_deg: 5.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
