"""Following a deck through its log: stages, thermo, speed, errors, progress."""

from pathlib import Path

from granwall.execute.monitor import LogFollower, parse_log, progress

LOG = """\
GRANWALL-STAGE begin fill step 0 kind fill max_steps 500000 target 1000
   Step          Time        v_n_mobile      v_ke_pp
         0   0              0              0
     50000   5              250            1.5
Loop time of 10 on 1 procs for 50000 steps with 500 atoms
GRANWALL-STAGE end fill step 50000 inserted 1000 of 1000
GRANWALL-STAGE begin settle step 50000 kind settle max_steps 100000
   Step          Time        v_n_mobile      v_ke_pp
     75000   7.5            1000           3e-06
"""


def test_parse_log_reads_stages_thermo_and_speed(tmp_path: Path):
    log = tmp_path / "log.lammps"
    log.write_text(LOG)
    state = parse_log(log)
    fill, settle = state.stages
    assert (fill.kind, fill.target, fill.end["inserted"]) == ("fill", 1000, 1000)
    assert fill.to_dict(1e-4)["matom_steps_per_s"] == 2.5  # 50000 steps x 500 atoms / 10 s
    assert state.step == 75000 and state.thermo["v_ke_pp"] == 3e-6
    assert progress(state) == ("settle", 0.25)


def test_follower_reads_a_growing_log_and_errors(tmp_path: Path):
    log = tmp_path / "log.lammps"
    follower = LogFollower(log)
    assert follower.poll().stages == []
    head, tail = LOG.split("Loop time")
    log.write_text(head)
    state = follower.poll()
    assert progress(state) == ("fill", 0.1)  # by simulated time: step 50000 of max_steps 500000
    assert progress(state, {"fill": 100000}) == ("fill", 0.5)  # of an expected 100000 steps
    log.write_text(head + "Loop time" + tail + "ERROR: Lost atoms: original 1021 current 1020 (src/thermo.cpp:494)\n")
    state = follower.poll()
    assert state.error.startswith("ERROR: Lost atoms") and state.current.label == "settle"
