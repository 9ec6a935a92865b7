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
  on a futex of the word; the workers step and reset their envs in C++ straight into the block
  (docs/python.md, "VectorEnv").
- Workers start with the "spawn" method: a script that makes a VectorEnv needs the usual
  ``if __name__ == "__main__":`` guard.
"""

import multiprocessing as mp
import os
import struct
import time
from multiprocessing import connection, shared_memory

import numpy as np

from ._core import _VectorBlock
from ._vector_worker import (_ASLEEP, _DONE, _LOAD_EVERY_S, _MAY_SPIN, _OP_CLOSE, _OP_INFO,
                             _OP_RESET, _OP_STEP, _layout, _running_tasks, _views,
                             _worker)
from .spaces import check_seed


# The polling verdict counts the other runnable tasks over this many reads of the load.
_LOAD_READS = 3

# The parent waits in slices this long, watching its workers' processes between them: a killed
# worker is found within about one slice.
_SLICE_S = 0.05


class WorkerError(RuntimeError):
    """A VectorEnv worker failed; ``index`` is the env's index."""

    def __init__(self, index, message):
        super().__init__(f"VectorEnv: env {index}: {message}")
        self.index = index


class VectorEnv:
    """``VectorEnv(config, num_envs, sets=(), work_dir="", timeout=600, spin_us=200, pin=None,
    host=False)``; see the module's docstring. ``work_dir``: where each env compiles its network
    (``<work_dir>/env<i>``; default a temporary directory each). ``timeout``: seconds a step or reset may take before
    WorkerError. ``spin_us``: the parent and the workers poll for a reply or the next command for
    up to this long (yielding the CPU between polls) before they block: it saves the wake-up of a
    sleeping process where the cores are free for it, and costs CPU where they are not (0: always
    block). ``pin``: worker i runs only on the i-th CPU this process may use (None: where the
    workers fit those CPUs one each, and not in host mode); an unpinned worker may be moved onto
    its sibling's CPU after a wait, and then both step on one core; a pinned host-mode worker
    cannot move off the CPU the scheduler put the caller on. ``host``: env 0 runs in this process (its
    libsumo session, so no other cavg.Env here while the VectorEnv lives), stepped by the parent
    while the workers step the others: one process fewer to share the cores with."""

    def __init__(self, config, num_envs, sets=(), work_dir="", timeout=600.0, spin_us=200.0,
                 pin=None, host=False):
        if (isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"VectorEnv: num_envs: expected an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.timeout = float(timeout)
        self.spin_s = max(float(spin_us), 0.0) * 1e-6
        cpus = sorted(os.sched_getaffinity(0))
        if pin is None:  # host mode: the caller is not pinned, so its worker is not either
            pin = not host and self.num_envs <= len(cpus)
        self.pinned = bool(pin)
        self._closed = False
        self._shm = None
        self._blk = None
        self.host = bool(host)
        self._host_env = None
        self._procs, self._conns = [], []
        ctx = mp.get_context("spawn")
        try:
            if self.host:
                from ._core import Env
                self._host_env = Env(str(config), list(sets), f"{work_dir}/env0" if work_dir else "")
                self._procs.append(None)
                self._conns.append(None)
            for i in range(len(self._procs), self.num_envs):
                parent, child = ctx.Pipe()
                wd = f"{work_dir}/env{i}" if work_dir else ""
                p = ctx.Process(target=_worker, args=(i, self.num_envs, str(config), list(sets),
                                                      wd, child, self.spin_s,
                                                      cpus[i % len(cpus)] if pin else -1),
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
        dims = [struct.unpack("<4i", m[1:]) for m in self._handshake() if m is not None]
        if self._host_env is not None:
            e = self._host_env
            dims.insert(0, (e.max_agents, e.obs_dim, e.neighbor_slots, e.horizon))
        if len(set(dims)) != 1:
            raise ValueError(f"VectorEnv: the envs differ in their dims: {dims}")
        self.max_agents, self.obs_dim, self.neighbor_slots, self.horizon = dims[0]
        layout, size = _layout(self.num_envs, self.max_agents, self.obs_dim, self.neighbor_slots)
        self._shm = shared_memory.SharedMemory(create=True, size=max(size, 1))
        self._b = _views(self._shm.buf, layout)
        self._ctrl = self._b["ctrl"]
        b = self._b  # views of the block: one tuple serves every step
        self._step_out = (b["obs"], b["nbr_idx"], b["nbr_w"], b["alive"], b["reward"], b["done"])
        self._blk = _VectorBlock(self._shm.buf, layout, self.num_envs)
        self._seq = 0
        self._load_t = -1.0
        self._others = []
        self._may_spin()
        msg = pickle.dumps((self._shm.name, layout))
        for c in self._workers(self._conns):
            c.send_bytes(msg)

    @staticmethod
    def _workers(items):
        """The entries of `items` that belong to worker processes (not to a host env)."""
        return [x for x in items if x is not None]

    def _handshake(self):
        """Each worker's first message, its dims; WorkerError naming the first env that failed
        (its message) or died."""
        replies = [None] * self.num_envs
        waiting = {c: i for i, c in enumerate(self._conns) if c is not None}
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
        """Worker i's next message; WorkerError with its message if it reports an error, or if
        its pipe is closed."""
        try:
            msg = self._conns[i].recv_bytes()
        except (EOFError, OSError):
            self._fail(i, self._death(i))
        if msg[:1] == b"E":
            self._fail(i, msg[1:].decode(errors="replace"))
        return msg

    def _command(self, op, actions=None):
        """Posts command `op` (a step of `actions`) to every worker, runs env 0's here in host
        mode, and waits until each env has done it: one call into C++ after the post."""
        self._check_open()
        self._seq = self._seq % 0x7FFFFFFF + 1  # the words are int32
        seq = self._seq
        blk = self._blk
        # Before the post: the load it reads must not count the workers the post wakes up.
        spin_s = self.spin_s if self._may_spin() else 0.0
        if actions is None:
            blk.post(op, seq)
        else:
            blk.post_step(actions, seq)  # a bad action raises here, before anything is posted
        try:
            failed = blk.run_and_wait(self._host_env, seq, spin_s, _SLICE_S)
        except Exception as e:  # only the host env's command runs code that can fail
            self._fail(0, f"{type(e).__name__}: {e}")
        if failed < 0:
            self._wait_watching(seq)
            failed = blk.first_failed()
        if failed < self.num_envs:
            self._recv(failed)  # raises with its message
            self._fail(failed, "failed with no message")

    def _wait_watching(self, seq):
        """Waits for command `seq` in slices of _SLICE_S, between them watching the pending
        workers' process sentinels; a dead worker or the timeout is a WorkerError naming the
        env."""
        done = self._ctrl[:self.num_envs, _DONE]
        deadline = time.monotonic() + self.timeout
        while True:
            pending = [i for i in range(self.num_envs) if done[i] != seq and self._procs[i]]
            if not pending:
                return
            sentinels = {self._procs[i].sentinel: i for i in pending}
            for r in connection.wait(list(sentinels), 0):
                if done[sentinels[r]] != seq:
                    self._fail(sentinels[r], self._death(sentinels[r]))
            if time.monotonic() > deadline:
                self._fail(min(pending), f"no reply within {self.timeout:g} s")
            if self._blk.wait(seq, 0.0, _SLICE_S):
                return

    def _may_spin(self):
        """Whether polling pays: the workers and every other runnable task fit the cores (the
        parent's own polls yield to its workers). On an oversubscribed machine a poll that yields
        hands the core to another task for a whole time slice, so everyone sleeps at once.
        Re-read every _LOAD_EVERY_S and judged on the last _LOAD_READS reads; the verdict is
        shared with the workers through the block."""
        if self.spin_s <= 0.0:
            return False
        now = time.perf_counter()
        if now - self._load_t > _LOAD_EVERY_S:
            self._load_t = now
            running = _running_tasks()
            if running is None:
                ok = True
            else:
                # The fewest other tasks of the last few reads: a task that ran at one read (a
                # kernel thread's tick) does not stop the polling, one that keeps running does.
                others = max(0, running - 1 - self._spinning_workers())
                self._others = (self._others + [others])[-_LOAD_READS:]
                ok = min(self._others) + self.num_envs <= (os.cpu_count() or 1)
            self._ctrl[self.num_envs, _MAY_SPIN] = int(ok)
        return bool(self._ctrl[self.num_envs, _MAY_SPIN])

    def _spinning_workers(self):
        """Workers that may be runnable now only because they poll (awake, not stepping)."""
        rows = [i for i, p in enumerate(self._procs) if p is not None]
        return len(rows) - int(self._ctrl[rows, _ASLEEP].sum())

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
        self._command(_OP_STEP, np.asarray(actions))  # checked in C++ (a ValueError)
        return self._step_out

    def infos(self):
        """Each env's per-step information (Env.info()), a list of dicts."""
        import pickle
        self._command(_OP_INFO)
        return [self._host_env.info() if self._procs[i] is None else
                pickle.loads(self._recv(i)[1:]) for i in range(self.num_envs)]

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
        """Each env's process id (this process's for a host env)."""
        return [os.getpid() if p is None else p.pid for p in self._procs]

    def close(self):
        """Stops the workers and frees the shared memory (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._blk is not None:
            self._seq = self._seq % 0x7FFFFFFF + 1
            self._blk.post(_OP_CLOSE, self._seq)
        for p in self._workers(self._procs):
            p.join(2.0)
            if p.is_alive():
                p.kill()
                p.join(2.0)
        for c in self._workers(self._conns):
            c.close()
        self._host_env = None
        self._b = self._ctrl = self._blk = self._step_out = None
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
