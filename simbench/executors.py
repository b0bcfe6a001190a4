"""Executors: run many jobs and yield each result record as soon as its episode finishes.

- ``serial``: one episode after another in this process. A plan timeout is enforced with SIGALRM
  only (Python code); a crash or a hang in C code takes the run with it.
- ``process`` (default): a small supervised pool of worker processes (below).
- ``ray``: Ray tasks on a local Ray instance (``num_cpus=workers``) or on a cluster (``address``).

The supervised pool
-------------------
``concurrent.futures.ProcessPoolExecutor`` breaks entirely when one worker dies (BrokenProcessPool), and
cannot stop a task stuck in C code, so the parent supervises its own workers:

- Each worker is a forkserver process (fast start from a server that imported the harness but never held
  a simulation; libsumo allows one per process) with a private duplex pipe to the parent. It takes one
  job at a time, runs the pool's task on it (:func:`simbench.runner.run_episode` for ``simbench run``,
  one episode's shard for ``simbench collect``) and sends the record back.
- Before every ``act()`` the worker writes the plan's absolute deadline into a shared double (0 when act()
  returns). Inside the worker SIGALRM fails the episode at the deadline ("timeout: ..."); the worker lives
  on. If act() is stuck where no signal reaches it, the parent kills the worker ``HARD_KILL_GRACE_S`` after
  the deadline, records the timeout failure and starts a fresh worker.
- The parent waits on the pipes and the process sentinels together, so a worker that dies (SIGKILL,
  segfault, os._exit) is noticed at once: its job is retried once on a fresh worker, then recorded as
  failed with reason ``worker_crashed`` (the pool's ``failure`` makes that record). No lock or queue is
  shared between workers, so a worker killed at any instant cannot corrupt or block the others.
- On exit (all done, Ctrl-C, or the consumer closing the generator) idle workers are told to stop and busy
  ones are terminated; workers ignore SIGINT so a Ctrl-C reaches only the parent.
"""

from __future__ import annotations

import functools
import os
import signal
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any

from simbench.errors import UserError
from simbench.runner import DEFAULT_PLAN_TIMEOUT, Job, failure_record, run_episode, timeout_reason

EXECUTORS = ("serial", "process", "ray")
MAX_ATTEMPTS = 2  # a job whose worker dies is retried once, then recorded as 'worker_crashed'
HARD_KILL_GRACE_S = 2.0  # after a plan deadline, how long the in-worker timeout has before the kill
PRELOAD = ["simbench.runner", "simbench.backends.highway", "agents.pdm_closed"]


def iter_results(
    jobs: Iterable[Job],
    workers: int = 1,
    executor: str = "process",
    save_traces: str | None = None,
    plan_timeout: float | None = DEFAULT_PLAN_TIMEOUT,
    address: str | None = None,
) -> Iterator[dict[str, Any]]:
    """Run jobs, yielding each result record as soon as its episode finishes (completion order)."""
    jobs = list(jobs)
    if executor == "serial":
        for job in jobs:
            yield run_episode(job, save_traces, plan_timeout)
    elif executor == "process":
        task = functools.partial(run_episode, save_traces=save_traces, plan_timeout=plan_timeout)
        yield from SupervisedPool(workers, task, plan_timeout).run(jobs)
    elif executor == "ray":
        yield from _iter_ray(jobs, workers, save_traces, plan_timeout, address)
    else:
        raise ValueError(f"unknown executor {executor!r}; choose from {', '.join(EXECUTORS)}")


# -- the supervised process pool ---------------------------------------------------------------------


# A pool's task: task(job, on_deadline=publish) -> record, run in a worker; publish(t) announces the absolute
# deadline of the plan in progress (0 when none) for the parent to enforce.
Task = Callable[..., dict[str, Any]]


def _worker_main(conn: Connection, deadline: Any, task: Task) -> None:
    """A worker: receive (index, job), run the task on it, send (index, record); None or a closed pipe ends it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and shuts the workers down

    def publish(value: float) -> None:
        deadline.value = value

    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        index, job = message
        record = task(job, on_deadline=publish)
        try:
            conn.send((index, record))
        except OSError:  # the parent is gone (killed): nobody wants the record, so exit quietly
            return


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection  # the parent's end of the pipe
    deadline: Any  # shared double: absolute deadline of the act() in progress, 0 when none
    job: int | None = None  # index of the job it is playing


class SupervisedPool:
    """Worker processes that the parent replaces when they die or overrun a plan deadline.

    task (picklable) runs each job in a worker; failure(job, reason) is the record of a job whose worker died
    in every attempt or was killed at a plan deadline (plan_timeout, None: no deadline)."""

    def __init__(
        self,
        workers: int,
        task: Task,
        plan_timeout: float | None = None,
        failure: Callable[[Any, str], dict[str, Any]] = failure_record,
    ) -> None:
        self.size = max(1, workers)
        self.task, self.failure = task, failure
        self.plan_timeout = plan_timeout if plan_timeout and plan_timeout > 0 else None
        self.context = get_context("forkserver")
        self.context.set_forkserver_preload(PRELOAD)
        self.workers: list[_Worker] = []

    def _start_worker(self) -> _Worker:
        parent_end, child_end = self.context.Pipe(duplex=True)
        deadline = self.context.RawValue("d", 0.0)
        process = self.context.Process(
            target=_worker_main,
            args=(child_end, deadline, self.task),
            daemon=True,
            name=f"simbench-worker-{len(self.workers)}",
        )
        process.start()
        child_end.close()
        worker = _Worker(process, parent_end, deadline)
        self.workers.append(worker)
        return worker

    def _retire(self, worker: _Worker, kill: bool = False) -> None:
        if kill and worker.process.is_alive():
            worker.process.kill()
        worker.process.join(timeout=5)
        worker.conn.close()
        self.workers.remove(worker)

    def _overran(self, worker: _Worker, now: float) -> bool:
        deadline = worker.deadline.value
        return self.plan_timeout is not None and deadline > 0 and now > deadline + HARD_KILL_GRACE_S

    def _wait_timeout(self, busy: list[_Worker]) -> float:
        deadlines = [w.deadline.value + HARD_KILL_GRACE_S for w in busy if w.deadline.value > 0]
        if not deadlines or self.plan_timeout is None:
            return 0.5
        return min(0.5, max(0.01, min(deadlines) - time.time()))

    def run(self, jobs: list[Any]) -> Iterator[dict[str, Any]]:
        """Run every job, yielding each record as soon as its job ends (completion order)."""
        pending = deque(range(len(jobs)))
        attempts = [0] * len(jobs)
        try:
            while pending or any(w.job is not None for w in self.workers):
                for worker in [w for w in self.workers if w.job is None]:  # idle workers take jobs first
                    if pending:
                        self._assign(worker, pending.popleft(), jobs, attempts)
                while pending and len(self.workers) < self.size:
                    self._assign(self._start_worker(), pending.popleft(), jobs, attempts)
                busy = [w for w in self.workers if w.job is not None]
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], self._wait_timeout(busy)))
                now = time.time()
                for worker in busy:
                    index = worker.job
                    assert index is not None
                    if worker.conn in ready or worker.process.sentinel in ready:
                        try:
                            _, record = worker.conn.recv()
                        except (EOFError, OSError):  # died mid-episode: nothing (or half a message) arrived
                            self._retire(worker, kill=True)
                            if attempts[index] < MAX_ATTEMPTS:
                                pending.appendleft(index)  # retried first, on a fresh worker
                            else:
                                yield self.failure(jobs[index], _crash_reason(worker, attempts[index]))
                            continue
                        worker.job = None
                        yield record
                    elif self._overran(worker, now):  # act() stuck where SIGALRM cannot reach it
                        self._retire(worker, kill=True)
                        yield self.failure(jobs[index], timeout_reason(self.plan_timeout or 0.0, killed=True))
        finally:
            self.shutdown()

    def _assign(self, worker: _Worker, index: int, jobs: list[Any], attempts: list[int]) -> None:
        attempts[index] += 1
        worker.job = index
        worker.deadline.value = 0.0
        try:
            worker.conn.send((index, jobs[index]))
        except (BrokenPipeError, OSError):  # died while idle; the wait loop sees its sentinel and retries
            pass

    def shutdown(self) -> None:
        for worker in self.workers:
            if worker.job is None:
                try:
                    worker.conn.send(None)
                except OSError:
                    pass
            else:
                worker.process.terminate()
        for worker in list(self.workers):
            worker.process.join(timeout=5)
            self._retire(worker, kill=True)


def _crash_reason(worker: _Worker, attempts: int) -> str:
    code = worker.process.exitcode
    how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
    return f"worker_crashed: the worker process died ({how}) in {attempts} attempts"


# -- Ray ---------------------------------------------------------------------------------------------


def _absolute(scenario: str) -> str:
    """Scenario files by absolute path: Ray workers may run in another directory."""
    path = Path(scenario)
    return str(path.resolve()) if path.suffix in (".yaml", ".yml") and path.exists() else scenario


def _ray_episode(job: Job, save_traces: str | None, plan_timeout: float | None) -> dict[str, Any]:
    return run_episode(job, save_traces, plan_timeout)


def _iter_ray(
    jobs: list[Job], workers: int, save_traces: str | None, plan_timeout: float | None, address: str | None
) -> Iterator[dict[str, Any]]:
    """Each job is a Ray task (1 CPU, retried once if its worker dies). Only the in-worker (SIGALRM) plan
    timeout applies here: Ray cannot tell when a queued task started, so there is no hard kill."""
    try:
        import ray
        from ray.exceptions import RayError
    except ImportError:
        raise UserError("--executor ray needs Ray: pip install 'simbench[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        env = {"PYTHONPATH": os.pathsep.join(filter(None, [os.getcwd(), os.environ.get("PYTHONPATH")]))}
        if "SIMBENCH_CACHE" in os.environ:
            env["SIMBENCH_CACHE"] = os.environ["SIMBENCH_CACHE"]
        options: dict[str, Any] = {"runtime_env": {"env_vars": env}, "log_to_driver": False}
        if address:
            ray.init(address=address, **options)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, **options)
    task = ray.remote(num_cpus=1, max_retries=MAX_ATTEMPTS - 1)(_ray_episode)
    if save_traces:
        save_traces = str(Path(save_traces).resolve())
    refs = {task.remote(replace(j, scenario=_absolute(j.scenario)), save_traces, plan_timeout): j for j in jobs}
    try:
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for ref in done:
                job = refs.pop(ref)
                try:
                    yield ray.get(ref)
                except RayError as error:  # the worker died in every attempt
                    reason = f"worker_crashed: {type(error).__name__} in {MAX_ATTEMPTS} attempts"
                    yield failure_record(job, reason)
    finally:
        for ref in refs:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()
