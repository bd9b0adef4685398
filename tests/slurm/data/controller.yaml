format: omnitune-controller/1
robot: {kinematics: omni3, wheel_distance: 0.191367, wheel_diameter: 0.098566, wheel_signs: [-1, -1, -1]}
wheel_pi:   {K: 2.7374, tau: 0.2087, L: 0.0, tau_cl: 0.1392, Kc: 0.5480, Ti: 0.2087, period: 0.01, v_max: 24.0}
dead_zone:  {V0: 1.3030, Vd: 0.5212}
pose:
  period: 0.04
  settling_time: 0.7
  v:  {K: 1.0, tau: 0.1212, Kc: 5.4176, Td: 0.0745}
  vn: {K: 1.0, tau: 0.1057, Kc: 4.7225, Td: 0.0473}
  w:  {K: 1.0, tau: 0.0908, Kc: 4.0598, Td: 0.0128}
feedforward: {mode: full, time_window: 0.40}   # full | velocity | none | paper
