"""SIGTERM stops a command that runs a process pool at once: the queued configurations are
cancelled and the workers terminated (before, the workers survived the signal and the parent
waited for every queued task), exit 143, no output written, no process left."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [int(x) for x in out.split()]


def test_sigterm_stops_a_study_on_a_process_pool(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "riskopt", "study", "--seeds", "5",
                             "--workers", "2", "--out", str(tmp_path / "s")],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    workers: list[int] = []
    for _ in range(300):                     # until the pool's workers are up (at most 30 s)
        workers = _children(proc.pid)
        if len(workers) >= 2:
            break
        time.sleep(0.1)
    assert len(workers) >= 2, "the pool's workers never started"
    time.sleep(2.0)                          # the workers are inside their first configuration
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)   # a hang bound, not a speed check: the whole study
    assert proc.returncode == 143, err[-2000:]   # takes over half an hour
    assert "Traceback" not in err
    for pid in workers:                      # every worker is gone (not left computing)
        assert not Path(f"/proc/{pid}").exists() or \
            Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    assert not (tmp_path / "s").exists() or not any((tmp_path / "s").iterdir())
