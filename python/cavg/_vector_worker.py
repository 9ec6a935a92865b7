"""The worker side of cavg.VectorEnv and the shared block's layout (see cavg.vector): one
process per env, serving the parent's commands through words of shared memory."""

import os
import pickle
import struct
from multiprocessing import shared_memory

import numpy as np

# The control words of the shared block (python/py_vector.hpp): one 64-byte row of 16 int32 per
# env, then the parent's row. Env row: the parent's command number, the worker's number of the
# last command it finished, the command (an _OP_*), its status (0 done, 1 failed: the worker's
# message follows on its pipe), whether the worker sleeps on its command word. Parent row:
# whether the parent sleeps, whether polling pays (the parent's verdict), the finished count.
_CMD, _DONE, _OP, _STATUS, _ASLEEP = range(5)
_MAY_SPIN = 1
_ROW = 16
_OP_STEP, _OP_RESET, _OP_INFO, _OP_CLOSE = 1, 2, 3, 4


def _layout(n, a, d, k):
    """name -> (dtype, shape, offset) of every buffer in the shared block, and its size."""
    specs = [("ctrl", np.int32, (n + 1, _ROW)), ("seed", np.uint64, (n,)),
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


def _worker(index, n_envs, config, sets, work_dir, conn, spin_s, cpu):
    """One env: builds it, reports its dims, then serves the parent's commands until closed (steps
    and resets in C++, _core._VectorBlock.serve; infos, errors and the close here)."""
    from ._core import Env, _VectorBlock
    try:
        if cpu >= 0:
            os.sched_setaffinity(0, {cpu})
        env = Env(config, list(sets), work_dir)
        conn.send_bytes(b"D" + struct.pack("<4i", env.max_agents, env.obs_dim, env.neighbor_slots,
                                           env.horizon))
        name, layout = pickle.loads(conn.recv_bytes())
        shm = shared_memory.SharedMemory(name=name)
        block = _VectorBlock(shm.buf, layout, n_envs)
    except Exception as e:  # reported to the parent, which raises WorkerError
        _report(conn, e)
        return
    parent = os.getppid()
    try:
        while True:
            op = block.serve(env, index, spin_s, parent)
            if op == _OP_CLOSE:
                return
            if op == _OP_INFO:
                conn.send_bytes(b"I" + pickle.dumps(env.info()))
            else:
                raise ValueError(f"unknown command {op}")
            block.finish(index, 0)
    except Exception as e:  # reported to the parent, which raises WorkerError
        if _report(conn, e):
            block.finish(index, 1)
    finally:
        del block
        try:
            shm.close()
        except BufferError:
            pass


def _report(conn, e):
    """Sends the parent exception `e`; False when the parent is gone."""
    try:
        conn.send_bytes(b"E" + f"{type(e).__name__}: {e}".encode())
        return True
    except (OSError, ValueError):
        return False
