# A four-wheeled omnidirectional robot with its wheels in an X (45, 135, 225, 315 deg), after the
# 5DPO Robot@Factory platform (approximate dimensions: wheel centres 0.2 m from the centre,
# 0.1 m wheels, 8 kg; 12 V gear motors, encoders read at 50 Hz).
format: omnitune-robot/1
name: omni4-rf
wheels:
  count: 4
  angles: [45, 135, 225, 315]   # deg, control/kinematics.h convention
  distance: 0.2              # l [m]
  diameter: 0.1              # D [m]
  signs: [1, 1, 1, 1]
  mass: 0.3                  # kg per wheel
  inertia: 3.5e-4            # kg m^2 about the axle
chassis:
  mass: 8.0                  # kg without the wheels
  yaw_inertia: 0.12          # kg m^2
  tilt_inertia: 0.1          # kg m^2
  com_height: 0.08           # m
gearbox:
  ratio: 30
motor:
  resistance: 2.0            # ohm
  torque_constant: 0.012     # N m/A
  back_emf_constant: 0.012   # V s/rad
  rotor_inertia: 3.0e-6      # kg m^2
  viscous_friction: 2.0e-5   # N m s/rad
  coulomb_friction: 0.0035   # N m while turning
  static_friction: 0.0072    # N m to break away (1.2 V)
supply:
  voltage: 12.0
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
