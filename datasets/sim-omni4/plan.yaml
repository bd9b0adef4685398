# Identification experiments for omni4-rf designed by omnitune experiment within: |V| <= 9.6 V, body speed <= 0.5 m/s and 3 rad/s, a 6 m x 6 m floor, 900 s in all.
# Record them with the robot on the floor, away from obstacles; simulate plays them.
format: omnitune-plan/1
name: omni4-rf-identification
seed: 2026
experiments:
  - {kind: wheel_step, motion: v, file: motors/wheel_v.csv, levels: [4.4, 2.6, 4.4], hold: 1.2, lead: 0.5}
  - {kind: wheel_step, motion: vn, file: motors/wheel_vn.csv, levels: [4.4, 2.6, 4.4], hold: 1.2, lead: 0.5}
  - {kind: wheel_step, motion: w, file: motors/wheel_w.csv, levels: [6.7, 4, 6.7], hold: 1.2, lead: 0.5}
  - {kind: deadzone, motion: v, file: "deadzone/deadzone_v_{n}.csv", repeat: 2, start: 0.6, step: 0.1, stop: 3.6, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: deadzone, motion: vn, file: "deadzone/deadzone_vn_{n}.csv", repeat: 2, start: 0.6, step: 0.1, stop: 3.6, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: deadzone, motion: w, file: "deadzone/deadzone_w_{n}.csv", repeat: 2, start: 0.6, step: 0.1, stop: 3.6, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: body_step, motion: v, file: body/body_v.csv, levels: [0.15, 0.4, 0.15, 0.4], hold: 1, lead: 0.5, controller: {Kc: 0.69, Ti: 0.141, v_max: 9.6}}
  - {kind: body_step, motion: vn, file: body/body_vn.csv, levels: [-0.15, -0.4, -0.15, -0.4], hold: 1, lead: 0.5, controller: {Kc: 0.69, Ti: 0.141, v_max: 9.6}}
  - {kind: body_step, motion: w, file: body/body_w.csv, levels: [0.9, 2.4, 0.9, 2.4], hold: 1, lead: 0.5, controller: {Kc: 0.69, Ti: 0.141, v_max: 9.6}}
