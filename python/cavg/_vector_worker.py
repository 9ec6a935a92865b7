"""The worker side of cavg.VectorEnv and the shared block's layout (see cavg.vector): one
process per env, serving the parent's commands through words of shared memory."""

import os
import pickle
import struct
import time
from multiprocessing import shared_memory

import numpy as np

# The control words of the shared block, one row of int64 per env: the parent's command number
# and the worker's number of the last command it finished, the command (an _OP_*), its status
# (0 done, 1 failed: the worker's message follows on its pipe), whether the worker is asleep on
# its pipe. The last row's first word: whether the parent is asleep on the pipes.
_CMD, _DONE, _OP, _STATUS, _ASLEEP = range(5)
_OP_STEP, _OP_RESET, _OP_INFO, _OP_CLOSE = 1, 2, 3, 4


def _layout(n, a, d, k):
    """name -> (dtype, shape, offset) of every buffer in the shared block, and its size."""
    specs = [("ctrl", np.int64, (n + 1, 8)), ("seed", np.uint64, (n,)),
             ("obs", np.float32, (n, a, d)), ("nbr_idx", np.int32, (n, a, k)),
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
    """The buffers as arrays that hold the block's mapping while they live (np.frombuffer takes
    a buffer export: a view made with np.ndarray(buffer=...) would outlive an unmapping)."""
    return {name: np.frombuffer(buf, np.dtype(dt), int(np.prod(shape)), off).reshape(shape)
            for name, (dt, shape, off) in layout.items()}


def _write(b, i, out):
    b["obs"][i], b["nbr_idx"][i], b["nbr_w"][i], b["alive"][i] = out[0], out[1], out[2], out[3]
    b["reward"][i], b["done"][i] = out[4], out[5]


def _spin(ready, spin_s):
    """Calls ready() until it is true or `spin_s` seconds have passed, yielding the CPU between
    calls; returns its last value. The words it reads are in shared memory: no system call until
    the caller gives up and sleeps on a pipe (a sleeping process is slow to wake, and the next
    command or reply usually comes within an env step's time)."""
    if ready() or spin_s <= 0.0:
        return ready()
    clock, yield_cpu = time.perf_counter, os.sched_yield
    end = clock() + spin_s
    while clock() < end:
        yield_cpu()
        if ready():
            return True
    return False


def _running_tasks():
    """The number of runnable tasks on the machine now (/proc/loadavg's fourth field), or None
    where it cannot be read."""
    try:
        with open("/proc/loadavg") as f:
            return int(f.read().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        return None


# How often the parent re-reads the machine's load to decide whether polling pays.
_LOAD_EVERY_S = 0.05


# A sleeper re-checks its words at least this often: a wake-up lost between its flag and the
# other side's check (the two are not ordered across processes) costs at most this long.
_NAP_S = 0.002
_NAP_MAX_S = 0.02  # an idle sleeper's naps double up to this


def _worker(index, n_envs, config, sets, work_dir, conn, spin_s):
    """One env: builds it, reports its dims, then serves the parent's commands until closed."""
    from ._core import Env
    try:
        env = Env(config, list(sets), work_dir)
        conn.send_bytes(b"D" + struct.pack("<4i", env.max_agents, env.obs_dim, env.neighbor_slots,
                                           env.horizon))
        name, layout = pickle.loads(conn.recv_bytes())
        shm = shared_memory.SharedMemory(name=name)
    except Exception as e:  # reported to the parent, which raises WorkerError
        _report(conn, e)
        return
    b = _views(shm.buf, layout)
    ctrl, parent = b["ctrl"][index], b["ctrl"][n_envs]
    seen, seed = 0, 0
    try:
        while True:
            seen = _next_command(ctrl, parent, seen, conn, spin_s)
            op = ctrl[_OP]
            if op == _OP_CLOSE:
                return
            seed = _serve(env, b, index, n_envs, op, seed, conn)
            ctrl[_DONE] = seen
            if parent[0]:
                conn.send_bytes(b"d")
    except Exception as e:  # reported to the parent, which raises WorkerError
        if _report(conn, e):
            ctrl[_STATUS] = 1
            ctrl[_DONE] = seen
            if parent[0]:
                _report(conn, None)
    finally:
        del ctrl, parent, b
        try:
            shm.close()
        except BufferError:
            pass


def _report(conn, e):
    """Sends the parent exception `e` (None: a wake-up); False when the parent is gone."""
    try:
        conn.send_bytes(b"d" if e is None else b"E" + f"{type(e).__name__}: {e}".encode())
        return True
    except (OSError, ValueError):
        return False


def _next_command(ctrl, parent, seen, conn, spin_s):
    """Waits for a command number other than `seen` (polling while the parent allows it, else
    asleep on the pipe); returns it. EOFError when the parent is gone."""
    nap = _NAP_S
    while not _spin(lambda: ctrl[_CMD] != seen, spin_s if parent[1] else 0.0):
        ctrl[_ASLEEP] = 1
        if ctrl[_CMD] == seen:
            conn.poll(nap)
            nap = min(2.0 * nap, _NAP_MAX_S)
        ctrl[_ASLEEP] = 0
        while conn.poll(0):
            conn.recv_bytes()  # wake-ups; EOFError: the parent is gone
    return int(ctrl[_CMD])


def _serve(env, b, index, n_envs, op, seed, conn):
    """Runs one step, reset or info command of env `index`; returns the env's seed."""
    if op == _OP_STEP:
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
    elif op == _OP_RESET:
        seed = int(b["seed"][index])
        _write(b, index, env.reset(seed))
        b["collided"][index] = False
    elif op == _OP_INFO:
        conn.send_bytes(b"I" + pickle.dumps(env.info()))
    return seed
