"""Planners that misbehave, in a module of their own so that a worker process can import them.

Each is well behaved (along the region's lower edge, length 200 on the default region) unless
cell (4, 4) holds an obstacle; then it misbehaves its own way.
"""

import ctypes
import os
import signal
import threading
import time

import numpy as np
from planners import below


def segfaults(scenario):
    if scenario.matrix[4, 4]:
        print("about to read address 0", flush=True)
        ctypes.string_at(0)
    return below(scenario)


def aborts(scenario):
    if scenario.matrix[4, 4]:
        os.abort()
    return below(scenario)


def exits_0(scenario):
    if scenario.matrix[4, 4]:
        os._exit(0)
    return below(scenario)


def kills_itself(scenario):
    if scenario.matrix[4, 4]:
        os.kill(os.getpid(), signal.SIGKILL)
    return below(scenario)


def sleeps_forever(scenario):
    if scenario.matrix[4, 4]:
        time.sleep(10_000)
    return below(scenario)


def says_its_pid_and_sleeps_forever(scenario):
    """Prints its worker's process id on every call (so a test can tell which worker made it),
    then sleeps forever with (4, 4)."""
    print(f"pid {os.getpid()}", flush=True)
    return sleeps_forever(scenario)


def spins_forever(scenario):
    if scenario.matrix[4, 4]:
        while True:
            pass
    return below(scenario)


def chatters(scenario):
    for line in range(5000):
        print(f"iteration {line} of the planner's debug output")
    return None if scenario.matrix[4, 4] else below(scenario)


def interrupts(scenario):
    if scenario.matrix[4, 4]:
        raise KeyboardInterrupt
    return below(scenario)


class Odd(BaseException):
    pass


def raises_base_exception(scenario):
    if scenario.matrix[4, 4]:
        raise Odd("not an Exception")
    return below(scenario)


def a_million_points(scenario):
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    xs = np.linspace(x0, x1, 1_000_000)
    path = np.column_stack([xs, np.zeros_like(xs)])
    return np.vstack([[x0, y0], path, [x1, y1]])


def prints_and_returns_garbage(scenario):
    print("hello from the planner")
    return [threading.Lock()] if scenario.matrix[4, 4] else below(scenario)  # a lock does not pickle


def pair(scenario):
    """No path when (4, 4) and (4, 5) both hold obstacles: a layout failure, the same on every seed."""
    return None if scenario.matrix[4, 4] and scenario.matrix[4, 5] else below(scenario)


def notes_and_exits(scenario):
    """Notes each attempt in the file $DRT_ATTEMPTS, then takes its process down (with (4, 4))."""
    if scenario.matrix[4, 4]:
        with open(os.environ["DRT_ATTEMPTS"], "a") as attempts:
            attempts.write("attempt\n")
        os._exit(0)
    return below(scenario)


class LockedPath:
    """Points that cannot be pickled (the object holds a lock), readable as an iterable."""

    def __init__(self, points):
        import threading

        self.points, self.lock = points, threading.Lock()

    def __iter__(self):
        return iter(self.points)


def returns_a_locked_path(scenario):
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    straight = scenario.matrix[4, :4].any()  # through row 4: a collision
    return LockedPath([(x0, y0), (x1, y1)] if straight else [(x0, y0), (x0, 0.0), (x1, 0.0), (x1, y1)])
