#!/usr/bin/env python3
"""An independent motor-level test robot for omnitune_ros1_node's plan mode (rospy only).

Three omni wheels at -60, 60 and 180 deg (--wheel-distance, --wheel-diameter); each motor a
first-order response to the voltage above a dead zone (--gain rad/s/V, --tau s, --dead-zone V),
integrated here at 1 kHz of wall time. Every --period s (wall clock) it publishes the encoder
ticks of the last period (std_msgs/Int64MultiArray on wheel_ticks, --ticks-per-rev) and the
odometry of the body (nav_msgs/Odometry on odom: the pose integrated from the wheel speeds
through the forward kinematics), and applies the latest wheel_voltages. Faults on request: the
reads stop after --stop-after s from the first non-zero voltage; --drift m/s adds a drift along x
to the odometry. Every voltage message is one JSON line in --out; the last line is {"end": ...}.
"""
import argparse
import json
import math
import signal
import time

import rospy
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray, Int64MultiArray


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", required=True)
    p.add_argument("--gain", type=float, default=2.7)
    p.add_argument("--tau", type=float, default=0.15)
    p.add_argument("--dead-zone", type=float, default=1.5)
    p.add_argument("--wheel-distance", type=float, default=0.191367)
    p.add_argument("--wheel-diameter", type=float, default=0.098566)
    p.add_argument("--ticks-per-rev", type=float, default=12288.0)
    p.add_argument("--period", type=float, default=0.01)
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--stop-after", type=float, default=-1.0)
    p.add_argument("--drift", type=float, default=0.0)
    a, _ = p.parse_known_args(rospy.myargv()[1:])

    rospy.init_node("independent_motor_robot", disable_signals=True)
    stop = {"now": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    out = open(a.out, "w", buffering=1)
    angles = [math.radians(d) for d in (-60.0, 60.0, 180.0)]
    r = 0.5 * a.wheel_diameter
    volts = [0.0, 0.0, 0.0]
    speed = [0.0, 0.0, 0.0]      # wheel speeds [rad/s]
    angle = [0.0, 0.0, 0.0]      # wheel angles [rad]
    read = [0, 0, 0]             # ticks at the last read
    pose = [0.0, 0.0, 0.0]
    first = {"t": None}
    t0 = time.monotonic()

    def on_volts(m):
        now = time.monotonic() - t0
        if len(m.data) == 3:
            volts[:] = list(m.data)
            if first["t"] is None and any(abs(v) > 0 for v in m.data):
                first["t"] = now
        out.write(json.dumps({"t": now, "volts": list(m.data)}) + "\n")

    rospy.Subscriber("wheel_voltages", Float64MultiArray, on_volts, queue_size=100, tcp_nodelay=True)
    ticks_pub = rospy.Publisher("wheel_ticks", Int64MultiArray, queue_size=10)
    odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
    dt = 0.001
    next_read = time.monotonic() + a.period
    last = time.monotonic()
    while not stop["now"] and not rospy.is_shutdown() and time.monotonic() - t0 < a.duration:
        now = time.monotonic()
        while last + dt <= now:
            last += dt
            for i in range(3):
                v = volts[i]
                drive = v - math.copysign(a.dead_zone, v) if abs(v) > a.dead_zone else 0.0
                speed[i] += dt / a.tau * (a.gain * drive - speed[i])
                angle[i] += speed[i] * dt
            # Body velocity from the wheel speeds (least squares of the wheels' rim speeds).
            vx = vy = w = 0.0
            for i in range(3):
                rim = r * speed[i]
                vx += -math.sin(angles[i]) * rim * 2.0 / 3.0
                vy += math.cos(angles[i]) * rim * 2.0 / 3.0
                w += rim / (3.0 * a.wheel_distance)
            c, s = math.cos(pose[2]), math.sin(pose[2])
            pose[0] += (c * vx - s * vy + a.drift) * dt
            pose[1] += (s * vx + c * vy) * dt
            pose[2] += w * dt
        if now >= next_read:
            next_read += a.period
            if a.stop_after >= 0 and first["t"] is not None and now - t0 - first["t"] > a.stop_after:
                time.sleep(0.001)
                continue
            ticks = [int(math.floor(angle[i] / (2.0 * math.pi) * a.ticks_per_rev)) for i in range(3)]
            m = Int64MultiArray()
            m.data = [ticks[i] - read[i] for i in range(3)]
            read[:] = ticks
            ticks_pub.publish(m)
            o = Odometry()
            o.header.stamp = rospy.Time.now()
            o.header.frame_id = "odom"
            o.pose.pose.position.x, o.pose.pose.position.y = pose[0], pose[1]
            o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(pose[2] / 2), math.cos(pose[2] / 2)
            odom_pub.publish(o)
        time.sleep(0.0005)
    out.write(json.dumps({"end": time.monotonic() - t0}) + "\n")
    out.close()


if __name__ == "__main__":
    main()
