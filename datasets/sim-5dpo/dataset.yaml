# Recorded in the Bullet simulation by omnitune simulate --robot 5dpo-msl.yaml --plan plan.yaml
# (robot '5dpo-msl', plan 'sim-5dpo', seed 2024).
format: omnitune-dataset/1
name: sim-5dpo
simulated_robot: '../../plant/robots/5dpo-msl.yaml'  # the robot the logs come from: pipeline validates on it
robot:
  kinematics: omni3
  wheel_distance: 0.191367
  wheel_diameter: 0.098566
  wheel_signs: [-1, -1, -1]
channels:
  V1: pwm1 * vbatt / 1023
  V2: pwm2 * vbatt / 1023
  V3: pwm3 * vbatt / 1023
  w1: o1 * 2 * _pi / 12288 / 0.01
  w2: o2 * 2 * _pi / 12288 / 0.01
  w3: o3 * 2 * _pi / 12288 / 0.01
experiments:
  - kind: wheel_step
    motion: v
    file: motors/run_pwm_v.csv
    input: [V1, V2]
    output: [w1, w2]
  - kind: wheel_step
    motion: vn
    file: motors/run_pwm_vn.csv
    input: [V1, V2, V3]
    output: [w1, w2, w3]
  - kind: wheel_step
    motion: w
    file: motors/run_pwm_w.csv
    input: [V1, V2, V3]
    output: [w1, w2, w3]
  - kind: body_step
    motion: v
    file: body/v.csv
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
  - kind: body_step
    motion: vn
    file: body/vn.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    body_velocity: [w1, w2, w3]
    input: vn_ref
    output: vn
  - kind: body_step
    motion: w
    file: body/w.csv
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    body_velocity: [w1, w2, w3]
    input: w_ref
    output: w
  - kind: deadzone
    motion: v
    file: deadzone/deadzone_v_1.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2]
    output: [w1, w2]
  - kind: deadzone
    motion: v
    file: deadzone/deadzone_v_2.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2]
    output: [w1, w2]
  - kind: deadzone
    motion: vn
    file: deadzone/deadzone_vn_1.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2, V3]
    output: [w1, w2, w3]
  - kind: deadzone
    motion: vn
    file: deadzone/deadzone_vn_2.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2, V3]
    output: [w1, w2, w3]
  - kind: deadzone
    motion: w
    file: deadzone/deadzone_w_1.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2, V3]
    output: [w1, w2, w3]
  - kind: deadzone
    motion: w
    file: deadzone/deadzone_w_2.txt
    read:
      header: false
      columns: [t, enc1, enc2, enc3, pwm1, pwm2, pwm3, w_ref1, w_ref2, w_ref3, v_ref, vn_ref, w_ref, vbatt]
    channels:
      w1: enc1 * 2 * _pi / 12288 / 0.01
      w2: enc2 * 2 * _pi / 12288 / 0.01
      w3: enc3 * 2 * _pi / 12288 / 0.01
    input: [V1, V2, V3]
    output: [w1, w2, w3]
