"""A communicator of several ranks in one process (threads), with mpi4py's lower-case methods: the distributed
code of netheat tested in the default suite, without MPI. Each rank runs ``fn(comm)`` in its own thread."""

from __future__ import annotations

import threading


class _World:
    def __init__(self, size: int):
        self.size = size
        self.barrier = threading.Barrier(size, timeout=60)
        self.slots = [None] * size


class ThreadComm:
    """Rank ``rank`` of a world of threads; every collective call must be made by every rank, in the same order."""

    def __init__(self, world: _World, rank: int):
        self.world, self.rank, self.size = world, rank, world.size

    def _all(self, x) -> list:
        w = self.world
        w.slots[self.rank] = x
        w.barrier.wait()
        out = list(w.slots)
        w.barrier.wait()
        return out

    def allgather(self, x):
        return self._all(x)

    def gather(self, x, root=0):
        out = self._all(x)
        return out if self.rank == root else None

    def bcast(self, x, root=0):
        return self._all(x)[root]

    def scatter(self, xs, root=0):
        return self._all(xs)[root][self.rank]

    def alltoall(self, xs):
        return [row[self.rank] for row in self._all(list(xs))]

    def barrier(self):
        self._all(None)


def run_ranks(size: int, fn):
    """[fn(comm) for each rank], run concurrently; a rank's exception is returned in its place."""
    world = _World(size)
    out = [None] * size

    def body(r):
        try:
            out[r] = fn(ThreadComm(world, r))
        except BaseException as exc:  # noqa: BLE001 - returned to the test
            out[r] = exc  # (a rank left waiting by a bug fails by the barrier's timeout)

    threads = [threading.Thread(target=body, args=(r,)) for r in range(size)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out
