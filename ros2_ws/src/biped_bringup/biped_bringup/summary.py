"""summary.json of a run, computed from its recording alone."""
from __future__ import annotations

import numpy as np
from mcap_ros2.reader import read_ros2_messages

from biped_bringup.play import bag_file

EXIT_MEANING = {0: "completed", 2: "failed", 3: "aborted: a peer went silent",
                4: "aborted: bad input from a peer", 130: "interrupted"}


def summarize(result, scenario) -> dict:
    """Outcome, steps, distance, speeds, forces and timing of a run (DESIGN.md section 9)."""
    path = bag_file(result.bag)
    forces, feet, hips, status = [], [], [], None
    for message in read_ros2_messages(str(path), topics=["/leader/wrench", "/footstep",
                                                         "/odom", "/biped/status"]):
        topic, msg = message.channel.topic, message.ros_msg
        if topic == "/leader/wrench":
            f = msg.wrench.force
            forces.append((message.log_time_ns * 1e-9, f.x, f.y, f.z))
        elif topic == "/footstep":
            p = msg.pose.position
            feet.append((message.log_time_ns * 1e-9, p.x, p.y))
        elif topic == "/odom":
            p = msg.pose.pose.position
            hips.append((message.log_time_ns * 1e-9, p.x, p.y))
        else:
            status = {kv.key: kv.value for kv in msg.status[0].values}
            status["message"] = msg.status[0].message
    forces, feet, hips = (np.array(x) if x else np.zeros((0, 4)) for x in (forces, feet, hips))
    sim_time = float((status or {}).get("sim_time", hips[-1, 0] if len(hips) else 0.0))
    state = (status or {}).get("state", "unknown")
    step_speeds = []
    if len(feet) >= 2:
        for (t0, *_), (t1, *_) in zip(feet[:-1], feet[1:]):
            inside = (hips[:, 0] >= t0) & (hips[:, 0] <= t1)
            if inside.sum() >= 2:
                segment = hips[inside]
                step_speeds.append(float(np.linalg.norm(segment[-1, 1:3] - segment[0, 1:3])
                                         / (segment[-1, 0] - segment[0, 0])))
    return {
        "scenario": scenario.name,
        "outcome": EXIT_MEANING.get(result.plant_code, f"exit code {result.plant_code}"),
        "completed": result.plant_code == 0 and state == "finished",
        "failure": None if state == "finished" else {
            "state": state, "reason": (status or {}).get("failure"),
            "time": float((status or {}).get("sim_time", "nan")),
            "message": (status or {}).get("message")},
        "steps": int(len(feet)),
        "sim_time": sim_time,
        "distance": float(np.linalg.norm(hips[-1, 1:3] - hips[0, 1:3])) if len(hips) else 0.0,
        "final_speed": step_speeds[-1] if step_speeds else None,
        "max_hand_force": float(np.linalg.norm(forces[:, 1:], axis=1).max())
        if len(forces) else None,
        "wall_time": result.wall_time,
        "real_time_factor": sim_time / result.wall_time if result.wall_time > 0 else None,
        "domain_id": result.domain_id,
        "exit_codes": result.codes,
    }
