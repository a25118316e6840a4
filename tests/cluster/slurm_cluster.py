"""A real single-node Slurm cluster on localhost, for the cluster test and the cluster benchmark.

``SlurmCluster(directory).start()`` writes a munge key and a ``slurm.conf`` for this host (its
short name, and the cores and memory ``slurmd -C`` reports) into ``directory``, links
/etc/slurm/slurm.conf to it (only where no slurm.conf exists; see ``_install_config``), starts
munged, slurmctld and slurmd in the foreground as child processes of this one (free ports,
munge socket, state, spool, pid and log files all inside ``directory``, so a munged or Slurm
already running on the machine is not disturbed), and waits until the node is idle. ``stop()``
cancels the cluster's jobs and ends exactly the daemons it started, and removes the link.
``env()`` is the environment in which Slurm's commands (and so Snakemake's Slurm executor) talk
to this cluster. ``attach()`` uses a cluster another process started in the same folder.

Accounting: without slurmdbd (``AccountingStorageType=accounting_storage/none``) ``sacct`` has
no jobs to show, so slurmctld writes every job that ends to a job completion log
(``JobCompType=jobcomp/filetxt``), which :meth:`SlurmCluster.completed_jobs` reads.

What the cluster needs: the Debian packages slurm-wlm and munge (``missing()`` names what is
absent), and root (slurmd starts jobs as their users, and the link lives in /etc).
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import time
from pathlib import Path

PROGRAMS = ("munged", "slurmctld", "slurmd", "sbatch", "srun", "squeue", "scancel", "scontrol", "sinfo")
PARTITION = "main"
ACCOUNT = "gnome"
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")


def missing():
    """The Slurm and munge programs that are not on PATH (or in /usr/sbin), as a list of names."""
    return [name for name in PROGRAMS if find(name) is None]


def find(name):
    return shutil.which(name) or shutil.which(name, path="/usr/sbin:/sbin")


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def node_description():
    """``slurmd -C``'s line for this host, as a dict (NodeName, CPUs, RealMemory, ...)."""
    output = subprocess.run([find("slurmd"), "-C"], capture_output=True, text=True, check=True).stdout
    line = next(line for line in output.splitlines() if line.startswith("NodeName="))
    return dict(field.split("=", 1) for field in line.split())


class SlurmCluster:
    """munged + slurmctld + slurmd on this host, configured and kept in ``directory``.

    ``partition`` and ``account`` are the names jobs are submitted with; an account needs no
    registration without slurmdbd, so any name is accepted.
    """

    def __init__(self, directory, *, partition=PARTITION, account=ACCOUNT):
        self.directory = Path(directory).resolve()
        self.partition = partition
        self.account = account
        self.processes = {}
        self.installed_conf = False
        self.attached = False
        self.conf = self.directory / "slurm.conf"
        self.jobcomp = self.directory / "jobcomp.txt"
        self.munge_socket = self.directory / "munge" / "munge.socket"

    # ------------------------------------------------------------ set up
    def write_config(self):
        """Write the munge key and slurm.conf; return the node's description."""
        for sub in ("munge", "state", "spool", "log"):
            (self.directory / sub).mkdir(parents=True, exist_ok=True)
        (self.directory / "munge").chmod(0o700)
        key = self.directory / "munge" / "munge.key"
        if not key.exists():
            key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        node = node_description()
        host = socket.gethostname().split(".")[0]
        self.node_name = node["NodeName"]
        cpus, memory = int(node["CPUs"]), int(node["RealMemory"])
        self.cpus, self.memory_mb = cpus, memory
        d = self.directory
        self.conf.write_text(
            "\n".join(
                [
                    "# A single-node test cluster, written by tests/cluster/slurm_cluster.py",
                    "ClusterName=gnometest",
                    f"SlurmctldHost={host}",
                    f"SlurmctldPort={free_port()}",
                    f"SlurmdPort={free_port()}",
                    "SlurmUser=root",
                    "SlurmdUser=root",
                    "AuthType=auth/munge",
                    "CredType=cred/munge",
                    f"AuthInfo=socket={self.munge_socket}",
                    f"StateSaveLocation={d / 'state'}",
                    f"SlurmdSpoolDir={d / 'spool'}",
                    f"SlurmctldPidFile={d / 'slurmctld.pid'}",
                    f"SlurmdPidFile={d / 'slurmd.pid'}",
                    f"SlurmctldLogFile={d / 'log' / 'slurmctld.log'}",
                    f"SlurmdLogFile={d / 'log' / 'slurmd.log'}",
                    "SlurmctldDebug=info",
                    "SlurmdDebug=info",
                    # No cgroups inside containers: plain process tracking, no task binding.
                    "ProctrackType=proctrack/linuxproc",
                    "TaskPlugin=task/none",
                    "MpiDefault=none",
                    "SchedulerType=sched/backfill",
                    "SelectType=select/cons_tres",
                    "SelectTypeParameters=CR_Core_Memory",
                    "ReturnToService=2",
                    "AccountingStorageType=accounting_storage/none",
                    "JobAcctGatherType=jobacct_gather/none",
                    "JobCompType=jobcomp/filetxt",
                    f"JobCompLoc={self.jobcomp}",
                    # Finished jobs stay visible to squeue for 5 minutes, as Slurm's default.
                    "MinJobAge=300",
                    "KillWait=5",
                    "SlurmdTimeout=60",
                    f"NodeName={self.node_name} NodeAddr=127.0.0.1 CPUs={cpus} "
                    + " ".join(f"{k}={node[k]}" for k in ("Boards", "SocketsPerBoard", "CoresPerSocket", "ThreadsPerCore") if k in node)
                    + f" RealMemory={memory} State=UNKNOWN",
                    f"PartitionName={self.partition} Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
                    "",
                ]
            )
        )
        return node

    def _install_config(self):
        """Make /etc/slurm/slurm.conf a link to this cluster's slurm.conf.

        Slurm's commands find their configuration through SLURM_CONF or at
        /etc/slurm/slurm.conf; inside a job, the Slurm executor's job step drops SLURM_*
        variables before it calls srun, so srun finds the cluster only where a real cluster
        keeps its configuration. An existing file is never replaced; a link left by a
        cluster whose folder is gone is.
        """
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        if SYSTEM_CONF.is_symlink() and not SYSTEM_CONF.exists():
            SYSTEM_CONF.unlink()
        if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
            raise RuntimeError(
                f"{SYSTEM_CONF} exists (a Slurm cluster is configured on this machine, or another "
                f"test cluster runs: {os.path.realpath(SYSTEM_CONF)}); refusing to replace it"
            )
        SYSTEM_CONF.symlink_to(self.conf)
        self.installed_conf = True

    def env(self):
        """The environment in which sbatch, squeue and scontrol talk to this cluster."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    def _spawn(self, name, command):
        log = open(self.directory / "log" / f"{name}.out", "ab")
        self.processes[name] = subprocess.Popen(
            command, stdout=log, stderr=subprocess.STDOUT, env=self.env(), start_new_session=True
        )
        log.close()

    def start(self, timeout=60):
        """Start munged, slurmctld and slurmd; wait (up to ``timeout`` s) for the node to be idle."""
        if missing():
            raise RuntimeError(f"Slurm is not installed: missing {', '.join(missing())}")
        if os.geteuid() != 0:
            raise RuntimeError("a Slurm test cluster needs root (slurmd starts jobs as their users)")
        self.write_config()
        try:
            self._install_config()
            d = self.directory / "munge"
            self._spawn(
                "munged",
                [find("munged"), "--foreground", "--force", f"--socket={self.munge_socket}",
                 f"--key-file={d / 'munge.key'}", f"--pid-file={d / 'munged.pid'}",
                 f"--seed-file={d / 'munged.seed'}", f"--log-file={self.directory / 'log' / 'munged.log'}"],
            )
            self._wait(lambda: self.munge_socket.exists(), timeout, "munged to open its socket")
            self._spawn("slurmctld", [find("slurmctld"), "-D", "-i", "-f", str(self.conf)])
            self._wait(lambda: self._run("scontrol", "ping").returncode == 0, timeout, "slurmctld to answer")
            self._spawn("slurmd", [find("slurmd"), "-D", "-f", str(self.conf), "-N", self.node_name])
            self._wait(lambda: self.node_state() in ("idle", "mixed", "allocated"), timeout, "the node to be idle")
        except BaseException:
            self.stop()
            raise
        return self

    def attach(self):
        """Use the cluster already running from ``directory`` (started by another process with
        ``keep`` left on); return self, or None when none runs there. ``stop()`` then ends its
        daemons by the ids in their pid files."""
        if not (self.conf.exists() and SYSTEM_CONF.is_symlink() and os.readlink(SYSTEM_CONF) == str(self.conf)):
            return None
        if self._run("scontrol", "ping").returncode != 0:
            return None
        self.node_name = re.search(r"^NodeName=(\S+)", self.conf.read_text(), re.M).group(1)
        self.partition = re.search(r"^PartitionName=(\S+)", self.conf.read_text(), re.M).group(1)
        self.attached = True
        self.installed_conf = True
        return self

    def _pid_files(self):
        return {
            "slurmd": self.directory / "slurmd.pid",
            "slurmctld": self.directory / "slurmctld.pid",
            "munged": self.directory / "munge" / "munged.pid",
        }

    def _run(self, program, *args):
        return subprocess.run([find(program), *args], capture_output=True, text=True, env=self.env())

    def _wait(self, ready, timeout, what):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for name, process in self.processes.items():
                if process.poll() is not None:
                    raise RuntimeError(f"{name} exited with status {process.returncode} while waiting for {what}:\n{self.logs()}")
            if ready():
                return
            time.sleep(0.5)
        raise RuntimeError(f"timed out after {timeout} s waiting for {what}:\n{self.logs()}")

    def node_state(self):
        done = self._run("sinfo", "--noheader", "--Node", "--format=%T", "--nodes", self.node_name)
        return done.stdout.strip().rstrip("*~#") if done.returncode == 0 else None

    def logs(self, tail=40):
        """The last lines of every daemon's log, for error messages."""
        parts = []
        for path in sorted((self.directory / "log").glob("*")):
            lines = path.read_text(errors="replace").splitlines()[-tail:]
            parts.append(f"--- {path.name}\n" + "\n".join(lines))
        return "\n".join(parts)

    # ------------------------------------------------------------ inspect
    def completed_jobs(self):
        """Every job that ended, from slurmctld's completion log: a list of dicts (JobId, JobName,
        JobState, Partition, NodeList, ...)."""
        if not self.jobcomp.exists():
            return []
        jobs = []
        for line in self.jobcomp.read_text().splitlines():
            # Fields are Key=Value separated by spaces; values such as WorkDir may not contain '='.
            jobs.append(dict(re.findall(r"(\w+)=(\S*)", line)))
        return jobs

    def wait_idle(self, timeout=120):
        """Wait until no job is pending or running."""
        self._wait(
            lambda: self._run("squeue", "--noheader", "--states=PENDING,RUNNING,COMPLETING").stdout.strip() == "",
            timeout,
            "the queue to empty",
        )

    # ------------------------------------------------------------ tear down
    def stop(self, timeout=30):
        """Cancel this cluster's jobs, then end the daemons this object started (slurmd,
        slurmctld, munged, in that order)."""
        if self.attached or (self.processes.get("slurmctld") is not None and self.processes["slurmctld"].poll() is None):
            self._run("scancel", "--full", "--user", str(os.geteuid()))
            try:
                self.wait_idle(timeout)
            except RuntimeError:
                pass
        if self.attached:
            for name, path in self._pid_files().items():
                if path.exists():
                    _end(int(path.read_text().split()[0]), timeout)
            self.attached = False
        for name in ("slurmd", "slurmctld", "munged"):
            process = self.processes.pop(name, None)
            if process is None or process.poll() is not None:
                continue
            process.terminate()
            try:
                process.wait(timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if self.installed_conf and SYSTEM_CONF.is_symlink() and os.readlink(SYSTEM_CONF) == str(self.conf):
            SYSTEM_CONF.unlink()
        self.installed_conf = False

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


def _end(pid, timeout):
    """Terminate the process ``pid`` and wait up to ``timeout`` s for it to go."""
    try:
        os.kill(pid, 15)
    except ProcessLookupError:
        return
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    os.kill(pid, 9)


# ------------------------------------------------------------ Snakemake's side
def profile_settings(profile):
    """The Slurm profile's config.yaml (``profile`` is its folder), as a dict."""
    import yaml

    return yaml.safe_load((Path(profile) / "config.yaml").read_text())


def default_resource(profile, name):
    return profile_settings(profile)["default-resources"][name]


def group_sizes(profile):
    """The profile's group-components, as {group: components per submission}."""
    entries = profile_settings(profile).get("group-components", [])
    return {group: int(count) for group, count in (entry.split("=") for entry in entries)}


def rule_groups(profile):
    """The profile's groups, as {rule: group}."""
    entries = profile_settings(profile).get("groups", [])
    return dict(entry.split("=") for entry in entries)


def submissions(output):
    """From Snakemake's output with the Slurm executor: its run ID (the name its jobs are
    submitted under) and {Slurm job ID: what was submitted}, where what is ``rule_NAME`` or,
    for a group job, ``group_GROUP_RULES`` (the folder of its Slurm log)."""
    run = re.search(r"SLURM run ID: (\S+)", output)
    found = re.findall(r"has been submitted with SLURM jobid (\d+) \(log: \S*/slurm_logs/([^/]+)/", output)
    return (run.group(1) if run else None), dict(found)
