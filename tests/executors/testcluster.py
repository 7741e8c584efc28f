"""A throwaway single-node SLURM cluster (slurmctld + slurmd + munge from Debian's
packages) for the test suite and bench/slurm_overhead.py; not used by shearbox itself, so it
lives with the tests (the bench imports it as tests.executors.testcluster).

Follows the recipe measured on this kind of machine (root, no systemd, no cgroups):
``slurm.conf`` in a scratch folder with its own ports, a munged of its own on a private
socket (``AuthInfo=socket=...``, so that clusters of concurrent test runs never share
or stop one another's munged), then slurmctld and slurmd; the node is up within a
second. ``stop()`` cancels this cluster's jobs, shuts it down and waits for the daemons
it started (by their recorded PIDs; nothing is killed by name).

By default the cluster does *not* set ``DependencyParameters=kill_invalid_depend``, as
a user cannot at a real site: a failed stage's dependents are cancelled only because
shearbox asks ``--kill-on-invalid-dep=yes`` per job.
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

BINARIES = ("slurmctld", "slurmd", "munged", "sbatch", "squeue", "scontrol", "scancel", "sinfo")
MUNGE_KEY = Path("/etc/munge/munge.key")


def missing() -> str | None:
    """Why a test cluster cannot start here (None: it can)."""
    absent = [b for b in BINARIES if shutil.which(b) is None
              and not Path("/usr/sbin", b).exists()]
    if absent:
        return f"SLURM/munge binaries absent ({', '.join(absent)}): `make setup` installs them"
    if os.geteuid() != 0:
        return "the test cluster's slurmd must run as root"
    return None


def _exe(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _alive(pid: int) -> bool:
    """Running and not a zombie (PID 1 reaps daemons slowly)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _wait_for(predicate, timeout: float, what: str, poll: float = 0.1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(poll)
    raise RuntimeError(f"test cluster: {what} not within {timeout:.0f} s")


class LocalCluster:
    def __init__(self, root: Path, cpus: int | None = None, kill_invalid_depend: bool = False):
        self.root = Path(root)
        self.cpus = cpus or os.cpu_count() or 1
        self.kill_invalid_depend = kill_invalid_depend
        self.host = socket.gethostname().split(".")[0]
        self.conf = self.root / "etc" / "slurm.conf"
        self.pids: dict[str, int] = {}
        self._old_conf: str | None = None
        # munged checks every folder above its socket: one that the munge user can enter,
        # writable by nobody else (/tmp is sticky), outside a 0700 pytest folder
        self.munge_dir = Path(tempfile.mkdtemp(prefix="shearbox-munge-", dir="/tmp"))
        self.munge_socket = self.munge_dir / "munge.socket"

    # ------------------------------------------------------------------ set-up
    def write_conf(self) -> None:
        d = self.root
        for sub in ("etc", "state", "spool", "log"):
            (d / sub).mkdir(parents=True, exist_ok=True)
        lines = [
            "ClusterName=shearboxtest",
            f"SlurmctldHost={self.host}(127.0.0.1)",
            f"SlurmctldPort={_free_port()}", f"SlurmdPort={_free_port()}",
            "SlurmUser=root", "SlurmdUser=root",
            "AuthType=auth/munge", "CredType=cred/munge", f"AuthInfo=socket={self.munge_socket}",
            f"StateSaveLocation={d}/state", f"SlurmdSpoolDir={d}/spool",
            f"SlurmctldPidFile={d}/slurmctld.pid", f"SlurmdPidFile={d}/slurmd.pid",
            f"SlurmctldLogFile={d}/log/slurmctld.log", f"SlurmdLogFile={d}/log/slurmd.log",
            "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
            "JobAcctGatherType=jobacct_gather/none", "AccountingStorageType=accounting_storage/none",
            "JobCompType=jobcomp/filetxt", f"JobCompLoc={d}/log/jobcomp.txt",
            "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
            "SchedulerType=sched/backfill", "SchedulerParameters=batch_sched_delay=0",
            "MpiDefault=none", "SlurmdParameters=config_overrides", "MailProg=/bin/true",
            "ReturnToService=2", "MinJobAge=600", "KillWait=5", "InactiveLimit=0",
            f"NodeName={self.host} NodeAddr=127.0.0.1 CPUs={self.cpus} State=UNKNOWN",
            "PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
        ]
        if self.kill_invalid_depend:
            lines.append("DependencyParameters=kill_invalid_depend")
        self.conf.write_text("\n".join(lines) + "\n")

    @property
    def env(self) -> dict[str, str]:
        return {"SLURM_CONF": str(self.conf)}

    def _run(self, *cmd: str, check: bool = True, timeout: float = 60) -> subprocess.CompletedProcess:
        return subprocess.run(list(cmd), env=dict(os.environ, **self.env), capture_output=True,
                              text=True, timeout=timeout, check=check, stdin=subprocess.DEVNULL)

    def _munge_answers(self) -> bool:
        sock = str(self.munge_socket)
        try:
            cred = subprocess.run(["munge", "-S", sock, "-n"], capture_output=True, timeout=10)
            if cred.returncode != 0:
                return False
            return subprocess.run(["unmunge", "-S", sock], input=cred.stdout, capture_output=True,
                                  timeout=10).returncode == 0
        except (OSError, subprocess.SubprocessError):
            return False

    def _start_munge(self) -> None:
        if not MUNGE_KEY.exists():   # Debian's munge package makes one; make it if missing
            subprocess.run(["runuser", "-u", "munge", "--", "mungekey", "--create"], check=True)
        d = self.munge_dir
        shutil.chown(d, "munge", "munge")
        d.chmod(0o755)
        subprocess.run(["runuser", "-u", "munge", "--", _exe("munged"), f"--socket={self.munge_socket}",
                        f"--pid-file={d}/munged.pid", f"--log-file={d}/munged.log",
                        f"--seed-file={d}/munged.seed", f"--key-file={MUNGE_KEY}"],
                       check=True, timeout=30, capture_output=True)
        pid_file = d / "munged.pid"
        self.pids["munged"] = int(_wait_for(lambda: pid_file.exists() and pid_file.read_text().strip(),
                                            10, "munged's pid file"))
        _wait_for(self._munge_answers, 10, "munge answering")

    def start(self) -> "LocalCluster":
        self.write_conf()
        self._old_conf = os.environ.get("SLURM_CONF")
        self._start_munge()
        env = dict(os.environ, **self.env)
        for daemon in ("slurmctld", "slurmd"):
            pid_file = self.root / f"{daemon}.pid"
            subprocess.run([_exe(daemon)], env=env, check=True, timeout=60,
                           stdin=subprocess.DEVNULL, capture_output=True)
            self.pids[daemon] = int(_wait_for(
                lambda: pid_file.exists() and pid_file.read_text().strip(), 20, f"{daemon}'s pid file"))
        _wait_for(lambda: self._run("sinfo", "-h", "-o", "%T", check=False).stdout.strip() == "idle",
                  60, "the node idle")
        os.environ["SLURM_CONF"] = str(self.conf)   # sbatch, squeue, ... and the jobs read it
        return self

    # ------------------------------------------------------------------ tear-down
    def stop(self) -> None:
        try:
            if "slurmctld" in self.pids and _alive(self.pids["slurmctld"]):
                self._run("scancel", "--user=root", check=False)
                try:
                    _wait_for(lambda: not self._run("squeue", "-h", check=False).stdout.strip(),
                              60, "the queue empty", poll=0.5)
                except RuntimeError:
                    pass
                self._run("scontrol", "shutdown", check=False)
            for daemon in ("slurmctld", "slurmd"):
                pid = self.pids.get(daemon)
                if pid is None:
                    continue
                try:
                    _wait_for(lambda: not _alive(pid), 30, f"{daemon} exiting", poll=0.2)
                except RuntimeError:
                    os.kill(pid, signal.SIGTERM)
            if "munged" in self.pids and _alive(self.pids["munged"]):
                os.kill(self.pids["munged"], signal.SIGTERM)
                try:
                    _wait_for(lambda: not _alive(self.pids["munged"]), 10, "munged exiting")
                except RuntimeError:
                    pass
            shutil.rmtree(self.munge_dir, ignore_errors=True)
        finally:
            if self._old_conf is None:
                os.environ.pop("SLURM_CONF", None)
            else:
                os.environ["SLURM_CONF"] = self._old_conf

    def __enter__(self) -> "LocalCluster":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def log_tail(self, lines: int = 20) -> str:
        out = []
        for name in ("slurmctld.log", "slurmd.log"):
            path = self.root / "log" / name
            if path.exists():
                out.append(f"--- {name}\n" + "\n".join(path.read_text(errors="replace").splitlines()[-lines:]))
        return "\n".join(out)
