"""The ray engine: the campaign's run attempts as Ray core tasks (`pip install fcuemu[cluster]`).

A local one-node Ray by default (tools.campaign.rayhead, started here in its own session, on the
loopback, stopped at the end), a cluster with RAY_ADDRESS or --address. One task per run attempt,
1 CPU each, at most `window` tasks in flight (2 x the CPUs: the queue stays short, so a cancel or a
crash loses little). A task is `execute.run_one` on the worker node: the same run process, the same
isolation, the same result bytes as the local engine, plus the Ray node it ran on (timing.node).
A task whose worker or whole node dies comes back as an error (Ray's own task retries are off, so
that no retry goes unrecorded) and is retried like any error (engines.py), on whichever node Ray
picks; `ray.cancel` interrupts a task, whose run_one then kills its run. Results travel back to
the driver, which writes them: no shared file system is needed.
"""

from __future__ import annotations

import collections
import json
import os
import signal
import sys
import time

from . import execute
from .engines import Engine, error_result


RAY_CLIENT_PORT = 10001  # Ray Client's default port (ray://HOST)
CONNECT_TIMEOUT_S = 60.0  # ray.init against an address that answers but is no Ray would wait for minutes


def check_address(text: str) -> str:
    """A Ray address as --address / RAY_ADDRESS take it: 'auto' (the cluster this node belongs to),
    HOST:PORT (the head's GCS, from a node of the cluster) or ray://HOST[:PORT] (Ray Client).
    Raises ValueError with what is wrong (one line)."""
    text = text.strip()
    if text == "auto":
        return text
    rest = text[len("ray://"):] if text.startswith("ray://") else text
    host, sep, port = rest.rpartition(":")
    if not sep and text.startswith("ray://"):
        host, port = rest, str(RAY_CLIENT_PORT)
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535 or any(c.isspace() or c in "/@" for c in host):
        raise ValueError(f"'auto', HOST:PORT (the head's port, e.g. head:6379) or ray://HOST[:PORT] "
                         f"(got {text!r})")
    return text


def probe_address(address: str, timeout_s: float = 5.0) -> None:
    """Raise ConnectionError (one line) unless something listens at `address` (HOST:PORT or ray://):
    Ray itself would retry an unreachable address for minutes."""
    import socket

    if address == "auto":
        return
    rest = address[len("ray://"):] if address.startswith("ray://") else address
    host, sep, port = rest.rpartition(":")
    if not sep:
        host, port = rest, str(RAY_CLIENT_PORT)
    host = host.strip("[]")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as e:
        why = f"no answer within {timeout_s:g} s" if isinstance(e, TimeoutError) else (e.strerror or str(e)).lower()
        raise ConnectionError(f"no Ray cluster at {address} ({why})") from None


def _ray_run(spec: dict):
    """The Ray task: one run attempt on whichever node Ray picked."""
    from fcuemu.tools.campaign.execute import run_one

    try:  # ray.cancel interrupts a task with SIGINT: make sure it raises KeyboardInterrupt here
        signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread
        pass
    result, steps = run_one(spec)
    try:
        import ray

        result.setdefault("timing", {})["node"] = ray.get_runtime_context().get_node_id()
    except Exception:  # noqa: BLE001 - where it ran is information only
        pass
    return result, steps


class RayEngine(Engine):
    name = "ray"

    def __init__(self, jobs: int | None, retries: int, address: str | None = None, window: int | None = None):
        address = address or os.environ.get("RAY_ADDRESS") or None
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report leaves the machine
        if not address:
            # A one-node Ray: every address on the loopback (read by ray when it is imported).
            os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        try:
            import ray
        except ImportError:
            raise SystemExit("fcuemu campaign: --engine ray needs Ray: pip install 'fcuemu[cluster]'") from None
        import logging

        super().__init__(jobs, retries)
        self.ray = ray
        self.head = None
        env = {k: v for k, v in os.environ.items() if k.startswith("FCUEMU_") and k != "FCUEMU_PARENT_PID"}
        runtime_env = {"env_vars": env} if env else {}
        t0 = time.monotonic()
        if address:
            try:
                probe_address(address)
            except ConnectionError as e:
                raise SystemExit(f"fcuemu campaign: --address: {e}") from None
            # A cluster runs the driver's code: ship the fcuemu package (the nodes need the dependencies).
            staged = _package_for_cluster()
            runtime_env["py_modules"] = [staged]
            self._connect(address, runtime_env, staged)
            # ray.init has uploaded it to the cluster: the staged copy is no longer needed
            import shutil

            shutil.rmtree(os.path.dirname(staged), ignore_errors=True)
        else:
            self.head = LocalRayHead(self.jobs)
            try:
                ray.init(address=self.head.address, logging_level=logging.WARNING, log_to_driver=False)
            except BaseException:
                self.head.stop()
                raise
        self.startup_s = time.monotonic() - t0
        cpus = int(ray.cluster_resources().get("CPU", self.jobs))
        self.jobs = int(jobs) if jobs and address else cpus
        self.window = int(window or 2 * self.jobs)
        # max_retries=0: a lost worker or node is an error the engine retries itself (and records)
        self.remote = ray.remote(num_cpus=1, max_retries=0)(_ray_run)
        self.address = address
        self._cancelled = False
        self._cancelled_ids: list = []

    def _connect(self, address: str, runtime_env: dict, staged: str) -> None:
        """ray.init on a cluster, bounded: one line and exit 2 if it fails or does not answer in time.

        Ray's own stderr during the attempt (its C++ core's connection retries) is held back: shown
        as it was when the connection is made, replaced by the one line when it is not."""
        import logging
        import shutil
        import tempfile
        import threading

        held = tempfile.TemporaryFile()
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(held.fileno(), 2)
        restored = threading.Lock()

        def restore() -> bool:
            if not restored.acquire(blocking=False):
                return False
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            return True

        def fail(why: str):
            shutil.rmtree(os.path.dirname(staged), ignore_errors=True)
            return f"fcuemu campaign: --address {address}: {why}"

        def give_up():
            if restore():
                sys.stderr.write(fail(f"no Ray cluster answered within {CONNECT_TIMEOUT_S:g} s") + "\n")
                sys.stderr.flush()
                os._exit(2)

        watchdog = threading.Timer(CONNECT_TIMEOUT_S, give_up)
        watchdog.daemon = True
        watchdog.start()
        connected = False
        try:
            self.ray.init(address=address, runtime_env=runtime_env, logging_level=logging.WARNING,
                          log_to_driver=False)
            connected = True
        except Exception as e:  # noqa: BLE001 - ConnectionError, RuntimeError, ...: Ray's own words, one line
            first = (str(e).strip().splitlines() or [type(e).__name__])[0]
            raise SystemExit(fail(first)) from None
        finally:  # also on Ctrl-C: stderr back before anything is said
            watchdog.cancel()
            if restore() and connected:
                held.seek(0)
                sys.stderr.write(held.read().decode(errors="replace"))
                sys.stderr.flush()
            held.close()

    def run(self, specs, on_result, progress=None) -> None:
        ray = self.ray
        pending = collections.deque((s, 1) for s in specs)
        inflight: dict = {}  # ref -> (spec, attempt)
        try:
            while pending or inflight:
                while pending and len(inflight) < self.window:
                    spec, attempt = pending.popleft()
                    inflight[self.remote.remote(spec)] = (spec, attempt)
                if progress is not None:
                    progress.running = min(len(inflight), self.jobs)
                    progress.draw()
                # short: a Ctrl-C is only seen when ray.wait returns
                done, _ = ray.wait(list(inflight), num_returns=1, timeout=0.1)
                for ref in done:
                    spec, attempt = inflight.pop(ref)
                    try:
                        result, steps = ray.get(ref)
                    except ray.exceptions.RayError as e:
                        result, steps = error_result(spec, f"ray: {type(e).__name__}: {str(e).splitlines()[0]}"), None
                    self._finish(spec, attempt, result, steps, pending, on_result, progress)
        except BaseException:
            self._cancel(inflight)
            raise

    def _cancel(self, inflight: dict) -> None:
        """Stop the runs in flight. A local Ray is simply stopped (close() kills its session, run servers
        and runs with it, then removes those runs' scratch). On a cluster: ray.cancel, which
        interrupts each task (run_one then stops its run), and force after the grace period."""
        ray = self.ray
        self._cancelled = True
        self._cancelled_ids = [spec["run_id"] for spec, _ in inflight.values()]
        refs = list(inflight)
        if self.head is not None:
            return

        def cancel(force: bool) -> None:
            for ref in refs:
                try:
                    ray.cancel(ref, force=force)
                except Exception:  # noqa: BLE001
                    pass

        cancel(False)
        try:
            ray.wait(refs, num_returns=len(refs), timeout=execute.KILL_GRACE_S + 0.3)
        except Exception:  # noqa: BLE001
            pass
        cancel(True)

    def close(self) -> None:
        if self.head is not None and self._cancelled:
            # Cancelled with our own local Ray: give the driver's shutdown a moment, then stop the
            # head's session (every worker and run with it) whether or not it has finished; on a
            # loaded machine ray.shutdown alone can take seconds, and Ctrl-C must be quick.
            import threading

            t = threading.Thread(target=self._shutdown, daemon=True, name="fcuemu-ray-shutdown")
            t.start()
            t.join(0.3)
            self.head.stop()
            # The session went down with SIGKILL, run servers included: their runs' scratch is ours
            # to remove now (every owner is dead; a few may take a moment to stop being zombies).
            deadline = time.monotonic() + 1.0
            while True:
                execute.sweep_stale_scratch()
                if not execute.scratch_of(self._cancelled_ids) or time.monotonic() > deadline:
                    break
                time.sleep(0.02)
            return
        self._shutdown()
        if self.head is not None:
            self.head.stop()

    def _shutdown(self) -> None:
        try:
            self.ray.shutdown()
        except Exception as e:  # noqa: BLE001
            print(f"fcuemu campaign: ray shutdown: {e}", file=sys.stderr)


def _package_for_cluster() -> str:
    """A folder named fcuemu holding this installation's fcu, sim, tools and iolib, for Ray's py_modules
    (the folders keep their repository names in a checkout, their installed names in a wheel)."""
    import shutil
    import tempfile

    import fcuemu.fcu
    import fcuemu.iolib
    import fcuemu.sim
    import fcuemu.tools

    staged = os.path.join(tempfile.mkdtemp(prefix="fcuemu-ray-"), "fcuemu")
    for name, pkg in (("fcu", fcuemu.fcu), ("sim", fcuemu.sim), ("tools", fcuemu.tools), ("iolib", fcuemu.iolib)):
        shutil.copytree(os.path.dirname(pkg.__file__), os.path.join(staged, name),
                        ignore=shutil.ignore_patterns("__pycache__"))
    return staged


class LocalRayHead:
    """A one-node Ray for this campaign: tools.campaign.rayhead in its own session (see there).

    A terminal's Ctrl-C reaches the driver only; stopping the session stops all of Ray; the head
    dies with the driver whatever kills it. Ports are the kernel's choice."""

    def __init__(self, cpus: int, timeout_s: float = 120.0):
        import shutil
        import subprocess
        import tempfile

        from ..launcher import child_env

        self._shutil = shutil
        # Short, whatever TMPDIR says: Ray's Unix socket paths (<= 107 bytes) live under it.
        self.temp_dir = tempfile.mkdtemp(prefix="fcuemu-ray-", dir="/tmp" if os.path.isdir("/tmp") else None)
        self.log = open(os.path.join(self.temp_dir, "head.log"), "w+b")
        self.proc = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.campaign.rayhead", str(cpus), self.temp_dir],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log,
                                     env=child_env(), start_new_session=True)
        import queue
        import threading

        lines: "queue.Queue" = queue.Queue()

        def read():
            for line in self.proc.stdout:
                lines.put(line)
            lines.put(None)

        threading.Thread(target=read, daemon=True, name="fcuemu-rayhead-reader").start()
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                line = None
            if line and line.startswith(b"@fcuemu "):
                self.address = json.loads(line[8:])["address"]
                return
            if line is None:
                self.log.seek(0)
                tail = self.log.read().decode(errors="replace")[-2000:]
                self.stop()
                raise SystemExit(f"fcuemu campaign: the local Ray did not start:\n{tail}")

    def stop(self) -> None:
        try:  # EOF: the head kills its session (Ray and all); SIGKILL it ourselves too, in case
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=1.0)
        except Exception:  # noqa: BLE001 - subprocess.TimeoutExpired
            pass
        execute.kill_session(self.proc.pid)  # the head leads its session: anything of Ray's still there
        self.proc.wait()
        self.log.close()
        self._shutil.rmtree(self.temp_dir, ignore_errors=True)
