"""
summary.json of a run, computed from its recording alone.

The plant's exit code is used where the record cannot say how the run ended: a killed plant,
a record that could not be written.
"""
from __future__ import annotations

import json
import math
import signal

from biped_description.clearance import clearance
from biped_description.params import load_params
from biped_record.exit_codes import ExitCode
from biped_record.reader import open_record
from biped_record.refusals import read_refused
from biped_record.step_measures import per_step_speeds
from mcap_ros2.decoder import DecoderFactory
import numpy as np

#: The outcome of a run, in a few words, by the plant's exit code.
EXIT_MEANING = {ExitCode.FINISHED: "completed", ExitCode.FAILED: "failed",
                ExitCode.PEER_SILENT: "aborted: a peer went silent",
                ExitCode.BAD_INPUT: "aborted: bad input from a peer",
                ExitCode.INTERNAL_ERROR: "aborted: internal error in the plant",
                ExitCode.RECORD_WRITE_FAILED: "aborted: the record could not be written",
                ExitCode.INTERRUPTED: "interrupted"}


def outcome(code: int) -> str:
    if code < 0:
        return f"aborted: the plant was killed ({signal.Signals(-code).name})"
    return EXIT_MEANING.get(code, f"exit code {code}")


#: The failure of a run stopped before the plant's first tick: no record says so.
INTERRUPTED_BEFORE_TICKING = {
    "state": "aborted", "reason": "interrupted", "time": 0.0,
    "message": "interrupted by a signal to biped run before the plant's first tick"}


def _interrupted_before_ticking(result) -> bool:
    return getattr(result, "interrupted", False) and not getattr(result, "started", True)


def run_outcome(result) -> str:
    """Return the outcome in a few words: the exit code's, unless the plant never ticked."""
    if _interrupted_before_ticking(result):
        return "interrupted before the plant's first tick"
    return outcome(result.plant_code)


def _ended_unrecorded(code: int, sim_time: float, result=None) -> dict | None:
    """
    Return the failure of a run whose end the record cannot hold, from the plant's exit code.

    That is a run stopped before the plant's first tick, one whose plant was killed, or
    whose record could not be written.
    """
    if _interrupted_before_ticking(result):
        return dict(INTERRUPTED_BEFORE_TICKING)
    if code < 0:
        return {"state": "aborted", "reason": "killed", "time": sim_time,
                "message": f"the plant was killed by {signal.Signals(-code).name} and did "
                           f"not finalize its record; the last recorded tick is at "
                           f"{sim_time:.3f} s"}
    if code == ExitCode.RECORD_WRITE_FAILED:
        return {"state": "aborted", "reason": "record_write_failed", "time": sim_time,
                "message": "the plant could not write its record (disk full or file size "
                           f"limit; its log says which); the record ends at {sim_time:.3f} s"}
    return None


def strict(value):
    """``value`` with every NaN or infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, dict):
        return {key: strict(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(item) for item in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def summary_json(summary: dict) -> str:
    """Return the text of summary.json: strict JSON (no NaN, no Infinity)."""
    return json.dumps(strict(summary), indent=2, allow_nan=False) + "\n"


TOPICS = ("/leader/wrench", "/footstep", "/odom", "/hand/odom", "/leader/intended_pose",
          "/biped/status")


def _statistics(values: np.ndarray) -> dict | None:
    if not len(values):
        return None
    return {"mean": float(values.mean()), "rms": float(np.sqrt(np.mean(values ** 2))),
            "max": float(values.max()), "final": float(values[-1])}


def _pacing(status: dict | None, sim_time: float, scenario) -> dict | None:
    """
    Return how a run paced to the wall clock kept pace (from the plant's last status).

    The ticks, the late ones, the lateness percentiles and the worst [s], and the drift: how far
    behind the wall clock the run ended [s]. Return None for a run that was not paced.
    """
    if not status or "overruns" not in status:
        return None
    pacing = {"ticks": round(sim_time * scenario.control_rate),
              "overruns": int(status["overruns"]),
              "worst_lateness": float(status["worst_lateness"])}
    for key in ("lateness_p50", "lateness_p90", "lateness_p99", "lateness_p999", "drift"):
        if key in status:
            pacing[key] = float(status[key])
    return pacing


REFUSED_BY = "refused_by_"


def _commands(status: dict | None) -> dict | None:
    """
    Count a live leader's commands the plant heard and recorded (None: no live leader).

    The plant records the latest command of each tick, so ``heard - recorded`` were replaced
    by a later one within a tick (a flood, or a source faster than the control rate).
    """
    if "commands_heard" not in (status or {}):
        return None
    return {"heard": int(status["commands_heard"]),
            "recorded": int(status["commands_recorded"])}


def _refused(status: dict | None) -> dict:
    """
    Count the messages each node refused, per topic: node -> {topic: count}.

    The plant's own count is its status's ``refused``; each peer's, as it last reported it
    (at most ``biped_lockstep.peer.REPORT_PERIOD`` before the end), ``refused_by_<node>``.
    """
    counts = {}
    for key, text in (status or {}).items():
        if key == "refused":
            counts["biped_sim"] = read_refused(text)
        elif key.startswith(REFUSED_BY):
            counts[key[len(REFUSED_BY):]] = read_refused(text)
    return counts


def summarize(result, scenario, body_radius: float | None = None, progress=None) -> dict:
    """
    Summarize a run (docs/design.md section 9).

    The summary holds its outcome, steps, distance, speeds, forces, obstacle clearance,
    tracking error and timing.

    body_radius [m]: the biped's (default: the scenario's robot's), reported next to the
    base's clearance. Tracking error: horizontal distance [m] from the hand to the leader's
    intended position, per tick. progress(text): told how far the reading is, about once a
    second (None: silent).
    """
    from biped_record.progress import Progress

    if body_radius is None:
        body_radius = load_params(scenario.robot).body_radius
    told = Progress(progress)
    told.now(f"summarizing {result.bag}")
    record = open_record(result.bag, progress=progress)
    decoders = DecoderFactory()
    series = {topic: [] for topic in TOPICS}
    status = None
    for schema, channel, message in record.messages(topics=TOPICS):
        topic, t = channel.topic, message.log_time * 1e-9
        told.every(lambda: f"summarizing the record: t = {t:.1f} s")
        msg = decoders.decoder_for(channel.message_encoding, schema)(message.data)
        if topic == "/biped/status":
            status = {kv.key: kv.value for kv in msg.status[0].values}
            status["message"] = msg.status[0].message
        elif topic == "/leader/wrench":
            f = msg.wrench.force
            series[topic].append((t, f.x, f.y, f.z))
        else:
            pose = msg.pose.pose if topic.endswith("odom") else msg.pose
            series[topic].append((t, pose.position.x, pose.position.y))

    def array(topic, width=3):
        return np.array(series[topic]) if series[topic] else np.zeros((0, width))

    forces, feet, hips = array("/leader/wrench", 4), array("/footstep"), array("/odom")
    hands, intended = array("/hand/odom"), array("/leader/intended_pose")
    sim_time = float((status or {}).get("sim_time", hips[-1, 0] if len(hips) else 0.0))
    state = (status or {}).get("state", "unknown")
    unrecorded_end = _ended_unrecorded(result.plant_code, max(
        sim_time, float(hips[-1, 0]) if len(hips) else 0.0), result)
    if unrecorded_end is not None:
        state, sim_time = unrecorded_end["state"], unrecorded_end["time"]
    step_speeds = [v for *_, v in per_step_speeds(feet, hips)] if len(feet) >= 2 else []
    leader_speeds = ([v for *_, v in per_step_speeds(feet, intended)] if len(feet) >= 2
                     else [])
    _, at_hand, at_leader = np.intersect1d(hands[:, 0], intended[:, 0], return_indices=True)
    tracking = np.linalg.norm(hands[at_hand, 1:3] - intended[at_leader, 1:3], axis=1)
    base_clearance = clearance(hips[:, 1:3], scenario.obstacles) if len(hips) else None
    return {
        "scenario": scenario.name,
        "outcome": run_outcome(result),
        "completed": result.plant_code == ExitCode.FINISHED and state == "finished",
        "failure": None if state == "finished" else unrecorded_end or {
            "state": state, "reason": (status or {}).get("failure"),
            "time": float((status or {}).get("sim_time", "nan")),
            "message": (status or {}).get("message")},
        "steps": int(len(feet)),
        "sim_time": sim_time,
        "distance": float(np.linalg.norm(hips[-1, 1:3] - hips[0, 1:3])) if len(hips) else 0.0,
        "final_speed": step_speeds[-1] if step_speeds else None,
        "final_leader_speed": leader_speeds[-1] if leader_speeds else None,
        "max_hand_force": float(np.linalg.norm(forces[:, 1:], axis=1).max())
        if len(forces) else None,
        "min_obstacle_clearance": (float(base_clearance.min()) if base_clearance is not None
                                   and scenario.obstacles else None),
        "body_radius": body_radius,
        "tracking_error": _statistics(tracking),
        "wall_time": result.wall_time,
        "real_time_factor": sim_time / result.wall_time if result.wall_time > 0 else None,
        "realtime": _pacing(status, sim_time, scenario),
        "refused_messages": _refused(status),
        "commands": _commands(status),
        "domain_id": result.domain_id,
        "exit_codes": result.codes,
        "record": {"intact": record.intact, "problem": record.problem,
                   "recovered": result.recovered},
    }


def unreadable_record_summary(result, scenario, error) -> dict:
    """Return the summary of a run whose record cannot be read at all: what the exit codes say."""
    failure = (dict(INTERRUPTED_BEFORE_TICKING) if _interrupted_before_ticking(result) else
               {"state": "aborted", "reason": "record_unreadable", "time": None,
                "message": str(error)})
    return {"scenario": scenario.name, "outcome": run_outcome(result),
            "completed": False, "failure": failure,
            "steps": 0, "sim_time": 0.0, "wall_time": result.wall_time,
            "real_time_factor": None, "realtime": None, "domain_id": result.domain_id,
            "exit_codes": result.codes,
            "record": {"intact": None, "problem": str(error), "recovered": result.recovered}}
