"""Tests for granwall.execute.scheduler: script templates, quoting, local runs, fakes and a real Slurm."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

from granwall.execute import scheduler as sch
from granwall.execute.scheduler import Job, Resources, job_state, render_script, submit

sys.path.insert(0, str(Path(__file__).parent))
from slurm_cluster import slurm  # noqa: E402,F401  (also registered by conftest's pytest_plugins)

# Quotes, a command substitution, backticks, globbing, an unset variable and a canary that
# would leave a file behind if the shell ever evaluated it.
NASTY = "it's \"quoted\" $(rm -rf /) `touch PWNED` ; & | * \\ $HOME ${NOPE} $(touch PWNED)"
NASTY_DIR = "we'ird \"dir\" with spaces $(rm -rf /)"  # the '/' makes two path components
BATCH = ("slurm", "pbs", "lsf")


def _job(tmp_path: Path, **kw) -> Job:
    kw.setdefault("name", "relax")
    kw.setdefault("workdir", tmp_path / "run")
    kw.setdefault("command", ["lmp", "-in", "in.relax"])
    return Job(**kw)


def _directives(text: str, prefix: str) -> list[str]:
    return [line[len(prefix) + 1:] for line in text.splitlines() if line.startswith(prefix + " ")]


# --------------------------------------------------------------------------
# (a) rendering
# --------------------------------------------------------------------------

FULL = Resources(nodes=2, tasks=8, cpus_per_task=2, walltime="1-02:03:04",
                 partition="compute", account="proj42", memory="4G")


def test_slurm_directives(tmp_path):
    text = render_script(_job(tmp_path, resources=FULL), "slurm", [])
    wd = (tmp_path / "run").absolute()
    assert text.startswith("#!/bin/bash\n")
    assert _directives(text, "#SBATCH") == [
        "--job-name=relax", f"--output={wd}/relax.%j.out", f"--error={wd}/relax.%j.err",
        "--nodes=2", "--ntasks=8", "--cpus-per-task=2", "--time=1-02:03:04",
        "--partition=compute", "--account=proj42", "--mem=4G",
    ]


def test_pbs_directives(tmp_path):
    text = render_script(_job(tmp_path, resources=FULL), "pbs", [])
    wd = (tmp_path / "run").absolute()
    assert _directives(text, "#PBS") == [
        "-N relax", f"-o {wd}/relax.pbs.out", f"-e {wd}/relax.pbs.err",
        "-l select=2:ncpus=8:mpiprocs=4:ompthreads=2:mem=4gb", "-l walltime=26:03:04",
        "-q compute", "-A proj42",
    ]


def test_lsf_directives(tmp_path):
    text = render_script(_job(tmp_path, resources=FULL), "lsf", [])
    wd = (tmp_path / "run").absolute()
    assert _directives(text, "#BSUB") == [
        "-J relax", f"-o {wd}/relax.%J.out", f"-e {wd}/relax.%J.err", "-n 8", "-W 26:04",
        '-R "span[ptile=4]"', '-R "affinity[core(2)]"', "-q compute", "-P proj42",
        "-M 4GB", '-R "rusage[mem=4GB]"',
    ]


def test_flux_directives(tmp_path):
    """RFC 36 directives in one block; walltime in minutes (rounded up); no memory request (a comment)."""
    text = render_script(_job(tmp_path, resources=FULL), "flux", [])
    wd = (tmp_path / "run").absolute()
    assert _directives(text, "# flux:") == [
        "--job-name=relax", f"--output={wd}/relax.{{{{id}}}}.out", f"--error={wd}/relax.{{{{id}}}}.err",
        "-N 2", "-n 8", "-c 2", "-t 1564m", "-q compute", "--setattr=system.bank=proj42",
    ]
    lines = text.splitlines()
    block = [i for i, line in enumerate(lines) if line.startswith("# flux:")]
    assert block == list(range(1, 10))  # right after the shebang, nothing between them
    assert lines[10] == "# memory 4G: not requested (Flux core does not schedule memory)"


def test_minimal_resources_leave_optional_directives_out(tmp_path):
    text = render_script(_job(tmp_path), "slurm", [])
    assert not any(k in text for k in ("--partition", "--account", "--mem", "--dependency"))
    assert "-l select=1:ncpus=1:mpiprocs=1\n" in render_script(_job(tmp_path), "pbs", [])
    assert "#BSUB -W 1:00\n" in render_script(_job(tmp_path), "lsf", [])


@pytest.mark.parametrize(
    "scheduler, line",
    [
        ("slurm", "#SBATCH --dependency=afterok:11:12"),
        ("pbs", "#PBS -W depend=afterok:11:12"),
        ("lsf", '#BSUB -w "done(11) && done(12)"'),
        ("flux", "# flux: --dependency=afterok:11\n# flux: --dependency=afterok:12"),
        ("local", "# granwall local job relax; runs after: 11 12"),
    ],
)
def test_dependency_lines(tmp_path, scheduler, line):
    job = _job(tmp_path, after=("a", "b"))
    text = render_script(job, scheduler, ["11", "12"])
    assert line in text
    dep_lines = [x for x in text.splitlines() if "11" in x or "12" in x]
    assert len(dep_lines) == line.count("\n") + 1  # one line holds both ids (Flux: one line each)
    with pytest.raises(ValueError):
        render_script(job, scheduler, ["11"])  # one id for two dependencies
    with pytest.raises(ValueError):
        render_script(job, scheduler, ["11", "12; rm -rf ~"])


@pytest.mark.parametrize("scheduler", sch.SCHEDULERS)
def test_body_order_and_quoting(tmp_path, scheduler):
    job = _job(tmp_path, workdir=tmp_path / NASTY_DIR, command=["printf", "%s", NASTY],
               env={"GW_A": NASTY, "OMP_NUM_THREADS": "2"})
    lines = render_script(job, scheduler, []).splitlines()
    body = lines[lines.index("set -euo pipefail"):]
    assert body[1] == "cd -- " + shlex.quote(str(job.workdir.absolute()))
    assert body[2:4] == [f"export GW_A={shlex.quote(NASTY)}", "export OMP_NUM_THREADS=2"]
    assert shlex.split(body[4]) == ["printf", "%s", NASTY]  # argv survives the shell's parsing
    assert body[4] == body[-1]


@pytest.mark.parametrize("scheduler", sch.SCHEDULERS)
def test_nasty_script_runs_literally(tmp_path, scheduler):
    """bash -n passes and the script prints the argument (and env value) byte for byte."""
    workdir = tmp_path / NASTY_DIR
    job = _job(tmp_path, workdir=workdir, env={"GW_A": NASTY},
               command=["bash", "-c", 'printf "%s|%s|%s" "$1" "$GW_A" "$PWD"', "bash", NASTY])
    text = render_script(job, scheduler, [])
    path = sch.write_script(workdir / sch.script_name(scheduler), text)
    assert path.read_text() == text and os.access(path, os.X_OK)
    assert subprocess.run(["bash", "-n", str(path)], capture_output=True).returncode == 0
    out = subprocess.run(["bash", str(path)], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout == f"{NASTY}|{NASTY}|{workdir.absolute()}"
    assert not list(tmp_path.rglob("PWNED")) and not Path("PWNED").exists()


def test_unsafe_workdir_uses_relative_output_names(tmp_path):
    text = render_script(_job(tmp_path, workdir=tmp_path / "a b"), "slurm", [])
    assert "#SBATCH --output=relax.%j.out" in text.splitlines()


def test_local_submit_prints_argument_literally(tmp_path):
    workdir = tmp_path / NASTY_DIR
    [res] = submit([_job(tmp_path, workdir=workdir, command=["printf", "%s", NASTY])], "local")
    assert res.script_path == workdir.absolute() / "job.local.sh"
    assert res.script_path.read_text() == res.script_text
    assert job_state(res.job_id, "local") == "done"
    assert (workdir / "relax.local.out").read_text() == NASTY
    assert not list(tmp_path.rglob("PWNED"))


@pytest.mark.parametrize("walltime", ["1:00", "01:00", "10:60:00", "10:00:60", "1-24:00:00",
                                      "00:00:00", "1h", "", "1-1:00", " 01:00:00", None])
def test_invalid_walltime(walltime):
    with pytest.raises(ValueError):
        Resources(walltime=walltime)


@pytest.mark.parametrize("walltime", ["00:00:01", "48:00:00", "2-12:30:00", "1:00:00"])
def test_valid_walltime(walltime):
    assert Resources(walltime=walltime).walltime == walltime


@pytest.mark.parametrize("name", ["", "a b", "-x", ".hidden", "x;rm", "x/y", "naïve", "a\nb", "x" * 129])
def test_invalid_job_name(tmp_path, name):
    with pytest.raises(ValueError):
        Job(name=name, workdir=tmp_path, command=["true"])
    with pytest.raises(ValueError):
        Job(name="ok", workdir=tmp_path, command=["true"], after=(name,))


def test_sanitize_name():
    assert sch.sanitize_name("run 3/φ=0.6") == "run_3___0.6"
    assert sch.sanitize_name("-x") == "j-x"
    for text in ["", "a b", "$(x)", "é" * 300]:
        assert sch.validate_name(sch.sanitize_name(text))


@pytest.mark.parametrize(
    "kw",
    [
        {"command": "lmp -in in.x"}, {"command": []}, {"command": ["lmp", 3]},
        {"env": {"BAD-KEY": "1"}}, {"env": {"A": 1}}, {"after": ("relax",)},
        {"resources": "big"},
    ],
)
def test_invalid_job_fields(tmp_path, kw):
    with pytest.raises(ValueError):
        _job(tmp_path, **kw)


@pytest.mark.parametrize(
    "kw",
    [{"nodes": 0}, {"tasks": 1, "nodes": 2}, {"cpus_per_task": 1.5}, {"partition": "a b"},
     {"account": "x\n#SBATCH --uid=0"}, {"memory": "lots"}, {"memory": "0G"}],
)
def test_invalid_resources(kw):
    with pytest.raises(ValueError):
        Resources(**kw)


def test_unknown_scheduler(tmp_path):
    with pytest.raises(ValueError):
        render_script(_job(tmp_path), "condor", [])
    with pytest.raises(ValueError):
        job_state("1", "condor")
    with pytest.raises(ValueError):
        job_state("--all", "slurm")


def test_submit_checks_order_and_names(tmp_path):
    a, b = _job(tmp_path, name="a"), _job(tmp_path, name="b", after=("a",))
    with pytest.raises(ValueError, match="earlier"):
        submit([b, a], "local", dry_run=True)
    with pytest.raises(ValueError, match="duplicate"):
        submit([a, a], "local", dry_run=True)


@pytest.mark.parametrize("scheduler", sch.SCHEDULERS)
def test_dry_run_writes_nothing(tmp_path, scheduler):
    jobs = [_job(tmp_path, name="a", workdir=tmp_path / "a"),
            _job(tmp_path, name="b", workdir=tmp_path / "b", after=("a",))]
    res = submit(jobs, scheduler, dry_run=True)
    assert [r.job_id for r in res] == [None, None]
    assert "<id:a>" in res[1].script_text and "<id:" not in res[0].script_text
    assert res[1].script_path == (tmp_path / "b" / f"job.{scheduler}.sh").absolute()
    assert not any(tmp_path.iterdir())
    for r in res:
        assert subprocess.run(["bash", "-n"], input=r.script_text, text=True).returncode == 0


def test_local_chain_stops_dependents_of_a_failure(tmp_path):
    log = tmp_path / "log.txt"

    def step(name, *after, code=0):
        cmd = ["bash", "-c", 'echo "$1" >> "$2"; exit "$3"', "bash", name, str(log), str(code)]
        return Job(name=name, workdir=tmp_path / name, command=cmd, after=after)

    res = submit([step("a"), step("bad", "a", code=1), step("child", "bad"),
                  step("grandchild", "child"), step("other", "a")], "local")
    states = {r.name: job_state(r.job_id, "local") for r in res}
    assert states == {"a": "done", "bad": "failed", "child": "failed",
                      "grandchild": "failed", "other": "done"}
    assert log.read_text().split() == ["a", "bad", "other"]
    assert len({r.job_id for r in res}) == 5
    assert job_state("local-999999", "local") == "unknown"


# --------------------------------------------------------------------------
# Fake scheduler commands (no cluster needed)
# --------------------------------------------------------------------------


def _fake_bin(tmp_path: Path, name: str, body: str) -> dict[str, str]:
    """Put an executable ``name`` first on PATH; return the env for submit()."""
    bindir = tmp_path / "bin"
    bindir.mkdir(exist_ok=True)
    tool = bindir / name
    tool.write_text("#!/bin/bash\n" + body)
    tool.chmod(0o755)
    return {"PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}", "FAKE_LOG": str(tmp_path / "calls")}


@pytest.mark.parametrize("scheduler, tool, body, ids, dependency, call", [
    ("slurm", "sbatch", 'n=$(($(wc -l < "$FAKE_LOG" 2>/dev/null || echo 0) + 40))\n'
                        'echo "$PWD|$*" >> "$FAKE_LOG"; echo "$n;cluster"\n',
     ["40", "41"], "#SBATCH --dependency=afterok:40", "--parsable {script}"),
    # Flux: FLUX_F58_FORCE_ASCII is set; an id printed with the F58 'ƒ' is recorded with 'f'
    ("flux", "flux", 'echo "$PWD|$*|$FLUX_F58_FORCE_ASCII" >> "$FAKE_LOG"\n'
                     'n=$(wc -l < "$FAKE_LOG"); [ "$n" = 1 ] && echo "\u0192Abc1" || echo fXyz2\n',
     ["fAbc1", "fXyz2"], "# flux: --dependency=afterok:fAbc1", "batch {script}|1"),
])
def test_fake_submit_ids_and_dependencies(tmp_path, scheduler, tool, body, ids, dependency, call):
    """Each script is submitted from its workdir, its id read, and the next job waits for it."""
    env = _fake_bin(tmp_path, tool, body)
    jobs = [_job(tmp_path, name="a", workdir=tmp_path / "a"),
            _job(tmp_path, name="b", workdir=tmp_path / "b", after=("a",))]
    res = submit(jobs, scheduler, env=env)
    assert [r.job_id for r in res] == ids
    assert dependency in res[1].script_text.splitlines()
    calls = (tmp_path / "calls").read_text().splitlines()
    assert calls[1] == f"{(tmp_path / 'b').absolute()}|" + call.format(script=res[1].script_path)
    assert res[1].script_path.read_text() == res[1].script_text


def test_fake_sbatch_failure_raises_with_stderr(tmp_path):
    env = _fake_bin(tmp_path, "sbatch", 'echo "sbatch: error: invalid partition specified: nope" >&2; exit 1\n')
    with pytest.raises(RuntimeError, match=r"'relax'.*invalid partition specified: nope"):
        submit([_job(tmp_path)], "slurm", env=env)


def test_fake_sbatch_garbage_output(tmp_path):
    env = _fake_bin(tmp_path, "sbatch", "echo 'Submitted batch job'\n")
    with pytest.raises(RuntimeError, match="job id"):
        submit([_job(tmp_path)], "slurm", env=env)


def test_fake_qsub_and_bsub(tmp_path):
    env = _fake_bin(tmp_path, "qsub", 'echo "$*" >> "$FAKE_LOG"; echo 7.pbs01\n')
    env = _fake_bin(tmp_path, "bsub", 'cat > "$FAKE_LOG.stdin"; echo "Job <9> is submitted to queue <normal>."\n')
    jobs = [_job(tmp_path, name="a"), _job(tmp_path, name="b", after=("a",))]
    res = submit(jobs, "pbs", env=env)
    assert [r.job_id for r in res] == ["7.pbs01", "7.pbs01"]
    assert "#PBS -W depend=afterok:7.pbs01" in res[1].script_text
    [res] = submit([_job(tmp_path)], "lsf", env=env)
    assert res.job_id == "9"
    assert (tmp_path / "calls.stdin").read_text() == res.script_text


@pytest.mark.parametrize("word, state", [("PENDING", "pending"), ("RUNNING", "running"),
                                         ("COMPLETED", "done"), ("FAILED", "failed"),
                                         ("CANCELED", "failed"), ("TIMEOUT", "failed"), ("", "unknown")])
def test_flux_state_with_a_fake(tmp_path, word, state):
    env = _fake_bin(tmp_path, "flux", f'[ "$*" = "jobs -n -o {{status}} fAbc1" ] && echo "{word}"\n')
    assert job_state("fAbc1", "flux", env) == state


def test_missing_scheduler_binary(tmp_path):
    with pytest.raises(RuntimeError, match="qsub"):
        submit([_job(tmp_path)], "pbs", env={"PATH": str(tmp_path)})


def test_state_parsing_with_fakes(tmp_path):
    env = _fake_bin(tmp_path, "squeue", "exit 0\n")
    env = _fake_bin(tmp_path, "scontrol", 'echo "JobId=$3 JobName=x"; echo "   JobState=CANCELLED Reason=None"\n')
    assert job_state("5", "slurm", env) == "failed"
    env = _fake_bin(tmp_path, "qstat", 'printf "Job Id: 3.s\\n    job_state = F\\n    Exit_status = 0\\n"\n')
    assert job_state("3.s", "pbs", env) == "done"
    env = _fake_bin(tmp_path, "bjobs", "echo RUN\n")
    assert job_state("9", "lsf", env) == "running"


def test_the_registry_is_what_the_cli_runner_and_launchers_read(monkeypatch):
    """--scheduler's choices are the registry's names; a run records the batch job it runs in from
    the scheduler's job-id variable (a Flux id in ASCII); srun and flux run get their own rank flags."""
    from granwall import cli
    from granwall.execute import runner, schedulers

    option = next(p for p in cli.submit.params if p.name == "scheduler")
    assert tuple(option.type.choices) == schedulers.SCHEDULERS == ("slurm", "pbs", "lsf", "flux", "local")
    for name in schedulers.SCHEDULERS:
        monkeypatch.delenv(schedulers.get(name).job_id_env or "GW_NONE", raising=False)
    assert schedulers.running_job() is None
    monkeypatch.setenv("FLUX_JOB_ID", "\u0192Abc1")
    assert schedulers.running_job() == {"scheduler": "flux", "job_id": "fAbc1"}
    monkeypatch.setenv("PBS_JOBID", "7.pbs01")  # Flux started inside a PBS job: the inner job is the run's
    assert schedulers.running_job() == {"scheduler": "flux", "job_id": "fAbc1"}
    monkeypatch.delenv("FLUX_JOB_ID")
    assert schedulers.running_job() == {"scheduler": "pbs", "job_id": "7.pbs01"}
    argv = runner.command("motion.in", 2, 1, launcher="/usr/bin/flux")
    assert argv[:4] == ["/usr/bin/flux", "run", "-n", "2"] and "-in" in argv
    assert runner.command("motion.in", 2, 1, launcher="srun")[:4] == ["srun", "--mpi=pmi2", "-n", "2"]
    assert runner.command("motion.in", 2, 1, launcher="srun", lmp="/opt/lmp")[:3] == ["srun", "-n", "2"]
    assert runner.command("motion.in", 2, 1, launcher="mpiexec")[:3] == ["mpiexec", "-np", "2"]
    # threads: each rank gets its cores from the scheduler's launcher too (else N x c threads share N cores)
    assert runner.command("motion.in", 2, 4, launcher="srun")[:5] == ["srun", "--mpi=pmi2", "-n", "2",
                                                                     "--cpus-per-task=4"]
    assert runner.command("motion.in", 2, 4, launcher="flux")[:6] == ["flux", "run", "-n", "2", "-c", "4"]
    with pytest.raises(ValueError, match="choose one of slurm, pbs, lsf, flux, local"):
        schedulers.get("condor")


# --------------------------------------------------------------------------
# (b) a real single-node Slurm
# --------------------------------------------------------------------------

def _stamp_job(name: str, workdir: Path, log: Path, *after: str, code: int = 0) -> Job:
    """Append '<name> <epoch seconds>' to ``log``, then exit with ``code``."""
    script = 'printf "%s %s\\n" "$1" "$(date +%s.%N)" >> "$2"; exit "$3"'
    return Job(name=name, workdir=workdir, after=after, env={"GW_TEST": name},
               command=["bash", "-c", script, "bash", name, str(log), str(code)],
               resources=Resources(walltime="00:05:00"))


def _wait(job_id: str, env, until, timeout: float = 60.0) -> str:
    """Poll job_state until ``until(state)``; return the last state."""
    deadline = time.monotonic() + timeout
    state = job_state(job_id, "slurm", env)
    while not until(state) and time.monotonic() < deadline:
        time.sleep(0.5)
        state = job_state(job_id, "slurm", env)
    return state


def _squeue(job_id: str, fmt: str, env) -> str:
    return subprocess.run(["squeue", "-h", "-j", job_id, "-o", fmt], env=env,
                          capture_output=True, text=True).stdout.strip()


@pytest.mark.slurm
def test_slurm_chain_runs_in_order(slurm, tmp_path):
    log = tmp_path / "log.txt"
    first, second = tmp_path / "first", tmp_path / "second job dir"  # second: relative output names
    res = submit([_stamp_job("first", first, log), _stamp_job("second", second, log, "first")],
                 "slurm", env=slurm.env)
    ids = [r.job_id for r in res]
    assert all(i.isdigit() for i in ids)
    assert f"#SBATCH --dependency=afterok:{ids[0]}" in res[1].script_text
    states = [_wait(i, slurm.env, lambda s: s in ("done", "failed", "unknown")) for i in ids]
    assert states == ["done", "done"], (states, log.read_text() if log.exists() else "")
    rows = [line.split() for line in log.read_text().splitlines()]
    assert [r[0] for r in rows] == ["first", "second"]
    assert float(rows[0][1]) <= float(rows[1][1])
    assert (first / f"first.{ids[0]}.out").exists()
    assert (second / f"second.{ids[1]}.out").exists()  # relative name, resolved in the workdir


@pytest.mark.slurm
def test_slurm_failure_blocks_dependent(slurm, tmp_path):
    log = tmp_path / "log.txt"
    res = submit([_stamp_job("bad", tmp_path / "bad", log, code=1),
                  _stamp_job("child", tmp_path / "child", log, "bad")], "slurm", env=slurm.env)
    bad, child = (r.job_id for r in res)
    try:
        assert _wait(bad, slurm.env, lambda s: s in ("done", "failed", "unknown")) == "failed"
        reason = ""
        deadline = time.monotonic() + 30
        while reason != "DependencyNeverSatisfied" and time.monotonic() < deadline:
            time.sleep(0.5)
            reason = _squeue(child, "%r", slurm.env)
        assert reason == "DependencyNeverSatisfied"
        assert job_state(child, "slurm", slurm.env) == "pending"
    finally:
        subprocess.run(["scancel", child], env=slurm.env, check=True)
    assert _wait(child, slurm.env, lambda s: s != "pending", timeout=30) == "failed"  # CANCELLED
    assert [line.split()[0] for line in log.read_text().splitlines()] == ["bad"]


@pytest.mark.slurm
def test_slurm_rejection_raises(slurm, tmp_path):
    job = _job(tmp_path, command=["true"], resources=Resources(partition="nosuchpartition"))
    with pytest.raises(RuntimeError, match=r"sbatch failed to submit job 'relax'.*(?i:invalid partition)"):
        submit([job], "slurm", env=slurm.env)


@pytest.mark.slurm
def test_slurm_unknown_job(slurm):
    assert job_state("987654", "slurm", slurm.env) == "unknown"
