"""The plant's lifecycle file: what the runner reads to know that the handshake is done."""
import threading

from biped_lockstep.lifecycle import handshake_done, LifecycleFile, read_states, RUNNING


def test_each_state_is_a_line_once_and_the_handshake_is_running(tmp_path):
    path = tmp_path / "biped_sim.lifecycle"
    assert read_states(path) == [] and not handshake_done(path)
    lifecycle = LifecycleFile(str(path))
    assert lifecycle.enter(RUNNING) and lifecycle.enter(RUNNING)
    assert path.read_text() == "running\n" and handshake_done(path)
    assert lifecycle.enter("finished")
    assert path.read_text() == "running\nfinished\n"
    assert not (tmp_path / "biped_sim.lifecycle.new").exists()


def test_a_failed_handshake_leaves_aborted_alone_which_is_no_start(tmp_path):
    path = tmp_path / "biped_sim.lifecycle"
    LifecycleFile(str(path)).enter("aborted")
    assert read_states(path) == ["aborted"] and not handshake_done(path)


def test_no_path_writes_nothing(tmp_path):
    lifecycle = LifecycleFile("")
    assert lifecycle.enter(RUNNING) and lifecycle.states == []
    assert list(tmp_path.iterdir()) == []


def test_a_file_that_cannot_be_written_is_told_once_and_the_run_goes_on(tmp_path):
    not_a_folder = tmp_path / "logs"
    not_a_folder.write_text("")                # so nothing can be written under it, even as root
    lifecycle = LifecycleFile(str(not_a_folder / "biped_sim.lifecycle"))
    assert not lifecycle.enter(RUNNING)
    assert "cannot write" in lifecycle.failure and "biped_sim.lifecycle" in lifecycle.failure
    assert not lifecycle.enter("finished") and lifecycle.states == []
    assert not handshake_done(not_a_folder / "biped_sim.lifecycle")


def test_a_reader_never_sees_part_of_a_state_while_the_plant_writes(tmp_path):
    path = tmp_path / "biped_sim.lifecycle"
    lifecycle = LifecycleFile(str(path))
    states = [f"state{i}" for i in range(300)]
    seen, done = [], threading.Event()

    def read():
        while not done.is_set():
            seen.append(read_states(path))

    reader = threading.Thread(target=read)
    reader.start()
    try:
        for state in states:
            lifecycle.enter(state)
    finally:
        done.set()
        reader.join()
    assert seen
    for states_read in seen:
        assert states_read == states[:len(states_read)]
