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
  sentinels, never on a dead pipe); the VectorEnv is then closed.
- Workers start with the "spawn" method: a script that makes a VectorEnv needs the usual
  ``if __name__ == "__main__":`` guard.
"""

import multiprocessing as mp
import os
import struct
import time
from multiprocessing import connection, shared_memory

import numpy as np

from .spaces import check_seed


class WorkerError(RuntimeError):
    """A VectorEnv worker failed; ``index`` is the env's index."""

    def __init__(self, index, message):
        super().__init__(f"VectorEnv: env {index}: {message}")
        self.index = index


def _layout(n, a, d, k):
    """name -> (dtype, shape, offset) of every buffer in the shared block, and its size."""
    specs = [("obs", np.float32, (n, a, d)), ("nbr_idx", np.int32, (n, a, k)),
             ("nbr_w", np.float32, (n, a, k)), ("alive", np.float32, (n, a)),
             ("reward", np.float32, (n,)), ("done", np.bool_, (n,)),
             ("collided", np.bool_, (n,)), ("final_obs", np.float32, (n, a, d)),
             ("final_alive", np.float32, (n, a)), ("actions", np.float32, (n, a))]
    layout, off = {}, 0
    for name, dt, shape in specs:
        layout[name] = (np.dtype(dt).str, shape, off)
        off += (int(np.prod(shape)) * np.dtype(dt).itemsize + 63) // 64 * 64
    return layout, off


def _views(buf, layout):
    return {name: np.ndarray(shape, dtype=np.dtype(dt), buffer=buf, offset=off)
            for name, (dt, shape, off) in layout.items()}


def _write(b, i, out):
    b["obs"][i], b["nbr_idx"][i], b["nbr_w"][i], b["alive"][i] = out[0], out[1], out[2], out[3]
    b["reward"][i], b["done"][i] = out[4], out[5]


def _await(conns, spin_s):
    """Polls `conns` for up to `spin_s` seconds, yielding the CPU between polls; returns those
    that are ready (empty: the caller blocks). A sleeping process is slow to wake on a busy
    machine, and the next message usually comes within an env step's time."""
    clock, yield_cpu = time.perf_counter, os.sched_yield
    end = clock() + spin_s
    while True:
        ready = [c for c in conns if c.poll(0)]
        if ready or clock() > end:
            return ready
        yield_cpu()


def _worker(index, n_envs, config, sets, work_dir, conn, spin_s):
    """One env: builds it, reports its dims, then serves reset/step/info until closed."""
    import pickle

    from ._core import Env
    try:
        env = Env(config, list(sets), work_dir)
        conn.send_bytes(b"D" + struct.pack("<4i", env.max_agents, env.obs_dim, env.neighbor_slots,
                                           env.horizon))
        name, layout = pickle.loads(conn.recv_bytes())
        shm = shared_memory.SharedMemory(name=name)
        b = _views(shm.buf, layout)
        seed = 0
        while True:
            if spin_s > 0.0:
                _await((conn,), spin_s)
            msg = conn.recv_bytes()
            op = msg[:1]
            if op == b"s":
                out = env.step(b["actions"][index])
                if out[5]:
                    b["final_obs"][index], b["final_alive"][index] = out[0], out[3]
                    b["collided"][index] = env.collided
                    seed += n_envs
                    _write(b, index, env.reset(seed))
                    b["reward"][index], b["done"][index] = out[4], True
                else:
                    _write(b, index, out)
                    b["collided"][index] = False
            elif op == b"r":
                (seed,) = struct.unpack("<Q", msg[1:9])
                _write(b, index, env.reset(seed))
                b["collided"][index] = False
            elif op == b"i":
                conn.send_bytes(b"I" + pickle.dumps(env.info()))
                continue
            elif op == b"c":
                del b
                shm.close()
                conn.send_bytes(b"k")
                return
            conn.send_bytes(b"k")
    except Exception as e:  # reported to the parent, which raises WorkerError
        try:
            conn.send_bytes(b"E" + f"{type(e).__name__}: {e}".encode())
        except OSError:
            pass


class VectorEnv:
    """``VectorEnv(config, num_envs, sets=(), work_dir="", timeout=600, spin_us=0)``; see the
    module's docstring. ``work_dir``: where each env compiles its network (``<work_dir>/env<i>``;
    default a temporary directory each). ``timeout``: seconds a step or reset may take before
    WorkerError. ``spin_us``: the parent and the workers poll for a reply or the next command for
    up to this long (yielding the CPU between polls) before they block: it saves the wake-up of a
    sleeping process where the cores are free for it, and costs CPU where they are not (0: always
    block)."""

    def __init__(self, config, num_envs, sets=(), work_dir="", timeout=600.0, spin_us=0.0):
        if (isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ValueError(f"VectorEnv: num_envs: expected an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.timeout = float(timeout)
        self.spin_s = max(float(spin_us), 0.0) * 1e-6
        self._closed = False
        self._shm = None
        self._procs, self._conns = [], []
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
        dims = [struct.unpack("<4i", m[1:]) for m in self._gather(b"D")]
        if len(set(dims)) != 1:
            raise ValueError(f"VectorEnv: the envs differ in their dims: {dims}")
        self.max_agents, self.obs_dim, self.neighbor_slots, self.horizon = dims[0]
        layout, size = _layout(self.num_envs, self.max_agents, self.obs_dim, self.neighbor_slots)
        self._shm = shared_memory.SharedMemory(create=True, size=max(size, 1))
        self._b = _views(self._shm.buf, layout)
        msg = pickle.dumps((self._shm.name, layout))
        for c in self._conns:
            c.send_bytes(msg)

    def _gather(self, expect):
        """Each worker's next message (starting with `expect`); WorkerError naming the first env
        that failed or died, as soon as it does."""
        replies = [None] * self.num_envs
        waiting = {c: i for i, c in enumerate(self._conns)}
        while waiting:
            sentinels = {self._procs[i].sentinel: i for i in waiting.values()}
            ready = _await(list(waiting), self.spin_s) if self.spin_s > 0.0 else []
            if not ready:
                ready = connection.wait(list(waiting) + list(sentinels), self.timeout)
            if not ready:
                self._fail(min(waiting.values()), f"no reply within {self.timeout:g} s")
            for r in ready:
                if r in waiting:
                    i = waiting.pop(r)
                    try:
                        msg = r.recv_bytes()
                    except (EOFError, OSError):
                        self._fail(i, self._death(i))
                    if msg[:1] == b"E":
                        self._fail(i, msg[1:].decode(errors="replace"))
                    replies[i] = msg
                elif sentinels[r] in waiting.values():
                    i = sentinels[r]
                    c = self._conns[i]
                    if c.poll():  # it answered before it exited
                        continue
                    self._fail(i, self._death(i))
        for i, m in enumerate(replies):
            if m[:1] != expect:
                self._fail(i, f"unexpected reply {m[:1]!r}")
        return replies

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

    def _send_all(self, msg):
        self._check_open()
        for i, c in enumerate(self._conns):
            try:
                c.send_bytes(msg if isinstance(msg, bytes) else msg(i))
            except OSError:
                self._fail(i, self._death(i))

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
        self._send_all(lambda i: b"r" + struct.pack("<Q", seed + i))
        self._gather(b"k")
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
        self._send_all(b"s")
        self._gather(b"k")
        b = self._b
        return b["obs"], b["nbr_idx"], b["nbr_w"], b["alive"], b["reward"], b["done"]

    def infos(self):
        """Each env's per-step information (Env.info()), a list of dicts."""
        import pickle
        self._send_all(b"i")
        return [pickle.loads(m[1:]) for m in self._gather(b"I")]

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
        for c in self._conns:
            try:
                c.send_bytes(b"c")
            except OSError:
                pass
        for p in self._procs:
            p.join(2.0)
            if p.is_alive():
                p.kill()
                p.join(2.0)
        for c in self._conns:
            c.close()
        self._b = None
        if self._shm is not None:
            try:
                self._shm.close()
            except BufferError:  # the caller still holds views: the block lives on with them
                pass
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
