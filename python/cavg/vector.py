"""cavg.VectorEnv: ``num_envs`` copies of the array-form env, one worker process each (libsumo
runs one simulation per process), stepped all at once through shared memory.

    venv = cavg.VectorEnv("experiments/ring-v2.yaml", 4, sets=["env.horizon=500"])
    obs, nbr_idx, nbr_w, alive = venv.reset(seed=10)      # env i gets seed 10 + i
    obs, nbr_idx, nbr_w, alive, reward, done = venv.step(actions)   # actions (num_envs, max_agents)

- Buffers: the arrays returned are views of one shared-memory block, overwritten by the next
  reset()/step() (copy them to keep a frame): obs (num_envs, max_agents, obs_dim), nbr_idx and
  nbr_w (num_envs, max_agents, K), alive (num_envs, max_agents), reward (num_envs,) float32,
  done (num_envs,) bool.
- Auto-reset: an env whose episode ends in a step is reset within that step: ``done[i]`` is True,
  the arrays hold the new episode's first output, ``final_obs[i]`` / ``final_alive[i]`` the last
  output of the episode that ended and ``collided[i]`` whether it ended in a collision (else the
  horizon truncated it). Episode k (0, 1, ...) of env i after reset(seed=b) has seed
  b + i + k * num_envs.
- Errors: a worker's exception (e.g. cavg.SumoError) or its death (a crash, SIGKILL) raises
  ``WorkerError`` naming the env index, at once (the parent waits on the workers' process
  sentinels whenever it sleeps, never on a dead pipe); the VectorEnv is then closed.
- Hot path: shared-memory command and done words, polled for up to ``spin_us`` before sleeping
  on the pipes (docs/python.md, "VectorEnv").
- Workers start with the "spawn" method: a script that makes a VectorEnv needs the usual
  ``if __name__ == "__main__":`` guard.
"""

import multiprocessing as mp
import os
import struct
import time
from multiprocessing import connection, shared_memory

import numpy as np

from ._vector_worker import (_ASLEEP, _CMD, _DONE, _LOAD_EVERY_S, _NAP_MAX_S, _NAP_S, _OP,
                             _OP_CLOSE, _OP_INFO, _OP_RESET, _OP_STEP, _STATUS, _layout,
                             _running_tasks, _spin, _views, _worker)
from .spaces import check_seed


class WorkerError(RuntimeError):
    """A VectorEnv worker failed; ``index`` is the env's index."""

    def __init__(self, index, message):
        super().__init__(f"VectorEnv: env {index}: {message}")
        self.index = index


class VectorEnv:
    """``VectorEnv(config, num_envs, sets=(), work_dir="", timeout=600, spin_us=200)``; see the
    module's docstring. ``work_dir``: where each env compiles its network (``<work_dir>/env<i>``;
    default a temporary directory each). ``timeout``: seconds a step or reset may take before
    WorkerError. ``spin_us``: the parent and the workers poll for a reply or the next command for
    up to this long (yielding the CPU between polls) before they block: it saves the wake-up of a
    sleeping process where the cores are free for it, and costs CPU where they are not (0: always
    block)."""

    def __init__(self, config, num_envs, sets=(), work_dir="", timeout=600.0, spin_us=200.0):
        if (isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"VectorEnv: num_envs: expected an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.timeout = float(timeout)
        self.spin_s = max(float(spin_us), 0.0) * 1e-6
        self._closed = False
        self._shm = None
        self._procs, self._conns = [], []
        self._inbox = [[] for _ in range(self.num_envs)]
        ctx = mp.get_context("spawn")
        try:
            for i in range(self.num_envs):
                parent, child = ctx.Pipe()
                wd = f"{work_dir}/env{i}" if work_dir else ""
                p = ctx.Process(target=_worker, args=(i, self.num_envs, str(config), list(sets),
                                                      wd, child, self.spin_s),
                                daemon=True, name=f"cavg-env{i}")
                p.start()
                child.close()
                self._procs.append(p)
                self._conns.append(parent)
            self._start()
        except BaseException:
            self.close()
            raise

    def _start(self):
        import pickle
        dims = [struct.unpack("<4i", m[1:]) for m in self._handshake()]
        if len(set(dims)) != 1:
            raise ValueError(f"VectorEnv: the envs differ in their dims: {dims}")
        self.max_agents, self.obs_dim, self.neighbor_slots, self.horizon = dims[0]
        layout, size = _layout(self.num_envs, self.max_agents, self.obs_dim, self.neighbor_slots)
        self._shm = shared_memory.SharedMemory(create=True, size=max(size, 1))
        self._b = _views(self._shm.buf, layout)
        self._ctrl = self._b["ctrl"]
        self._seq = 0
        self._load_t = -1.0
        self._may_spin()
        msg = pickle.dumps((self._shm.name, layout))
        for c in self._conns:
            c.send_bytes(msg)

    def _handshake(self):
        """Each worker's first message, its dims; WorkerError naming the first env that failed
        (its message) or died."""
        replies = [None] * self.num_envs
        waiting = {c: i for i, c in enumerate(self._conns)}
        while waiting:
            sentinels = {self._procs[i].sentinel: i for i in waiting.values()}
            ready = connection.wait(list(waiting) + list(sentinels), self.timeout)
            if not ready:
                self._fail(min(waiting.values()), f"no reply within {self.timeout:g} s")
            for r in ready:
                if r in waiting:
                    i = waiting.pop(r)
                    msg = self._recv(i)
                    if msg[:1] != b"D":
                        self._fail(i, f"unexpected reply {msg[:1]!r}")
                    replies[i] = msg
                elif sentinels[r] in waiting.values() and not self._conns[sentinels[r]].poll():
                    self._fail(sentinels[r], self._death(sentinels[r]))
        return replies

    def _recv(self, i):
        """Worker i's next message other than a wake-up; WorkerError with its message if it
        reports an error, or if its pipe is closed."""
        if self._inbox[i]:
            return self._inbox[i].pop(0)
        while True:
            msg = self._take(i)
            if msg is not None:
                return msg

    def _take(self, i):
        """Worker i's next message, None for a wake-up; WorkerError with its message if it
        reports an error, or if its pipe is closed."""
        try:
            msg = self._conns[i].recv_bytes()
        except (EOFError, OSError):
            self._fail(i, self._death(i))
        if msg[:1] == b"E":
            self._fail(i, msg[1:].decode(errors="replace"))
        return None if msg == b"d" else msg

    def _command(self, op):
        """Posts command `op` to every worker and waits until each has done it."""
        self._check_open()
        n, ctrl = self.num_envs, self._ctrl
        self._seq += 1
        seq = self._seq
        ctrl[:n, _OP] = op  # before the command number: a worker reads them in that order
        ctrl[:n, _CMD] = seq
        if ctrl[:n, _ASLEEP].any():
            for i in np.flatnonzero(ctrl[:n, _ASLEEP]):
                try:
                    self._conns[i].send_bytes(b"w")
                except OSError:
                    self._fail(int(i), self._death(int(i)))
        done = ctrl[:n, _DONE]
        pending = []

        def all_done():
            if pending:
                pending[:] = [i for i in pending if done[i] != seq]
                return not pending
            if (done == seq).all():
                return True
            pending[:] = [i for i in range(n) if done[i] != seq]
            return False
        if not _spin(all_done, self.spin_s if self._may_spin() else 0.0):
            self._sleep_until(all_done, pending)
        if ctrl[:n, _STATUS].any():
            i = int(np.flatnonzero(ctrl[:n, _STATUS])[0])
            self._recv(i)  # raises with its message
            self._fail(i, "failed with no message")

    def _may_spin(self):
        """Whether polling pays: the workers and every other runnable task fit the cores (the
        parent's own polls yield to its workers). On an oversubscribed machine a poll that yields
        hands the core to another task for a whole time slice, so everyone sleeps at once.
        Re-read every _LOAD_EVERY_S; the verdict is shared with the workers through the block."""
        if self.spin_s <= 0.0:
            return False
        now = time.perf_counter()
        if now - self._load_t > _LOAD_EVERY_S:
            self._load_t = now
            running = _running_tasks()
            if running is None:
                ok = True
            else:
                others = max(0, running - 1 - self._spinning_workers())
                ok = others + self.num_envs <= (os.cpu_count() or 1)
            self._ctrl[self.num_envs, 1] = int(ok)
        return bool(self._ctrl[self.num_envs, 1])

    def _spinning_workers(self):
        """Workers that may be runnable now only because they poll (awake, not stepping)."""
        return int(self.num_envs - self._ctrl[:self.num_envs, _ASLEEP].sum())

    def _sleep_until(self, all_done, pending):
        """Sleeps on the pending workers' pipes and process sentinels until all_done(); a dead
        worker or the timeout is a WorkerError naming the env."""
        flag = self._ctrl[self.num_envs]
        deadline = time.monotonic() + self.timeout
        nap = _NAP_S
        try:
            while True:
                flag[0] = 1
                if all_done():
                    return
                conns = {self._conns[i]: i for i in pending}
                sentinels = {self._procs[i].sentinel: i for i in pending}
                for r in connection.wait(list(conns) + list(sentinels), nap):
                    if r in conns:
                        i = conns[r]
                        while r.poll(0):
                            self._recv_wake(i)
                    elif not all_done() and sentinels[r] in pending:
                        self._fail(sentinels[r], self._death(sentinels[r]))
                if all_done():
                    return
                nap = min(2.0 * nap, _NAP_MAX_S)
                if time.monotonic() > deadline:
                    self._fail(min(pending), f"no reply within {self.timeout:g} s")
        finally:
            if not self._closed:
                flag[0] = 0

    def _recv_wake(self, i):
        """Takes one message of worker i's while it works: a wake-up (dropped), a reply (kept
        for _recv) or an error (raised)."""
        msg = self._take(i)
        if msg is not None:
            self._inbox[i].append(msg)  # a reply that came before its done word was seen

    def _death(self, i):
        p = self._procs[i]
        p.join(1.0)
        code = p.exitcode
        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
        return f"worker process (pid {p.pid}) died ({how})"

    def _fail(self, i, message):
        self.close()
        raise WorkerError(i, message)

    def _check_open(self):
        if self._closed:
            raise RuntimeError("VectorEnv: closed (after close() or a worker's failure)")

    def _outputs(self):
        b = self._b
        return b["obs"], b["nbr_idx"], b["nbr_w"], b["alive"]

    def reset(self, seed=None):
        """Resets every env, env i with seed + i (seed None: a random base); returns
        (obs, nbr_idx, nbr_w, alive)."""
        seed = check_seed(seed, "VectorEnv.reset: seed")
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**62))
        if seed + self.num_envs > 2**64:
            raise ValueError(f"VectorEnv.reset: seed {seed} + {self.num_envs} exceeds 2^64")
        self._check_open()
        self._b["seed"][...] = np.arange(self.num_envs, dtype=np.uint64) + np.uint64(seed)
        self._command(_OP_RESET)
        return self._outputs()

    def step(self, actions):
        """Applies actions (num_envs, max_agents) float (m/s^2) and steps every env; returns
        (obs, nbr_idx, nbr_w, alive, reward, done) (auto-reset: see the module's docstring)."""
        self._check_open()
        a = np.asarray(actions)
        shape = (self.num_envs, self.max_agents)
        if a.shape != shape:
            raise ValueError(f"VectorEnv.step: actions: expected shape {shape}, got {a.shape}")
        if a.dtype.kind not in "fiu":
            raise ValueError(f"VectorEnv.step: actions: expected a float array, got {a.dtype}")
        if not np.all(np.isfinite(a)):
            i, s = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"VectorEnv.step: actions[{i}, {s}] (env {i}, slot {s}) is not finite")
        self._b["actions"][...] = a
        self._command(_OP_STEP)
        b = self._b
        return b["obs"], b["nbr_idx"], b["nbr_w"], b["alive"], b["reward"], b["done"]

    def infos(self):
        """Each env's per-step information (Env.info()), a list of dicts."""
        import pickle
        self._command(_OP_INFO)
        return [pickle.loads(self._recv(i)[1:]) for i in range(self.num_envs)]

    @property
    def final_obs(self):
        return self._b["final_obs"]

    @property
    def final_alive(self):
        return self._b["final_alive"]

    @property
    def collided(self):
        return self._b["collided"]

    @property
    def pids(self):
        return [p.pid for p in self._procs]

    def close(self):
        """Stops the workers and frees the shared memory (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._shm is not None:
            self._seq += 1
            self._ctrl[:self.num_envs, _OP] = _OP_CLOSE
            self._ctrl[:self.num_envs, _CMD] = self._seq
        for c in self._conns:
            try:
                c.send_bytes(b"w")
            except OSError:
                pass
        for p in self._procs:
            p.join(2.0)
            if p.is_alive():
                p.kill()
                p.join(2.0)
        for c in self._conns:
            c.close()
        self._b = self._ctrl = None
        if self._shm is not None:
            try:
                self._shm.close()
            except BufferError:
                # The caller still holds arrays of the block: the mapping lives on with them
                # (their base holds it) and is unmapped with the last one; the name goes now.
                self._shm._mmap = None
            self._shm.unlink()
            self._shm = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
