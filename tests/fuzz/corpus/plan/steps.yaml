format: omnitune-plan/1
name: fuzz
seed: 3
experiments:
  - kind: wheel_step
    motion: w
    file: motors/w_{n}.csv
    repeat: 2
    levels: [4.4, 1.7]
    hold: 0.5
    lead: 0.2
  - kind: body_step
    motion: v
    file: body/v.csv
    levels: [0.25, 0.5]
    hold: 0.5
  - kind: deadzone
    motion: w
    file: dz.csv
    start: 0.5
    step: 0.1
    stop: 2.0
    hold: 0.3
