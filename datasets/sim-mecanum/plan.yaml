# Identification experiments for mecanum-yb designed by omnitune experiment within: |V| <= 19.2 V, body speed <= 0.5 m/s and 3 rad/s, a 6 m x 6 m floor, 900 s in all.
# Record them with the robot on the floor, away from obstacles; simulate plays them.
format: omnitune-plan/1
name: mecanum-yb-identification
seed: 2026
experiments:
  - {kind: wheel_step, motion: v, file: motors/wheel_v.csv, levels: [9.3, 5.5, 9.3], hold: 1, lead: 0.5}
  - {kind: wheel_step, motion: vn, file: motors/wheel_vn.csv, levels: [9.3, 5.5, 9.3], hold: 1, lead: 0.5}
  - {kind: wheel_step, motion: w, file: motors/wheel_w.csv, levels: [19.2, 11.5, 19.2], hold: 1, lead: 0.5}
  - {kind: deadzone, motion: v, file: "deadzone/deadzone_v_{n}.csv", repeat: 2, start: 0.35, step: 0.05, stop: 2.25, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: deadzone, motion: vn, file: "deadzone/deadzone_vn_{n}.csv", repeat: 2, start: 0.35, step: 0.05, stop: 2.25, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: deadzone, motion: w, file: "deadzone/deadzone_w_{n}.csv", repeat: 2, start: 0.35, step: 0.05, stop: 2.25, hold: 0.5, rest: 0.2, lead: 1.0}
  - {kind: body_step, motion: v, file: body/body_v.csv, levels: [0.15, 0.4, 0.15, 0.4], hold: 1, lead: 0.5, controller: {Kc: 1.287, Ti: 0.1233, v_max: 19.2}}
  - {kind: body_step, motion: vn, file: body/body_vn.csv, levels: [-0.15, -0.4, -0.15, -0.4], hold: 1, lead: 0.5, controller: {Kc: 1.287, Ti: 0.1233, v_max: 19.2}}
  - {kind: body_step, motion: w, file: body/body_w.csv, levels: [0.9, 2.4, 0.9, 2.4], hold: 1, lead: 0.5, controller: {Kc: 1.287, Ti: 0.1233, v_max: 19.2}}
