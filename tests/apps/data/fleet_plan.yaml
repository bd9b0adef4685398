# A short plan for the fleet tests: one wheel step experiment and one dead-zone staircase, both of
# the rotation w (about 16 simulated seconds per robot).
format: omnitune-plan/1
name: fleet-short
seed: 7
experiments:
  - kind: wheel_step
    motion: w
    file: motors/w.csv
    levels: [4.4, 1.7, 4.4]
    hold: 1.5
    lead: 0.4
  - kind: deadzone
    motion: w
    file: deadzone/w_{n}.txt
    repeat: 1
    start: 1.3
    step: 0.1
    stop: 2.8
    hold: 0.5
    rest: 0.2
    lead: 0.5
