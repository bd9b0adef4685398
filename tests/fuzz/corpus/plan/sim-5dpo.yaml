# The default simulated dataset (omnitune-plan/1): open-loop wheel steps, closed-loop body steps
# and dead-zone staircases of the calibrated 5DPO robot (plant/robots/5dpo-msl.yaml), in the
# layout of the authors' real logs. Regenerate with the command in README.md.
format: omnitune-plan/1
name: sim-5dpo
seed: 2024
experiments:
  # Open-loop wheel voltage steps [V on the most loaded wheel]: from rest to the high level
  # (above the dead zone), then steps between two non-zero levels while the robot moves.
  - kind: wheel_step
    motion: v
    file: motors/run_pwm_v.csv
    levels: [4.7, 2.8, 4.7]
    hold: 1.5
    lead: 0.4
  - kind: wheel_step
    motion: vn
    file: motors/run_pwm_vn.csv
    levels: [6.6, 4.1, 6.6]
    hold: 1.5
    lead: 0.4
  - kind: wheel_step
    motion: w
    file: motors/run_pwm_w.csv
    levels: [4.4, 1.7, 4.4]
    hold: 1.5
    lead: 0.4
  # Closed-loop body-velocity reference steps (wheel PI + dead-zone compensation at 100 Hz).
  - kind: body_step
    motion: v
    file: body/v.csv
    levels: [0.25, 0.75, 0.25, 0.75]
    hold: 1.0
    lead: 0.4
  - kind: body_step
    motion: vn
    file: body/vn.csv
    levels: [-0.25, -0.75, -0.25, -0.75]
    hold: 1.0
    lead: 0.4
  - kind: body_step
    motion: w
    file: body/w.csv
    levels: [1.0, 3.0, 1.0, 3.0]
    hold: 1.0
    lead: 0.4
  # Dead-zone staircases: each level held, then back to 0 V; two trials per motion.
  - kind: deadzone
    motion: v
    file: deadzone/deadzone_v_{n}.txt
    repeat: 2
    start: 3.0
    step: 0.1
    stop: 4.0
    hold: 0.5
    rest: 0.2
    lead: 1.0
  - kind: deadzone
    motion: vn
    file: deadzone/deadzone_vn_{n}.txt
    repeat: 2
    start: 3.0
    step: 0.1
    stop: 4.0
    hold: 0.5
    rest: 0.2
    lead: 1.0
  - kind: deadzone
    motion: w
    file: deadzone/deadzone_w_{n}.txt
    repeat: 2
    start: 1.2
    step: 0.1
    stop: 2.2
    hold: 0.5
    rest: 0.2
    lead: 1.0
