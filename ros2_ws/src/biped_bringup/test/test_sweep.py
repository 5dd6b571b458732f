"""
Test ``biped sweep``.

The spec is checked before any case runs, the cases give the same rows serially and on a local Dask
cluster, a killed worker loses no case, an interrupted sweep resumes where it stopped, and an
unreachable scheduler fails at once.
"""
import math
import os
import signal
import socket
import time

from biped_bringup.cli import main
from biped_bringup.sweep import case as sweep_case
from biped_bringup.sweep import run as sweep
from biped_bringup.sweep import spec as sweep_spec
import pytest
import yaml

#: Short cases that end in each way: followed, not following (a sharp turn still under
#: way), a torque-limit failure (a 90 degree turn on 0.3 m) and a push.
SMALL = {
    "sweep": "small",
    "gait": "nominal",              # the paper's: its sharp turn here ends at the ankle roll
    "duration": 2.0,
    "base": {"speed_change_start": 0.2, "speed_change_duration": 0.5, "turn_start": 0.4,
             "turn_radius": 0.3},
    "grids": [{"name": "turns", "grid": {"speed_ratio": [1.0, 1.5],
                                         "turn_angle": [0.0, 90.0]}},
              {"name": "push", "grid": {"push_y": [0.0, 3.0]}}],
}
#: Three cases of half a second, for the journal's tests.
TINY = {
    "sweep": "tiny",
    "duration": 0.5,
    "base": {"speed_change_start": 0.1, "speed_change_duration": 0.2},
    "grids": [{"name": "speeds", "grid": {"speed_ratio": [1.0, 1.2]}},
              {"name": "push", "fixed": {"speed_ratio": 1.0}, "grid": {"push_y": [3.0]}}],
}
#: Columns that say where and how fast a case ran, not what it gave.
RUN_COLUMNS = ("wall_time", "worker")


def write_spec(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


def same(a, b) -> bool:
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def in_order(rows, expected):
    """``rows`` in the order of ``expected`` (a journal holds them as they finished)."""
    by_id = {row["case_id"]: row for row in rows}
    return [by_id[row["case_id"]] for row in expected if row["case_id"] in by_id]


def assert_rows_equal(rows, expected):
    assert [r["case_id"] for r in rows] == [r["case_id"] for r in expected]
    for row, want in zip(rows, expected):
        differ = [k for k in sweep_case.COLUMN_NAMES
                  if k not in RUN_COLUMNS and not same(row[k], want[k])]
        assert not differ, (row["case_id"], {k: (row[k], want[k]) for k in differ})


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny")
    spec = sweep_spec.load_spec(write_spec(folder / "tiny.yaml", TINY))
    report = sweep.run_sweep(spec, folder / "serial", serial=True, figures=False,
                             quiet=True)
    return spec, report.rows


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    spec = sweep_spec.load_spec(write_spec(folder / "small.yaml", SMALL))
    report = sweep.run_sweep(spec, folder / "serial", serial=True, figures=False,
                             quiet=True)
    return spec, report.rows


# -- the spec ---------------------------------------------------------------------------------

@pytest.mark.parametrize("change, field", [
    ({"duration": None}, "duration: missing"),
    ({"grids": []}, "grids: expected a list"),
    ({"grids": [{"grid": {"speed_rate": [1.0]}}]}, "grids[0].grid.speed_rate: unknown "
                                                   "parameter"),
    ({"grids": [{"grid": {"speed_ratio": [1.0, -0.5]}}]}, "grids[0].grid.speed_ratio[1]: "
                                                          "-0.5 is outside [0, 10]"),
    ({"grids": [{"grid": {"turn_radius": [0.0]}}]}, "grids[0].grid.turn_radius[0]"),
    ({"grids": [{"grid": {"stiffness": ["stiff"]}}]}, "grids[0].grid.stiffness[0]: expected "
                                                      "a number [N/m]"),
    ({"grids": [{"grid": {"speed_ratio": [1.0]}, "latin_hypercube": {}}]},
     "grids[0]: expected exactly one of grid or latin_hypercube"),
    ({"grids": [{"latin_hypercube": {"samples": 0, "ranges": {"speed_ratio": [0.5, 2]}}}]},
     "grids[0].latin_hypercube.samples"),
    ({"grids": [{"latin_hypercube": {"samples": 4, "ranges": {"speed_ratio": [2, 0.5]}}}]},
     "grids[0].latin_hypercube.ranges.speed_ratio: expected low < high"),
    ({"base": {"push_x": 1e3}}, "base.push_x: 1000 N is outside [-100, 100] N"),
    ({"base": {"push_rise": -0.5}}, "base.push_rise: -0.5 s is outside [0, 3600] s"),
    ({"follow": {"speed_tolerance": 0}}, "follow.speed_tolerance"),
    ({"colour": "red"}, "top level: unknown field(s) colour"),
    ({"gait": "missing.yaml"}, "gait: "),
    # Every case's scenario goes through the scenario check, which names its own field.
    ({"duration": 1e9}, "makes a scenario the plant or leader refuses: duration"),
    ({"base": {"speed_change_duration": 1e-4}}, "leader.speed[2]"),
])
def test_a_malformed_spec_is_refused_naming_the_field(tmp_path, change, field):
    data = {**SMALL, **change}
    data = {k: v for k, v in data.items() if v is not None}
    path = write_spec(tmp_path / "bad.yaml", data)
    with pytest.raises(sweep_spec.SweepSpecError) as error:
        sweep_spec.load_spec(path)
    assert field in str(error.value)
    assert str(path) in str(error.value)


def test_the_command_refuses_a_malformed_spec_before_any_case_starts(tmp_path, capsys):
    path = write_spec(tmp_path / "bad.yaml", {**SMALL, "grids": [{"grid": {
        "turn_angle": [0.0, 400.0]}}]})
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert "grids[0].grid.turn_angle[1]: 400 deg is outside [-360, 360] deg" in \
        capsys.readouterr().err
    assert not out.exists()


def test_the_shipped_spec_answers_with_at_least_100_cases():
    spec = sweep_spec.load_spec()
    assert len(spec.cases) >= 100
    names = {grid.name: grid for grid in spec.grids}
    assert set(names["speed_turn"].axes) == {"speed_ratio", "turn_radius"}
    assert set(names["speed_stiffness"].axes) == {"speed_ratio", "stiffness"}
    assert spec.reference is not None


def test_a_latin_hypercube_puts_one_sample_in_every_stratum(tmp_path):
    spec = sweep_spec.load_spec(write_spec(tmp_path / "lhs.yaml", {
        "duration": 1.0, "grids": [{"name": "lhs", "latin_hypercube": {
            "samples": 8, "seed": 3, "ranges": {"speed_ratio": [0.5, 1.5],
                                                "turn_angle": [0.0, 80.0]}}}]}))
    assert len(spec.cases) == 8
    for axis, (low, high) in (("speed_ratio", (0.5, 1.5)), ("turn_angle", (0.0, 80.0))):
        strata = sorted(int((c.parameters[axis] - low) / (high - low) * 8)
                        for c in spec.cases)
        assert strata == list(range(8))
    again = sweep_spec.load_spec(tmp_path / "lhs.yaml")
    assert [c.case_id for c in again.cases] == [c.case_id for c in spec.cases]


def test_the_turn_is_an_arc_of_the_asked_radius_and_angle():
    points = sweep_spec.turn_path(2.0, math.radians(60.0), 1.5)
    arc = [p for p in points if p[0] > 2.0 and p[1] > 1e-12][:-10]
    for x, y in arc:
        assert math.hypot(x - 2.0, y - 1.5) == pytest.approx(1.5, abs=1e-12)
    (x0, y0), (x1, y1) = points[-2], points[-1]
    assert math.atan2(y1 - y0, x1 - x0) == pytest.approx(math.radians(60.0), abs=1e-12)


def test_a_push_is_added_to_the_leaders_force():
    class Still:

        def force(self, t, position, velocity):
            return [0.5, -0.25, 0.125]

        def intended(self, t, position):
            return t

    pushed = sweep_case.PushedLeader(Still(), (2.0, -1.0))
    assert list(pushed.force(0.0, None, None)) == [2.5, -1.25, 0.125]
    assert pushed.intended(3.0, None) == 3.0
    rising = sweep_case.PushedLeader(Still(), (2.0, -1.0), rise=0.5)
    assert list(rising.force(0.0, None, None)) == [0.5, -0.25, 0.125]
    assert list(rising.force(0.125, None, None)) == [1.0, -0.5, 0.125]
    assert list(rising.force(0.5, None, None)) == list(rising.force(9.0, None, None)) == [
        2.5, -1.25, 0.125]


def test_a_sideways_push_at_once_fails_the_first_step_and_the_same_push_rising_does_not(
        tmp_path):
    # The stance foot's yaw is free: 10 N at once, ahead of it, spins the robot up until the
    # ankle roll cannot turn it (docs/results.md); grown over 0.5 s, the step stands it.
    def row(rise):
        spec = sweep_spec.spec_from_dict(
            {"duration": 0.5, "base": {"push_y": -10.0, "push_rise": rise},
             "grids": [{"grid": {"speed_ratio": [1.0]}}]}, str(tmp_path / "spec.yaml"),
            tmp_path)
        return sweep_case.run_case(sweep_case.case_payload(spec, spec.cases[0]))
    at_once, rising = row(0.0), row(0.5)
    assert (at_once["outcome"], at_once["failure_reason"]) == ("failed", "torque_limit")
    assert "ankle_roll" in at_once["failure_message"] and at_once["failure_time"] < 0.3
    assert rising["outcome"] == "completed", rising["failure_message"]
    assert rising["sim_time"] == pytest.approx(0.5, abs=2e-3)


# -- the cases ------------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_small_grid_ends_each_way_and_its_margins_agree_with_the_checks(small):
    spec, rows = small
    assert len(rows) == len(spec.cases) == 5
    classes = {sweep_case.outcome_class(row) for row in rows}
    assert {"followed", "torque_limit"} <= classes
    for row in rows:
        if row["failure_reason"] == "torque_limit":
            assert row["min_torque_margin"] < 0.0
        elif row["outcome"] == "completed":
            assert row["min_torque_margin"] > 0.0
            assert row["min_friction_margin"] > 0.0 and row["min_normal_force"] > 0.0
            assert row["min_theta_rate"] > 0.0
            assert row["steps"] >= 2 and row["max_hand_force"] > 0.0


@pytest.mark.slow
def test_serial_and_a_local_cluster_give_the_same_rows(small, tmp_path):
    spec, serial_rows = small
    report = sweep.run_sweep(spec, tmp_path / "cluster", workers=2, figures=False,
                             quiet=True)
    assert_rows_equal(report.rows, serial_rows)
    assert len({row["worker"] for row in report.rows}) == 2
    # The journal read back is what was written.
    assert_rows_equal(in_order(sweep.read_results(tmp_path / "cluster"), serial_rows),
                      serial_rows)


@pytest.mark.slow
def test_killing_a_worker_mid_sweep_loses_no_case(small, tmp_path):
    spec, serial_rows = small
    cluster, client = sweep.local_cluster(2)
    killed = []

    def kill_the_worker_that_just_took_its_next_case(row):
        if not killed:
            # The worker that returned this row has been given the next case.
            pid = int(row["worker"].rsplit(":", 1)[1])
            address = next(a for a, p in client.run(os.getpid).items() if p == pid)
            killed.append((pid, client.processing()[address]))
            os.kill(pid, signal.SIGKILL)

    try:
        report = sweep.run_sweep(spec, tmp_path / "killed", client=client, figures=False,
                                 quiet=True, on_row=kill_the_worker_that_just_took_its_next_case)
    finally:
        client.close()
        cluster.close()
    (pid, cases_it_held), = killed
    assert cases_it_held, "the worker was killed holding no case"
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    # The case it was walking ran again elsewhere, to the same numbers.
    assert_rows_equal(report.rows, serial_rows)


def test_an_interrupted_sweep_resumes_skipping_finished_cases(tiny, tmp_path):
    spec, serial_rows = tiny
    out = tmp_path / "resumed"

    def interrupt_after_one(row):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, serial=True, figures=False, quiet=True,
                        on_row=interrupt_after_one)
    assert len(sweep.read_results(out)) == 1
    # A line cut short (the machine lost power while writing it) is dropped.
    with open(out / "cases.csv", "a") as journal:
        journal.write(serial_rows[1]["case_id"] + ",speeds,1.2,0.")
    ran = []
    report = sweep.run_sweep(spec, out, serial=True, figures=False, quiet=True,
                             on_row=ran.append)
    assert (report.skipped, report.ran) == (1, 2)
    assert [row["case_id"] for row in ran] == [r["case_id"] for r in serial_rows[1:]]
    assert_rows_equal(report.rows, serial_rows)
    again = sweep.run_sweep(spec, out, serial=True, figures=False, quiet=True)
    assert (again.skipped, again.ran) == (3, 0)
    assert (out / "cases.csv").read_text().count("\n") == 4


def test_a_case_that_raises_is_recorded_as_crashed(tiny, tmp_path, monkeypatch):
    spec, serial_rows = tiny
    from biped_bringup import in_process

    walk = in_process.walk_scenario

    def walk_or_break(scenario, *args, **kwargs):
        if kwargs.get("leader") is not None:
            raise FloatingPointError("the push broke it")
        return walk(scenario, *args, **kwargs)

    monkeypatch.setattr(in_process, "walk_scenario", walk_or_break)
    report = sweep.run_sweep(spec, tmp_path / "crash", serial=True, figures=False,
                             quiet=True)
    crashed = [row for row in report.rows if row["outcome"] == "crashed"]
    assert len(crashed) == 1 and crashed[0]["push_y"] == 3.0
    assert crashed[0]["failure_reason"] == "FloatingPointError"
    assert crashed[0]["failure_message"] == "the push broke it"
    assert_rows_equal([r for r in report.rows if r["outcome"] != "crashed"],
                      [r for r in serial_rows if r["push_y"] == 0.0])
    monkeypatch.setattr(in_process, "walk_scenario", walk)
    retried = sweep.run_sweep(spec, tmp_path / "crash", serial=True, figures=False,
                              quiet=True, retry_crashed=True)
    assert retried.ran == 1
    assert_rows_equal(retried.rows, serial_rows)


def test_the_figures_and_the_parquet_table(tiny, tmp_path):
    from biped_bringup.sweep.figures import make_sweep_figures
    import pyarrow.parquet as pq

    spec, rows = tiny
    paths = make_sweep_figures(spec, rows, tmp_path)
    assert sorted(p.name for p in paths) == ["envelope_push.png", "envelope_speeds.png"]
    assert all(p.stat().st_size > 10000 for p in paths)
    sweep.write_parquet(rows, tmp_path / "results.parquet")
    table = pq.read_table(tmp_path / "results.parquet")
    assert table.num_rows == len(rows)
    assert table.schema.field("final_speed").metadata[b"unit"] == b"m/s"
    assert table.column("steps").to_pylist() == [row["steps"] for row in rows]


def test_an_unreachable_scheduler_fails_in_seconds(tmp_path, capsys):
    with socket.socket() as probe:      # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    path = write_spec(tmp_path / "small.yaml", SMALL)
    started = time.monotonic()
    status = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler",
                   f"127.0.0.1:{port}"])
    elapsed = time.monotonic() - started
    assert status == 2
    err = capsys.readouterr().err
    assert f"--scheduler 127.0.0.1:{port}: no Dask scheduler answered within 5 s" in err
    assert elapsed < sweep.CONNECT_TIMEOUT + 10.0
