"""
The main job, ``biped run``: a scenario's nodes over DDS, then its summary and figures.

Everything it writes goes to one run directory: the record (``run/``), the nodes' logs and
parameter files, ``summary.json`` (from the record alone) and the figures.
"""
from __future__ import annotations

from pathlib import Path
import signal
import sys
import time

from biped_bringup.runner import (check_options, refuse_held_domain, requested_domain,
                                  run_scenario)
from biped_bringup.scenario import load_scenario
from biped_record.exit_codes import CommandExit

#: Where a run goes without --out: a directory named by the date and time, linked from
#: ``runs/latest``.
RUNS = Path("runs")


def _say(text: str) -> None:
    print(f"biped run: {text}", file=sys.stderr)


def _interrupt(*_):
    raise KeyboardInterrupt


def default_run_directory() -> Path:
    """Create a new ``runs/<date-time>``, linked from ``runs/latest`` unless that is not a link."""
    out = RUNS / time.strftime("%Y%m%d-%H%M%S")
    latest = RUNS / "latest"
    out.mkdir(parents=True, exist_ok=True)
    if latest.is_symlink() or not latest.exists():
        latest.unlink(missing_ok=True)
        latest.symlink_to(out.name)
    return out


def run_main_job(scenario_file: str | None, out: str | None, duration: float | None = None,
                 realtime: bool = False, compose: bool = False, viz_port: int = -1,
                 domain_id: int | None = None) -> int:
    """
    Run the scenario (default: the steering experiment) into ``out`` and summarize it.

    The exit code (``CommandExit``) is SUCCESS when the run completed, NOT_COMPLETED when
    it did not, OUTPUT_NOT_WRITTEN when its summary or figures could not be written.

    duration [s] of sim time (default: the scenario's); realtime, compose, viz_port:
    ``run_scenario``'s; domain_id: the ROS domain to run on (default: the environment's
    ROS_DOMAIN_ID, else a free one). A malformed scenario, options the nodes cannot run with
    and a domain that another process of this machine holds are refused (ValueError) before
    any node starts or any file is written.
    """
    from biped_record.summary import summarize, unreadable_record_summary

    domain_id, given_as = requested_domain(domain_id)
    scenario = load_scenario(scenario_file)
    check_options(scenario, duration, realtime, compose, viz_port)
    if domain_id is not None:
        refuse_held_domain(domain_id, given_as)
    # Ctrl-C, SIGTERM or SIGHUP (the terminal closed) stops the nodes once and lets the
    # plant finalize its recording.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGHUP, _interrupt)
    out = Path(out) if out else default_run_directory()
    _say(f"scenario {scenario.name!r}, {duration or scenario.duration:.1f} s at "
         f"{scenario.control_rate:.0f} Hz: plant, controller and leader as ROS 2 "
         f"{'nodes of one process' if compose else 'processes'} (localhost only)"
         f"{', paced to the wall clock' if realtime else ''}, recording to {out / 'run'}")
    if scenario.leader.source == "cmd_vel":
        _say(f"steer it from another terminal: biped teleop {out}")
    if viz_port >= 0:
        _say(f"live 3D view for Foxglove on ws://127.0.0.1:{viz_port} (open it in Foxglove: "
             "Open connection, Foxglove WebSocket; the layout is "
             "ros2_ws/src/biped_bringup/config/foxglove/biped_layout.json)")
    result = run_scenario(scenario, out, duration=duration, progress=True, realtime=realtime,
                          compose=compose, viz_port=viz_port, domain_id=domain_id)
    if result.recovered:
        _say(result.recovered)
    from biped_record.reader import RecordError
    try:
        summary = summarize(result, scenario, progress=_say)
    except (RecordError, OSError) as err:
        summary = unreadable_record_summary(result, scenario, err)
    unwritten = _write_outputs(out, result, summary)
    rtf = summary["real_time_factor"]
    _say(f"{summary['outcome']}; {summary['steps']} steps, {summary['sim_time']:.2f} s sim "
         f"in {summary['wall_time']:.1f} s wall (real-time factor "
         f"{rtf if rtf is None else format(rtf, '.2f')}); wrote {out}"
         f"{'' if unwritten is None else f' except {unwritten}'}")
    if summary["realtime"] is not None:
        late = summary["realtime"]
        percentiles = ("" if "lateness_p99" not in late else
                       f" (99% within {1e3 * late['lateness_p99']:.2f} ms)")
        drift = ("" if "drift" not in late else
                 f"; it ended {1e3 * late['drift']:.1f} ms behind the wall clock")
        _say(f"paced to the wall clock; {late['overruns']} of {late['ticks']} ticks ended "
             f"late{percentiles}, the worst by {1e3 * late['worst_lateness']:.2f} ms{drift}")
    if unwritten is not None:
        return CommandExit.OUTPUT_NOT_WRITTEN
    return CommandExit.SUCCESS if summary["completed"] else CommandExit.NOT_COMPLETED


def _write_outputs(out: Path, result, summary: dict) -> str | None:
    """
    Write summary.json and the figures; return what could not be written, or None.

    A full disk or a read-only folder ends in one line naming the file and the reason (the
    outcome line that follows still gives the summary's gist), not in a traceback.
    """
    from biped_record.reader import RecordError
    from biped_record.summary import summary_json

    path = out / "summary.json"
    try:
        path.write_text(summary_json(summary))
    except OSError as err:
        path.unlink(missing_ok=True)       # a part of it would read as a summary
        _say(f"cannot write {path} ({err.strerror or err}); no summary file and no figures")
        return "summary.json and the figures"
    if not result.started:
        _say("no figures: the plant never ticked")
        return None
    if summary["record"]["intact"] is None:
        _say(f"{summary['record']['problem']}; no figures")
        return None
    _say(f"the figures: reading {result.bag}")
    from biped_bringup.figures.plots import make_figures, read_figure_series     # matplotlib: slow

    try:
        series = read_figure_series(result.bag, _say)
        if series.note:
            _say(series.note)
        figures = make_figures(result.bag, out, series, _say)
    except OSError as err:
        where = f" {err.filename}" if err.filename else ""
        _say(f"cannot write the figures{where} ({err.strerror or err})")
        return "the figures"
    except (RecordError, ValueError) as err:      # e.g. no tick recorded before a Ctrl-C
        _say(f"no figures: {err}")
        return None
    _say(f"figures {', '.join(f.name for f in figures)}")
    return None
