# Robustness case: the true trailer is 10 % longer than the model, sensors are noisy.
name: paper-mismatch-noise
description: >-
  The paper's task at 0° start heading tracked on a plant whose trailer is 10 % longer than
  the controller's model, with 2 cm / 0.2° measurement noise.
start: {x_m: -10.0, y_m: 10.0, heading_deg: 0.0}
goal: {x_m: 0.0, y_m: 50.0, heading_deg: 90.0, heading_tolerance_deg: 5.0}
slot: {x_m: 0.0, y_m: 0.0, heading_deg: 90.0, width_m: 3.6, depth_m: 16.0}
plant:
  mismatch: {trailer_wheelbase_scale: 1.1}
  noise: {position_m: 0.02, heading_deg: 0.2}
  seed: 1
