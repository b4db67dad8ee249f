"""A throw-away single-node Slurm for tests (needs root, slurm-wlm and munge).

``SlurmCluster`` starts munged, slurmctld and slurmd from a private temp
folder (own munge key and socket, own free ports on 127.0.0.1, own state,
spool, log and pid files), waits until ``sinfo`` shows the node idle, and
stops everything by pid file at the end.  Install the packages with
``bash .ci/slurm-install.sh``.

Pytest wiring: ``tests/conftest.py`` holds ``pytest_plugins = ["slurm_cluster"]``
(or a test module does ``from slurm_cluster import slurm``); tests then take
the session-scoped ``slurm`` fixture, which skips when Slurm is unavailable::

    @pytest.mark.slurm
    def test_x(slurm):
        subprocess.run(["sinfo"], env=slurm.env, check=True)
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

__all__ = ["SlurmCluster", "SlurmUnavailable", "make_slurm_fixture", "slurm"]

PARTITION = "debug"
_SYSTEM_MUNGE_SOCKET = Path("/run/munge/munge.socket.2")
_SLURM_TOOLS = ("sbatch", "squeue", "sinfo", "scontrol", "scancel", "slurmctld", "slurmd")


class SlurmUnavailable(RuntimeError):
    """Slurm cannot run here; the message says why."""


def _real_memory_mb() -> int:
    """90 % of this machine's memory (MiB): the node's RealMemory, so that jobs asking for memory
    (granwall's estimate, --mem) fit it (Slurm's default, 1 MiB, refuses them)."""
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20 * 0.9)


def _free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _tail(path: Path, lines: int = 8) -> str:
    """Last lines of a log file, for error messages."""
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no log)"


def _wait_for(predicate, timeout: float, interval: float = 0.25) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class SlurmCluster:
    """One-node Slurm rooted in a temp folder; use as a context manager.

    After :meth:`start`: ``conf`` is the slurm.conf path, ``env`` a full
    environment (``os.environ`` + ``SLURM_CONF``) for subprocesses,
    ``extra_env`` only the additions, ``node`` the node name and
    ``partition`` the default partition.
    """

    def __init__(self, root: Path | None = None, startup_timeout: float = 30.0) -> None:
        self._own_root = root is None
        self.root = Path(root) if root else Path(tempfile.mkdtemp(prefix="gw-slurm-"))
        self.startup_timeout = startup_timeout
        self.node = socket.gethostname().split(".")[0]
        self.partition = PARTITION
        self.cpus = os.cpu_count() or 1
        self.conf = self.root / "slurm.conf"
        self.munge_socket: Path | None = None
        self.extra_env: dict[str, str] = {"SLURM_CONF": str(self.conf)}
        self.env: dict[str, str] = {**os.environ, **self.extra_env}
        self._pidfiles: list[Path] = []  # daemons we started, stopped in reverse order

    # ---- lifecycle -------------------------------------------------------

    def __enter__(self) -> "SlurmCluster":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        """Start munged (or reuse the system one), slurmctld and slurmd; raise SlurmUnavailable."""
        try:
            self._check_installed()
            self.root.chmod(0o755)  # munged needs execute permission for all on its socket path
            self._start_munge()
            self._write_conf()
            self._start_daemon("slurmctld", ["slurmctld", "-f", str(self.conf)], "slurmctld")
            self._start_daemon("slurmd", ["slurmd", "-f", str(self.conf), "-N", self.node], "slurmd")
            self._wait_idle()
        except BaseException:
            self.stop()
            raise

    def stop(self) -> None:
        """Stop every daemon we started (by pid file), then remove our temp folder."""
        for pidfile in reversed(self._pidfiles):
            self._stop_pidfile(pidfile)
        self._pidfiles.clear()
        if self._own_root and os.environ.get("GRANWALL_KEEP_SLURM") != "1":
            shutil.rmtree(self.root, ignore_errors=True)

    # ---- steps -----------------------------------------------------------

    def _check_installed(self) -> None:
        missing = [tool for tool in _SLURM_TOOLS if shutil.which(tool) is None]
        if missing:
            raise SlurmUnavailable(
                f"Slurm not installed (missing {', '.join(missing)}); run `bash .ci/slurm-install.sh`"
            )
        if os.geteuid() != 0:
            raise SlurmUnavailable("the local Slurm test cluster needs root (SlurmUser=root)")

    def _start_munge(self) -> None:
        """Own munged on a private socket; fall back to a working system munged."""
        if shutil.which("munged"):
            key = self.root / "munge.key"
            self._make_munge_key(key)
            sock, pidfile = self.root / "munge.sock", self.root / "munged.pid"
            argv = [
                "munged", f"--socket={sock}", f"--key-file={key}", f"--pid-file={pidfile}",
                f"--log-file={self.root / 'munged.log'}", f"--seed-file={self.root / 'munged.seed'}",
            ]
            proc = subprocess.run(argv, capture_output=True, text=True, timeout=30)
            if proc.returncode == 0 and _wait_for(pidfile.exists, 5):
                self._pidfiles.append(pidfile)
                self.munge_socket = sock
                return
            own_error = proc.stderr.strip() or _tail(self.root / "munged.log", 3)
        else:
            own_error = "munged not installed"
        if self._munge_works(_SYSTEM_MUNGE_SOCKET):
            self.munge_socket = None  # the system socket is Slurm's default
            return
        raise SlurmUnavailable(f"cannot start munged ({own_error}) and no system munged answers")

    @staticmethod
    def _make_munge_key(key: Path) -> None:
        """A fresh key with mungekey, or 1 KiB of urandom where mungekey is missing."""
        if shutil.which("mungekey"):
            subprocess.run(["mungekey", "-c", "-k", str(key)], check=True, capture_output=True, timeout=30)
            return
        fd = os.open(key, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as handle:
            handle.write(os.urandom(1024))

    @staticmethod
    def _munge_works(sock: Path) -> bool:
        if not (shutil.which("munge") and shutil.which("unmunge") and sock.exists()):
            return False
        enc = subprocess.run(["munge", "-n", "-S", str(sock)], capture_output=True, timeout=10)
        if enc.returncode != 0:
            return False
        dec = subprocess.run(["unmunge", "-S", str(sock)], input=enc.stdout, capture_output=True, timeout=10)
        return dec.returncode == 0

    def _write_conf(self) -> None:
        """slurm.conf (and an empty plugstack.conf) with every path inside ``root``."""
        r = self.root
        for sub in ("state", "spool"):
            (r / sub).mkdir(exist_ok=True)
        (r / "plugstack.conf").write_text("")
        auth_info = f"AuthInfo=socket={self.munge_socket}\n" if self.munge_socket else ""
        self.conf.write_text(
            f"""# granwall test cluster (tests/slurm_cluster.py)
ClusterName=granwalltest
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
{auth_info}StateSaveLocation={r / 'state'}
SlurmdSpoolDir={r / 'spool'}
SlurmctldPidFile={r / 'slurmctld.pid'}
SlurmdPidFile={r / 'slurmd.pid'}
SlurmctldLogFile={r / 'slurmctld.log'}
SlurmdLogFile={r / 'slurmd.log'}
PlugStackConfig={r / 'plugstack.conf'}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
KillWait=5
InactiveLimit=0
SlurmctldDebug=info
SlurmdDebug=info
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={_real_memory_mb()} State=UNKNOWN
PartitionName={self.partition} Nodes={self.node} Default=YES MaxTime=7-00:00:00 State=UP
"""
        )

    def _start_daemon(self, name: str, argv: list[str], stem: str) -> None:
        """Start a forking Slurm daemon and wait for its pid file."""
        pidfile = self.root / f"{stem}.pid"
        proc = subprocess.run(argv, env=self.env, capture_output=True, text=True, timeout=60)
        if proc.returncode != 0 or not _wait_for(pidfile.exists, 10):
            raise SlurmUnavailable(
                f"{name} did not start (exit {proc.returncode}): {proc.stderr.strip()}\n"
                f"{_tail(self.root / f'{stem}.log')}"
            )
        self._pidfiles.append(pidfile)

    def _node_state(self) -> str:
        proc = subprocess.run(
            ["sinfo", "-h", "-N", "-n", self.node, "-o", "%T"],
            env=self.env, capture_output=True, text=True, timeout=30,
        )
        return proc.stdout.strip() if proc.returncode == 0 else ""

    def _wait_idle(self) -> None:
        if not _wait_for(lambda: self._node_state() == "idle", self.startup_timeout, 0.5):
            raise SlurmUnavailable(
                f"node {self.node} not idle after {self.startup_timeout:.0f} s "
                f"(sinfo says {self._node_state() or 'nothing'})\n"
                f"slurmctld.log:\n{_tail(self.root / 'slurmctld.log')}\n"
                f"slurmd.log:\n{_tail(self.root / 'slurmd.log')}"
            )

    def _stop_pidfile(self, pidfile: Path, timeout: float = 15.0) -> None:
        """SIGTERM the pid in ``pidfile`` (only if it still runs from our root), then SIGKILL."""
        try:
            pid = int(pidfile.read_text().split()[0])
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            return
        if str(self.root).encode() not in cmdline:
            return  # the pid was reused by someone else's process
        os.kill(pid, signal.SIGTERM)
        if not _wait_for(lambda: not _alive(pid), timeout, 0.2):
            os.kill(pid, signal.SIGKILL)
            _wait_for(lambda: not _alive(pid), 5, 0.2)


# --------------------------------------------------------------------------
# pytest
# --------------------------------------------------------------------------

_shared: dict[str, object] = {"cluster": None, "users": 0, "error": None}


def _acquire() -> SlurmCluster:
    """Start the process-wide cluster once (several fixture copies share it)."""
    if _shared["error"]:
        raise SlurmUnavailable(_shared["error"])
    if _shared["cluster"] is None:
        cluster = SlurmCluster()
        try:
            cluster.start()
        except (SlurmUnavailable, OSError, subprocess.SubprocessError) as exc:
            _shared["error"] = str(exc)
            raise SlurmUnavailable(str(exc)) from exc
        _shared["cluster"] = cluster
    _shared["users"] += 1
    return _shared["cluster"]


def _release() -> None:
    _shared["users"] -= 1
    if _shared["users"] <= 0 and _shared["cluster"] is not None:
        _shared["cluster"].stop()
        _shared["cluster"] = None


def make_slurm_fixture(scope: str = "session"):
    """Build a pytest fixture yielding a started :class:`SlurmCluster`, or skipping with the reason."""

    @pytest.fixture(scope=scope)
    def slurm_fixture():
        """A started single-node Slurm (skips when Slurm cannot run here)."""
        try:
            cluster = _acquire()
        except SlurmUnavailable as exc:
            pytest.skip(f"local Slurm unavailable: {exc}")
        try:
            yield cluster
        finally:
            _release()

    return slurm_fixture


#: Session-scoped single-node Slurm (skips when Slurm cannot run here).
slurm = make_slurm_fixture()
