"""
``biped teleop``: lead the biped from the keyboard.

Publishes ``geometry_msgs/Twist`` on ``/cmd_vel`` at a steady rate (the convention of
teleop_twist_keyboard and joystick teleop nodes: ``linear.x`` [m/s], ``angular.z`` [rad/s])
and shows, live, the commanded speed and turn rate beside the biped's last step speed
(from ``/footstep``), the hand force (``/leader/wrench``) and the run's state
(``/biped/status``: how far its sim time lags the wall clock when it cannot keep pace).
Keys: up/w and down/s change the speed, left/a and right/d the turn rate, space stops
turning, q (or Ctrl-C) quits.
"""
from __future__ import annotations

import curses
import math
import os
from pathlib import Path
import sys
import time

from biped_lockstep.pacing import BEHIND_THRESHOLD

SPEED_STEP = 0.05        # m/s per key press
TURN_STEP = 0.05         # rad/s per key press
KEYS = {
    curses.KEY_UP: (SPEED_STEP, 0.0), ord("w"): (SPEED_STEP, 0.0),
    curses.KEY_DOWN: (-SPEED_STEP, 0.0), ord("s"): (-SPEED_STEP, 0.0),
    curses.KEY_LEFT: (0.0, TURN_STEP), ord("a"): (0.0, TURN_STEP),
    curses.KEY_RIGHT: (0.0, -TURN_STEP), ord("d"): (0.0, -TURN_STEP),
}


class Command:
    """
    The commanded speed [m/s] and turn rate [rad/s].

    Key presses change them within ``max_speed`` and ``max_turn_rate``.
    """

    def __init__(self, speed: float, max_speed: float, max_turn_rate: float):
        self.speed, self.turn_rate = speed, 0.0
        self.max_speed, self.max_turn_rate = max_speed, max_turn_rate

    def press(self, key: int) -> bool:
        """Apply a key; False for q (quit)."""
        if key in (ord("q"), ord("Q")):
            return False
        if key == ord(" "):
            self.turn_rate = 0.0
        elif key in KEYS:
            speed, turn = KEYS[key]
            self.speed = round(min(max(self.speed + speed, 0.0), self.max_speed), 6)
            self.turn_rate = round(min(max(self.turn_rate + turn, -self.max_turn_rate),
                                       self.max_turn_rate), 6)
        return True


class Observer:
    """
    What the run shows of itself.

    The last step speed [m/s], the hand force [N], and the plant's state, sim time [s], lag
    behind the wall clock [s] and status text.
    """

    def __init__(self, unheard: str = "(not heard yet)"):
        #: The run line before the run is heard (it may say why it is not).
        self.unheard = unheard
        self.step_speed = math.nan
        self.hand_force = (math.nan, math.nan, math.nan)
        self.state, self.sim_time, self.behind, self.text = "", math.nan, 0.0, ""
        self.ankle_roll, self.theta_rate = math.nan, math.nan
        self._last_step = None

    def on_status(self, message) -> None:
        for status in message.status[:1]:
            values = {kv.key: kv.value for kv in status.values}
            self.state, self.text = values.get("state", ""), status.message
            try:
                self.sim_time = float(values.get("sim_time", "nan"))
                self.behind = float(values.get("behind", "0"))
                self.ankle_roll = float(values.get("last_step_ankle_roll", "nan"))
                self.theta_rate = float(values.get("last_step_min_theta_rate", "nan"))
            except ValueError:
                self.sim_time, self.behind = math.nan, 0.0

    def edge_line(self) -> str:
        """Return the last step's margins: ankle roll over its limit, slowest -dtheta/dt."""
        if math.isnan(self.ankle_roll):
            return "(no step yet)"
        return (f"ankle roll {self.ankle_roll:4.0%} of its limit, -dtheta/dt down to "
                f"{self.theta_rate:.2f} rad/s")

    def run_line(self) -> str:
        """Return the run's state in a line: sim time and, when it lags, by how much."""
        if not self.state:
            return self.unheard
        line = f"{self.state}, sim t = {self.sim_time:.1f} s"
        if self.behind > BEHIND_THRESHOLD:
            line += f": BEHIND REAL TIME BY {self.behind:.1f} s (commands act that much later)"
        elif self.text and self.text != self.state:
            line += f": {self.text}"
        return line

    def on_footstep(self, message) -> None:
        t = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        x, y = message.pose.position.x, message.pose.position.y
        if self._last_step is not None and t > self._last_step[0]:
            t0, x0, y0 = self._last_step
            self.step_speed = math.hypot(x - x0, y - y0) / (t - t0)
        self._last_step = (t, x, y)

    def on_wrench(self, message) -> None:
        force = message.wrench.force
        self.hand_force = (force.x, force.y, force.z)


def _draw(screen, topic: str, rate: float, command: Command, observer: Observer,
          sent: int) -> None:
    fx, fy, fz = observer.hand_force
    step = ("   - " if math.isnan(observer.step_speed) else f"{observer.step_speed:5.2f}")
    force = ("(not heard yet)" if math.isnan(fx)
             else f"({fx:+6.2f}, {fy:+6.2f}, {fz:+6.2f}) N")
    lines = [
        f"biped teleop: Twist on {topic} at {rate:g} Hz ({sent} sent)",
        "  up/w, down/s: speed    left/a, right/d: turn    space: straight    q: quit",
        "",
        f"  commanded speed      {command.speed:5.2f} m/s   (max {command.max_speed:g})",
        f"  commanded turn rate  {command.turn_rate:+5.2f} rad/s (max "
        f"{command.max_turn_rate:g})",
        f"  last step speed      {step} m/s",
        f"  hand force           {force}",
        f"  last step margins    {observer.edge_line()}",
        f"  run                  {observer.run_line()}",
    ]
    screen.erase()
    for row, line in enumerate(lines):
        try:
            screen.addstr(row, 0, line)
        except curses.error:          # a terminal too small: show what fits
            pass
    screen.refresh()


def teleop(topic: str = "/cmd_vel", rate: float = 20.0, speed: float = 0.577,
           max_speed: float = 1.0, max_turn_rate: float = 0.6,
           unheard: str = "(not heard yet)") -> int:
    """
    Run the keyboard teleop until q or Ctrl-C; the number of Twists sent.

    ``unheard``: the run line until the run's status is heard.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped

    from biped_record import topics

    from rclpy.signals import SignalHandlerOptions

    # Ctrl-C is the terminal's KeyboardInterrupt, so that curses restores the terminal.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("biped_teleop")
    publisher = node.create_publisher(Twist, topic, 10)
    observer = Observer(unheard)
    # The run's messages carry a tag after their CDR payload, which a typed reader skips.
    node.create_subscription(PoseStamped, topics.FOOTSTEP, observer.on_footstep, 10)
    node.create_subscription(WrenchStamped, topics.LEADER_WRENCH, observer.on_wrench, 10)
    node.create_subscription(DiagnosticArray, topics.STATUS, observer.on_status, 10)
    command = Command(speed, max_speed, max_turn_rate)
    sent = 0

    def loop(screen) -> None:
        nonlocal sent
        curses.curs_set(0)
        screen.nodelay(True)
        screen.keypad(True)
        period, next_send = 1.0 / rate, time.monotonic()
        while True:
            key = screen.getch()
            while key != -1:
                if not command.press(key):
                    return
                key = screen.getch()
            now = time.monotonic()
            if now >= next_send:
                twist = Twist()
                twist.linear.x, twist.angular.z = command.speed, command.turn_rate
                publisher.publish(twist)
                sent += 1
                next_send += period
                if next_send < now:            # fell behind (a suspended terminal)
                    next_send = now + period
                _draw(screen, topic, rate, command, observer, sent)
            rclpy.spin_once(node, timeout_sec=max(0.0, min(next_send - time.monotonic(),
                                                           0.01)))

    try:
        curses.wrapper(loop)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return sent


def steer(run: str | Path, domain_id: int | None = None, rate: float = 20.0,
          **overrides) -> tuple[int, str]:
    """
    Steer a live leader from the keyboard (``biped teleop``).

    The leader is that of the run in directory ``run`` (with its domain id and limits), or
    of any run on ``domain_id`` (with the leader's default limits); ``overrides`` (topic,
    speed [m/s], max_speed [m/s], max_turn_rate [rad/s]) replace those that are not None.
    The teleop joins the run's domain, which the run holds: steering it is what it is for.
    A run directory that does not exist is refused at once (FileNotFoundError). Return the
    number of Twists sent and their topic.
    """
    from biped_bringup.runner import check_domain_id, domain_holder, RUN_HOLDER
    from biped_lockstep.network import localhost_environment
    from leader_node.parameters import LEADER_PARAMETERS

    # A run's leader has these unless its parameters say otherwise.
    defaults = LEADER_PARAMETERS.defaults()
    settings = {"topic": defaults["command_topic"], "speed": defaults["fallback_speed"],
                "max_speed": defaults["max_speed"], "max_turn_rate": defaults["max_turn_rate"]}
    if domain_id is not None:
        settings["domain_id"] = check_domain_id(domain_id)
    else:
        settings.update(run_settings(Path(run)))
    settings.update({name: value for name, value in overrides.items() if value is not None})
    domain_id = settings.pop("domain_id")
    holder = domain_holder(domain_id)
    held = holder is not None and holder.startswith(RUN_HOLDER)
    print(f"biped teleop: on ROS_DOMAIN_ID={domain_id}, localhost only; "
          + (f"held by {holder}" if held else "no run of this machine holds it"),
          file=sys.stderr)
    unheard = ("(not heard yet)" if held else
               f"(not heard yet: no run of this machine is on domain {domain_id})")
    os.environ.update(localhost_environment(domain_id))
    return teleop(rate=rate, unheard=unheard, **settings), settings["topic"]


def run_settings(run: Path, wait: float = 30.0) -> dict:
    """
    Return the domain id and the live leader's limits of a run directory from ``biped run``.

    A directory that does not exist is refused at once (FileNotFoundError); in one that does,
    wait up to ``wait`` [s] for its run to start.
    """
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run directory (give the --out of a "
                                "`biped run` started first, or --domain-id)")
    domain_file = run / "domain_id"
    deadline = time.monotonic() + wait
    if not domain_file.exists():
        print(f"biped teleop: waiting up to {wait:g} s for the run in {run} to start",
              file=sys.stderr)
    while not domain_file.exists():
        if time.monotonic() > deadline:
            raise FileNotFoundError(f"{run}: no domain_id after {wait:g} s; is `biped run` "
                                    "running with this --out?")
        time.sleep(0.1)
    settings = {"domain_id": int(domain_file.read_text())}
    leader = _leader_parameters(run / "params")
    if leader is not None:
        if leader.get("source") != "cmd_vel":
            raise ValueError(f"{run}: its leader follows a path; only a run of a scenario "
                             "with leader.source cmd_vel can be steered")
        settings.update(topic=leader["command_topic"], speed=leader["fallback_speed"],
                        max_speed=leader["max_speed"], max_turn_rate=leader["max_turn_rate"])
    return settings


def _leader_parameters(params: Path) -> dict | None:
    """
    Return the leader's parameters as ``biped run`` gave them, or None if there are none.

    They come from its own file, or from its section of the plant's file when the nodes ran
    in one process (--compose).
    """
    from biped_description.fields import FieldError
    from biped_description.yaml_file import read_yaml

    own, composed = params / "leader.yaml", params / "biped_sim.yaml"
    path = own if own.exists() else composed if composed.exists() else None
    if path is None:
        return None
    try:
        data = read_yaml(path)
        section = data["/**"] if path == own else data.get("leader")
        return section["ros__parameters"] if section else None
    except FieldError as err:
        raise ValueError(f"{path}: {err}") from None
    except (AttributeError, KeyError, TypeError):
        raise ValueError(f"{path}: not the parameter file biped run writes") from None
