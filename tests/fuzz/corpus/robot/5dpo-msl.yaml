# The 5DPO Middle Size League robot of the paper (three omni wheels), calibrated so that the
# simulated open-loop steps and dead-zone staircases give the paper's Tables 1-2 (see
# docs/plant.md): wheel K ~ 2.76 rad/s/V, tau ~ 0.25 s (v, vn) and 0.12 s (w), dead zones
# ~ 3.5 / 3.5 / 1.6 V. The differences between motions come from the chassis mass versus its yaw
# inertia reflected to the wheels and from the roller friction, which only translations excite.
format: omnitune-robot/1
name: 5dpo-msl
wheels:
  count: 3
  angles: [-60, 60, 180]     # deg, control/kinematics.h convention
  distance: 0.191367         # l [m]
  diameter: 0.098566         # D [m]
  signs: [-1, -1, -1]        # measured speed = sign * (eq. 3-4 speed)
  mass: 0.4                  # kg per wheel
  inertia: 6.0e-4            # kg m^2 about the axle (wheel alone)
chassis:
  mass: 25.0                 # kg without the wheels
  yaw_inertia: 0.815         # kg m^2 about the vertical axis
  tilt_inertia: 0.6          # kg m^2 about the horizontal axes
  com_height: 0.1            # m
gearbox:
  ratio: 12
motor:                       # motor side, before the gearbox
  resistance: 0.6706         # ohm (winding, driver, wiring)
  torque_constant: 0.027779  # N m/A
  back_emf_constant: 0.027779  # V s/rad
  rotor_inertia: 1.4e-5      # kg m^2
  viscous_friction: 1.0e-4   # N m s/rad
  coulomb_friction: 0.03148  # N m while turning (0.76 V at standstill)
  static_friction: 0.06752   # N m to break away (1.63 V: the dead zone of w)
supply:
  voltage: 28.2              # V (battery)
  pwm_max: 1023
  vbatt_resolution: 0.05     # V, logged battery voltage quantum
  vbatt_noise: 0.0           # V
encoder:
  pulses_per_rev: 1024       # per motor turn: 12288 ticks per wheel turn
  sample_period: 0.01        # s (100 Hz)
  glitch_missed: 0.005       # a read returns 0, its ticks come with the next read
  glitch_double: 0.002       # a read returns twice the count
floor:
  friction: 0.8              # along the rolling direction
  roller_friction: 0.070     # along the axle (passive rollers), while sliding
  roller_static_friction: 0.19  # to break the rollers away
  friction_spread: 0.05      # relative std of the dry frictions between runs
physics:
  step: 0.001                # s (1 kHz)
  solver_iterations: 8        # Bullet solver iterations while moving
  rest_solver_iterations: 40  # near rest, where the dry frictions must stick
