"""The clock's own binary heap of Events runs them in the order ``heapq`` would.

The clock keeps its queue as a heap ordered by the Events' fields (emulator/clock.py:
``_sift_up``, ``_sift_down``, ``_heap_pop``) instead of ``heapq`` over key tuples; this
checks it against ``heapq`` on (time, priority, seq) for any sequence of the three things
the clock does: push, pop the first, re-queue the first with a later time (a periodic event).
"""

from __future__ import annotations

import heapq

from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import Event, _heap_pop, _sift_down, _sift_up

# (op, time, priority): few distinct values, so equal times and priorities are common
OPS = st.lists(st.tuples(st.sampled_from(("push", "pop", "requeue")),
                         st.integers(0, 5), st.integers(-1, 1)), max_size=60)


def _noop() -> None:
    pass


@given(OPS)
def test_the_clock_heap_pops_in_heapq_order(ops: list[tuple[str, int, int]]) -> None:
    heap: list[Event] = []
    plain: list[tuple[int, int, int]] = []
    seq = 0
    popped: list[tuple[int, int, int]] = []
    popped_plain: list[tuple[int, int, int]] = []
    for op, t_ns, priority in ops:
        seq += 1
        if op == "push":
            ev = Event(t_ns, priority, _noop, seq=seq)
            heap.append(ev)
            _sift_up(heap, len(heap) - 1)
            heapq.heappush(plain, (t_ns, priority, seq))
        elif heap and op == "pop":
            first = heap[0]
            popped.append((first.time_ns, first.priority, first.seq))
            _heap_pop(heap)
            popped_plain.append(heapq.heappop(plain))
        elif heap:  # requeue: the first event again, t_ns later, as a periodic event is
            first = heap[0]
            first.time_ns += t_ns
            first.seq = seq
            _sift_down(heap, 0)
            k = heapq.heappop(plain)
            heapq.heappush(plain, (k[0] + t_ns, k[1], seq))
        assert [(e.time_ns, e.priority, e.seq) for e in heap[:1]] == plain[:1]
    while heap:
        popped.append((heap[0].time_ns, heap[0].priority, heap[0].seq))
        _heap_pop(heap)
        popped_plain.append(heapq.heappop(plain))
    assert popped == popped_plain
