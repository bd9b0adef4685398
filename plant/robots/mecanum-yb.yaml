# A four-wheeled mecanum robot after the KUKA youBot omnidirectional base (approximate
# dimensions: wheels 0.235 m ahead of and behind the centre, 0.15 m to each side, 0.1 m mecanum
# wheels with rollers at 45 deg in an X, 20 kg; 24 V gear motors, encoders read at 50 Hz).
# Wheels in the order front-left, front-right, rear-left, rear-right; each rolls the robot
# forward (+X) at a positive speed.
format: omnitune-robot/1
name: mecanum-yb
wheels:
  kinematics: mecanum
  half_length: 0.235         # m, centre to the front and rear axles
  half_width: 0.15           # m, centre to the wheels' planes
  roller_angles: 45          # deg: +45 front-left and rear-right, -45 front-right and rear-left
  diameter: 0.1              # D [m]
  signs: [1, 1, 1, 1]
  mass: 0.4                  # kg per wheel
  inertia: 5.0e-4            # kg m^2 about the axle
chassis:
  mass: 20.0                 # kg without the wheels
  yaw_inertia: 0.5           # kg m^2
  tilt_inertia: 0.35         # kg m^2
  com_height: 0.08           # m
gearbox:
  ratio: 26
motor:
  resistance: 3.0            # ohm
  torque_constant: 0.03      # N m/A
  back_emf_constant: 0.03    # V s/rad
  rotor_inertia: 1.0e-5      # kg m^2
  viscous_friction: 3.0e-5   # N m s/rad
  coulomb_friction: 0.004    # N m while turning
  static_friction: 0.0075    # N m to break away
supply:
  voltage: 24.0
  pwm_max: 255
  vbatt_resolution: 0.05
  vbatt_noise: 0.0
encoder:
  pulses_per_rev: 512
  sample_period: 0.02
  glitch_missed: 0.005
  glitch_double: 0.002
floor:
  friction: 0.8
  roller_friction: 0.07
  roller_static_friction: 0.19
  friction_spread: 0.05
physics:
  step: 0.002
  solver_iterations: 8
  rest_solver_iterations: 40
