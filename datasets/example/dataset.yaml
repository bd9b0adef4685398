# A small synthetic dataset written by scripts/make-example-dataset (known models, see there).
format: omnitune-dataset/1
name: example
robot:
  kinematics: omni3
  wheel_distance: 0.191367
  wheel_diameter: 0.098566
  wheel_signs: [-1, -1, -1]
channels:
  V1: pwm1 * vbatt / 1023
  V2: pwm2 * vbatt / 1023
  w1: o1 * 2 * _pi / 12288 / 0.01
  w2: o2 * 2 * _pi / 12288 / 0.01
experiments:
  - kind: wheel_step
    motion: v
    file: wheel_v.csv
    input: [V1, V2]
    output: [w1, w2]
  - kind: body_step
    motion: v
    file: body_v.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    body_velocity: [w1, w2, w3]
    input: v_ref
    output: v
  - kind: deadzone
    motion: w
    file: dz_w.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      V1: pwm1 * vbatt / 1023
      V2: pwm2 * vbatt / 1023
      V3: pwm3 * vbatt / 1023
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2, V3]
    output: [w1, w2, w3]
