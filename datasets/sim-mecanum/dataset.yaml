# Recorded in the Bullet simulation by omnitune simulate --robot mecanum-yb.yaml --plan plan.yaml
# (robot 'mecanum-yb', plan 'mecanum-yb-identification', seed 2026).
format: omnitune-dataset/1
name: mecanum-yb-identification
simulated_robot: '../../plant/robots/mecanum-yb.yaml'  # the robot the logs come from: pipeline validates on it
robot:
  kinematics: mecanum
  half_length: 0.235
  half_width: 0.15
  roller_angles: [45, -45, -45, 45]
  wheel_diameter: 0.1
  wheel_signs: [1, 1, 1, 1]
channels:
  V1: pwm1 * vbatt / 255
  V2: pwm2 * vbatt / 255
  V3: pwm3 * vbatt / 255
  V4: pwm4 * vbatt / 255
  w1: o1 * 2 * _pi / 13312 / 0.02
  w2: o2 * 2 * _pi / 13312 / 0.02
  w3: o3 * 2 * _pi / 13312 / 0.02
  w4: o4 * 2 * _pi / 13312 / 0.02
experiments:
  - kind: wheel_step
    motion: v
    file: motors/wheel_v.csv
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: wheel_step
    motion: vn
    file: motors/wheel_vn.csv
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: wheel_step
    motion: w
    file: motors/wheel_w.csv
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: v
    file: deadzone/deadzone_v_1.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: v
    file: deadzone/deadzone_v_2.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: vn
    file: deadzone/deadzone_vn_1.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: vn
    file: deadzone/deadzone_vn_2.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: w
    file: deadzone/deadzone_w_1.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: deadzone
    motion: w
    file: deadzone/deadzone_w_2.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    input: [V1, V2, V3, V4]
    output: [w1, w2, w3, w4]
  - kind: body_step
    motion: v
    file: body/body_v.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    body_velocity: [w1, w2, w3, w4]
    input: v_ref
    output: v
  - kind: body_step
    motion: vn
    file: body/body_vn.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    body_velocity: [w1, w2, w3, w4]
    input: vn_ref
    output: vn
  - kind: body_step
    motion: w
    file: body/body_w.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, enc4, pwm1, pwm2, pwm3, pwm4, w_ref1, w_ref2, w_ref3, w_ref4, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 13312 / 0.02
      w2: enc2 * 2 * _pi / 13312 / 0.02
      w3: enc3 * 2 * _pi / 13312 / 0.02
      w4: enc4 * 2 * _pi / 13312 / 0.02
    body_velocity: [w1, w2, w3, w4]
    input: w_ref
    output: w
