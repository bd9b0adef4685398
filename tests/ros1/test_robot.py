#!/usr/bin/env python3
"""An independent test robot for omnitune_ros1_node (rospy only, nothing of omnitune's).

The body follows the commanded body velocity through a first-order lag (tau, robot frame), its
pose integrated in the odom frame every millisecond of wall time; nav_msgs/Odometry (pose and
robot-frame twist) goes out at --rate Hz. Faults on request: the odometry stops for good
(--stop-after), pauses (--gap-at/--gap-for), or is phased a given time before the node's own
ticks (--before-tick-ms, from the arrival times of its cmd_vel). Every cmd_vel, odometry and reference stamp is
written as one JSON line (wall time in seconds since the robot started) to --out; the run ends
after --duration s or on SIGINT/SIGTERM, and the last line is {"end": ...}.
"""
import argparse
import json
import math
import signal
import sys
import time

import rospy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import String


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", required=True)
    p.add_argument("--x", type=float, default=0.0)
    p.add_argument("--y", type=float, default=0.0)
    p.add_argument("--theta", type=float, default=0.0)
    p.add_argument("--tau", type=float, default=0.1, help="body lag [s]")
    p.add_argument("--rate", type=float, default=25.0, help="odometry rate [Hz]")
    p.add_argument("--duration", type=float, default=30.0, help="s of wall time")
    p.add_argument("--stop-after", type=float, default=-1.0,
                   help="no odometry after this many s from the first cmd_vel (<0: never)")
    p.add_argument("--gap-at", type=float, default=-1.0, help="s after the first cmd_vel")
    p.add_argument("--gap-for", type=float, default=0.0, help="s without odometry")
    p.add_argument("--before-tick-ms", type=float, default=-1.0,
                   help="send odometry this long before the node's tick (<0: free-running)")
    p.add_argument("--node-period", type=float, default=0.04)
    a, _ = p.parse_known_args(rospy.myargv()[1:])

    rospy.init_node("independent_test_robot", disable_signals=True)
    stop = {"now": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    out = open(a.out, "w", buffering=1)  # line-buffered: the test reads it while the robot runs
    t_start = time.monotonic()
    state = {"x": a.x, "y": a.y, "th": a.theta, "v": 0.0, "vn": 0.0, "w": 0.0,
             "cv": 0.0, "cvn": 0.0, "cw": 0.0, "first_cmd": None, "arrivals": []}

    def on_cmd(m):
        now = time.monotonic() - t_start
        state["cv"], state["cvn"], state["cw"] = m.linear.x, m.linear.y, m.angular.z
        if state["first_cmd"] is None and (m.linear.x or m.linear.y or m.angular.z):
            state["first_cmd"] = now
        state["arrivals"].append(now)
        out.write(json.dumps({"cmd": [m.linear.x, m.linear.y, m.angular.z], "t": now,
                              "pose": [state["x"], state["y"], state["th"]]}) + "\n")

    def on_reference(m):
        out.write(json.dumps({"reference_stamp": m.header.stamp.to_sec(), "t": time.monotonic() - t_start}) + "\n")

    def on_state(m):
        out.write(json.dumps({"state": m.data, "t": time.monotonic() - t_start}) + "\n")

    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=50, tcp_nodelay=True)
    rospy.Subscriber("omni_controller/state", String, on_state, queue_size=10)
    rospy.Subscriber("reference", PoseStamped, on_reference, queue_size=50, tcp_nodelay=True)
    pub = rospy.Publisher("odom", Odometry, queue_size=10, tcp_nodelay=True)

    period = 1.0 / a.rate
    next_odom = time.monotonic() - t_start
    last = next_odom
    phase_set = False
    while not stop["now"] and not rospy.is_shutdown():
        now = time.monotonic() - t_start
        if now > a.duration:
            break
        dt = now - last
        last = now
        k = 1.0 - math.exp(-dt / a.tau) if a.tau > 0 else 1.0
        for axis, cmd in (("v", "cv"), ("vn", "cvn"), ("w", "cw")):
            state[axis] += k * (state[cmd] - state[axis])
        c, s = math.cos(state["th"]), math.sin(state["th"])
        state["x"] += (c * state["v"] - s * state["vn"]) * dt
        state["y"] += (s * state["v"] + c * state["vn"]) * dt
        state["th"] += state["w"] * dt
        # Phase the odometry to the node's ticks once 25 commands have shown where they fall.
        if a.before_tick_ms >= 0 and not phase_set and len(state["arrivals"]) >= 25:
            T = a.node_period
            ph = [t % T for t in state["arrivals"][-20:]]
            ref = ph[0]
            ph = sorted((x - ref + T / 2) % T - T / 2 + ref for x in ph)
            tick = ph[len(ph) // 2]
            target = tick - a.before_tick_ms / 1000.0
            base = math.floor(now / T) * T + (target % T)
            while base <= now:
                base += T
            next_odom = base
            period = T
            phase_set = True
        if now >= next_odom:
            first = state["first_cmd"]
            since = now - first if first is not None else -1.0
            stopped = a.stop_after >= 0 and first is not None and since >= a.stop_after
            in_gap = a.gap_at >= 0 and first is not None and a.gap_at <= since < a.gap_at + a.gap_for
            if not stopped and not in_gap:
                m = Odometry()
                m.header.stamp = rospy.Time.now()
                m.header.frame_id = "odom"
                m.child_frame_id = "base_link"
                m.pose.pose.position.x, m.pose.pose.position.y = state["x"], state["y"]
                m.pose.pose.orientation.z = math.sin(state["th"] / 2)
                m.pose.pose.orientation.w = math.cos(state["th"] / 2)
                m.twist.twist.linear.x, m.twist.twist.linear.y = state["v"], state["vn"]
                m.twist.twist.angular.z = state["w"]
                pub.publish(m)
                out.write(json.dumps({"odom": [state["x"], state["y"], state["th"]], "t": now}) + "\n")
            next_odom += period
            if next_odom < now:  # fell behind: keep the grid, skip what was missed
                next_odom += math.ceil((now - next_odom) / period) * period
        time.sleep(0.0005)
    out.write(json.dumps({"end": time.monotonic() - t_start}) + "\n")
    out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
