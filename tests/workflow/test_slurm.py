"""Cluster runs: the workflow through Snakemake's SLURM executor plugin on a real SLURM.

These tests need a running SLURM (`.ci/slurm-up` starts a single-node one; `.ci/run` calls it
and then `python -m pytest -q -m slurm`). They are deselected from the plain `python -m pytest -q`
(pyproject.toml: addopts ``-m 'not slurm'``). Each one first checks that the controller answers,
a node is idle and a job step really launches on it; if not, it FAILS with the reason: a SLURM
that is down is never a skip.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fea.cache import SimulationCache
from fea.core.record import read_record

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
pytestmark = pytest.mark.slurm

HOW_TO_START = "start a single-node SLURM with `.ci/slurm-up` (as root), stop it with `.ci/slurm-down`"


class SlurmDown(Exception):
    """SLURM cannot run jobs here; the message says why."""


def _run(cmd, env=None, timeout=60):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SlurmDown(f"`{' '.join(cmd)}` did not answer within {timeout} s") from None


def check_slurm(env=None) -> str:
    """Return the name of an idle node on which a job step just ran; raise :class:`SlurmDown` otherwise.

    Three checks, each of which catches a different daemon being down: ``scontrol ping``
    (slurmctld, and munge, which every RPC needs), ``sinfo`` (a node registered and idle) and
    ``srun true`` (slurmd really launches a step; the controller only notices a dead slurmd
    after SlurmdTimeout and until then still lists the node as idle).
    """
    missing = [c for c in ("scontrol", "sinfo", "squeue", "sbatch", "srun") if shutil.which(c) is None]
    if missing:
        raise SlurmDown(f"SLURM client commands not found: {', '.join(missing)}")
    ping = _run(["scontrol", "ping"], env=env)
    if ping.returncode != 0 or " is UP" not in ping.stdout:
        raise SlurmDown(f"slurmctld does not answer: `scontrol ping` exit {ping.returncode}: "
                        f"{(ping.stdout + ping.stderr).strip()}")
    info = _run(["sinfo", "-h", "-N", "-o", "%N %T"], env=env)
    nodes = dict(line.split() for line in info.stdout.splitlines() if len(line.split()) == 2)
    idle = [name for name, state in nodes.items() if state == "idle"]
    if info.returncode != 0 or not idle:
        raise SlurmDown(f"no idle node: `sinfo -N` exit {info.returncode}: "
                        f"{(info.stdout + info.stderr).strip() or 'no nodes'}")
    step = _run(["srun", "--immediate=30", "-N1", "-n1", "-t", "1", "--mem", "100", "hostname"], env=env, timeout=90)
    if step.returncode != 0:
        raise SlurmDown(f"a job step does not launch (is slurmd running?): `srun hostname` exit {step.returncode}: "
                        f"{(step.stdout + step.stderr).strip()}")
    return step.stdout.strip()


def require_slurm() -> str:
    """The idle node's name, or the test fails here with the reason (never a skip)."""
    try:
        return check_slurm()
    except SlurmDown as exc:
        reason = str(exc)
    pytest.fail(f"SLURM is not usable: {reason}; {HOW_TO_START}", pytrace=False)


def slurm_config() -> dict:
    out = _run(["scontrol", "show", "config"])
    pairs = (line.split(" = ", 1) for line in out.stdout.splitlines() if " = " in line)
    return {key.strip(): value.strip() for key, value in pairs}


def job_states(ids) -> dict:
    """SLURM state of each job id (finished jobs stay listed for MinJobAge, 600 s in .ci/slurm-up)."""
    out = _run(["squeue", "--states=all", "-h", "-o", "%i %T", "-j", ",".join(ids)])
    return dict(line.split() for line in out.stdout.splitlines())


def results_part(summary: dict) -> dict:
    """Everything in a summary that depends only on config and seed (not on cache hits or timing)."""
    return {"final": summary["final"], "iterations": {k: v["results"] for k, v in summary["iterations"].items()}}


def copy_workflow(workdir: Path) -> Path:
    workdir.mkdir()
    for name in ("Snakefile", "workflow", "config"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, workdir / name)
    return workdir


def test_the_check_fails_with_the_reason_when_the_controller_is_unreachable(tmp_path):
    """The guard of every test here: a controller nobody listens for is a failure that says so."""
    require_slurm()
    conf = Path(slurm_config()["SLURM_CONF"])
    text = re.sub(r"(?m)^SlurmctldPort=.*\n", "", conf.read_text())
    (tmp_path / "slurm.conf").write_text(text + "SlurmctldPort=1\n")  # a port no slurmctld listens on
    env = {**os.environ, "SLURM_CONF": str(tmp_path / "slurm.conf")}
    with pytest.raises(SlurmDown, match=r"slurmctld does not answer: `scontrol ping` exit \d+: .*DOWN"):
        check_slurm(env)


# The tiny config has 28 jobs; 17 are not local rules and go to SLURM as 15 sbatch jobs:
# 6 simulate, 3 simulate_check, 2 of the profile's group "model" (fit + optimise of one iteration),
# summary, plots, sweep_summary and report_front.
SBATCH_JOBS = 15
RULES_RUN = {"simulate": 6, "simulate_check": 3, "fit": 2, "optimise": 2, "summary": 1, "plots": 1,
             "sweep_summary": 1, "report_front": 1}


def test_tiny_config_through_slurm_matches_a_local_run(tmp_path):
    require_slurm()
    local_dir, slurm_dir = copy_workflow(tmp_path / "local"), copy_workflow(tmp_path / "slurm")
    # The local run goes alongside: the SLURM run mostly waits for its status queries.
    local = subprocess.Popen(SNAKEMAKE + ["--workflow-profile", "workflow/profiles/default",
                                          "--configfile", "config/test.yaml"],
                             cwd=local_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    start = time.monotonic()
    # The profile as a user runs it, plus two test-only settings: the first status query 2 s
    # after a submission instead of 40 s (the jobs take a few seconds; MinJobAge 600 s is well
    # above 3 x 2 s), and the SLURM logs of successful jobs kept for the checks below.
    try:
        cluster = subprocess.run(SNAKEMAKE + ["--workflow-profile", "workflow/profiles/slurm",
                                              "--configfile", "config/test.yaml",
                                              "--slurm-init-seconds-before-status-checks", "2",
                                              "--slurm-keep-successful-logs"],
                                 cwd=slurm_dir, capture_output=True, text=True, timeout=900)
        elapsed = time.monotonic() - start
        local_out, _ = local.communicate(timeout=600)
    finally:
        if local.poll() is None:
            local.kill()
            local.wait()
    out = cluster.stdout + cluster.stderr
    assert cluster.returncode == 0, out[-5000:]
    assert local.returncode == 0, local_out[-5000:]

    cluster_summary = json.loads((slurm_dir / "results/main/summary.json").read_text())
    local_summary = json.loads((local_dir / "results/main/summary.json").read_text())
    assert results_part(cluster_summary) == results_part(local_summary)

    # Every non-local job went through sbatch, and SLURM knows each id as a finished job of this run.
    run_id = re.search(r"SLURM run ID: (\S+)", out).group(1)
    submitted = re.findall(r"Job \S+ has been submitted with SLURM jobid (\d+) \(log: (\S+)\)", out)
    ids = [job_id for job_id, _ in submitted]
    assert len(ids) == len(set(ids)) == SBATCH_JOBS, out[-5000:]
    queue = _run(["squeue", "--states=all", "-h", "--name", run_id, "-o", "%i %T"])
    assert dict(line.split() for line in queue.stdout.splitlines()) == {i: "COMPLETED" for i in ids}, queue
    log = Path(slurm_config()["SlurmctldLogFile"]).read_text()
    for job_id in ids:
        assert f"_slurm_rpc_submit_batch_job: JobId={job_id} " in log, job_id
        # started by the main scheduler or by the backfill scheduler, whichever got there first
        assert re.search(rf"sched: Allocate JobId={job_id} NodeList=\S+"
                         rf"|sched/backfill: _start_job: Started JobId={job_id} in \S+ on \S+", log), job_id
        assert f"_job_complete: JobId={job_id} WEXITSTATUS 0" in log, job_id
    # Each job ran Snakemake's job step inside its allocation (one rule, or fit + optimise).
    ran = {}
    for job_id, slurm_log in submitted:
        text = Path(slurm_log).read_text()
        assert "--executor slurm-jobstep" in text, (job_id, text[-2000:])
        rules = set(re.findall(r"Finished jobid: \d+ \(Rule: (\w+)\)", text))
        assert rules, (job_id, text[-2000:])
        for rule in rules:
            ran[rule] = ran.get(rule, 0) + 1
    assert ran == RULES_RUN, ran
    print(f"SLURM run {run_id}: {elapsed:.0f} s, {len(ids)} sbatch jobs, SLURM job ids {' '.join(ids)}")


# A swimmer run slow enough (1-3 s, as in tests/fea/test_cache_lock.py) that the second job asks
# for the key while the first is still computing it.
SLOW_SETTINGS = "substeps: 16\n"
SLOW_CYCLES = 100
BARRIER = ('touch ready.$SLURM_JOB_ID; n=0; while [ "$(ls ready.* | wc -l)" -lt 2 ]; do'
           ' n=$((n+1)); [ $n -lt 1200 ] || { echo "the other job never started" >&2; exit 3; }; sleep 0.05; done; ')


def test_two_slurm_jobs_on_one_missing_key_compute_it_once(tmp_path):
    """Two jobs, running at the same time (a barrier), simulate one missing cache key."""
    require_slurm()
    schedule, settings, cache = tmp_path / "W.json", tmp_path / "S.yaml", tmp_path / "cache"
    subprocess.run([sys.executable, "-m", "analysis", "schedule", "--cycle", "30.5", "55", "5", "0.515625",
                    "--cycles", str(SLOW_CYCLES), "--out", str(schedule)], check=True, capture_output=True)
    settings.write_text(SLOW_SETTINGS)
    ids = []
    for i in range(2):
        command = BARRIER + (f"exec {sys.executable} -m fea simulate --plant swimmer --settings {settings}"
                             f" --schedule {schedule} --out R{i}.h5 --cache {cache} --provenance P{i}.json")
        sub = _run(["sbatch", "--parsable", "-J", "gelcrawl-cache-race", "--chdir", str(tmp_path),
                    "-o", f"job{i}.out", "-e", f"job{i}.err", "-N1", "-n1", "-c1", "--mem", "500", "-t", "5",
                    "--wrap", command])
        assert sub.returncode == 0, sub.stderr
        ids.append(sub.stdout.strip().split(";")[0])
    deadline = time.monotonic() + 240
    while (states := job_states(ids)) and any(s in ("PENDING", "RUNNING", "CONFIGURING", "COMPLETING")
                                              for s in states.values()):
        assert time.monotonic() < deadline, f"jobs {ids} still not finished after 240 s: {states}"
        time.sleep(1)
    errs = [(tmp_path / f"job{i}.err").read_text() for i in range(2)]
    assert states == {ids[0]: "COMPLETED", ids[1]: "COMPLETED"}, (states, errs)

    notes = [json.loads((tmp_path / f"P{i}.json").read_text()) for i in range(2)]
    assert sorted(n["cache_hit"] for n in notes) == [False, True], notes  # one computed, one loaded
    assert len({n["key"] for n in notes}) == 1
    logs = "".join(errs)
    assert logs.count("computing ") == 1, logs
    assert "being computed by another process" in logs, logs  # the race was real: one job waited
    assert SimulationCache(cache).verify() == {"valid": 1, "invalid": [], "stale": []}
    entry = read_record(SimulationCache(cache).path(notes[0]["key"]))
    for i in range(2):  # both outputs are the one complete entry
        record = read_record(tmp_path / f"R{i}.h5")
        assert record.key == entry.key and (record.pose == entry.pose).all()
    log = Path(slurm_config()["SlurmctldLogFile"]).read_text()
    for job_id in ids:
        assert f"_job_complete: JobId={job_id} WEXITSTATUS 0" in log, job_id
    print(f"cache race: SLURM jobs {' '.join(ids)}; one computed the key, the other waited and loaded it")
