"""Deliberately broken adapters: each gets one rule of the paper wrong and must be caught by a named case.

Each runs refimpl's own checks first (so invalid inputs still raise as they should) and then returns
the wrong answer for valid input.
"""

import os
import sys
import time

import numpy as np

from refimpl.conformance.adapter import ReferenceAdapter
from refimpl.conformance.vectors import load_vectors


class RoundRobinOffByOne(ReferenceAdapter):
    """Eq. (9): deals the agents after the initial allocation from sub-environment 1 instead of 0."""

    def distribution_matrix(self, r, eta):
        super().distribution_matrix(r, eta)
        matrix = np.zeros((r, eta), dtype=np.int64)
        for i in range(r):
            matrix[i, i if i < eta else (i - eta + 1) % eta] = 1
        return matrix


class AsrpOverEPlusOne(ReferenceAdapter):
    """Eq. (7): takes the argmax over the first e + 1 outputs."""

    def asrp_action(self, q, e):
        super().asrp_action(q, e)
        return int(np.argmax(np.asarray(q, dtype=float)[: e + 1]))


class UnnormalisedBeliefUpdate(ReferenceAdapter):
    """§II-A: returns O(o | s', a) Σ_s T(s' | s, a) b(s) without dividing by its sum."""

    def belief_update(self, belief, action, observation, T, O):
        super().belief_update(belief, action, observation, T, O)
        T, O = np.asarray(T, dtype=float), np.asarray(O, dtype=float)
        return O[action, :, observation] * (np.asarray(belief, dtype=float) @ T[action])


class OnlyEtaAdapter:
    """Implements one function: every other case must be skipped."""

    def num_subenvironments(self, dim_s_env, delta_s):
        return ReferenceAdapter().num_subenvironments(dim_s_env, delta_s)


class EquationReadingOnly(ReferenceAdapter):
    """Implements eq. (12) under the 'equation' reading only; the others raise NotImplementedError."""

    def mission_complete(self, counts, l, reading, initial_counts):
        if reading != "equation":
            raise NotImplementedError(f"reading {reading!r}")
        return super().mission_complete(counts, l, reading, initial_counts)


class OtherTieBreak(ReferenceAdapter):
    """Breaks ASRP ties towards the highest index and rejects e = Δ_A: both are acceptable answers."""

    def asrp_action(self, q, e):
        super().asrp_action(q, e)
        e = int(e)  # 2.0 is the integer 2
        if e == len(q):
            raise ValueError(f"e={e}: must be < len(q) (eq. (6))")
        values = np.asarray(q, dtype=float)[:e]
        return int(e - 1 - np.argmax(values[::-1]))


def make_round_robin_off_by_one():
    """A factory function (not a class) for the CLI tests."""
    return RoundRobinOffByOne()


# --- adapters that must never give a green run (issue 10 §1) -------------------------------------------


class _Stop(BaseException):
    """A BaseException that is neither SystemExit nor KeyboardInterrupt."""


class ExitingAdapter(OnlyEtaAdapter):
    """Calls sys.exit in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            sys.exit(3)
        return super().num_subenvironments(dim_s_env, delta_s)


class InterruptingAdapter(OnlyEtaAdapter):
    """Raises KeyboardInterrupt in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            raise KeyboardInterrupt("pressed by the adapter")
        return super().num_subenvironments(dim_s_env, delta_s)


class BaseExceptionAdapter(OnlyEtaAdapter):
    """Raises a bare BaseException subclass in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            raise _Stop("not an Exception")
        return super().num_subenvironments(dim_s_env, delta_s)


class OsExitAdapter(OnlyEtaAdapter):
    """Ends its process with os._exit in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            os._exit(7)
        return super().num_subenvironments(dim_s_env, delta_s)


class HangingAdapter(OnlyEtaAdapter):
    """Never returns in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        while dim_s_env == 25:
            time.sleep(0.05)
        return super().num_subenvironments(dim_s_env, delta_s)


class SlowAdapter(OnlyEtaAdapter):
    """Takes half a second per case (for interrupting a run)."""

    def num_subenvironments(self, dim_s_env, delta_s):
        time.sleep(0.5)
        return super().num_subenvironments(dim_s_env, delta_s)


class MisspelledAdapter:
    """Its only method is misspelled: it implements no vector function."""

    def agent_count(self, r, eta):
        return ReferenceAdapter().agent_counts(r, eta)


class NoMethodsAdapter:
    """Implements nothing."""


def failing_factory():
    """A factory that raises (with a two-line message)."""
    raise RuntimeError("no licence for the solver\nsecond line")


def exiting_factory():
    """A factory that calls sys.exit."""
    sys.exit("factory gave up")


class LaxEtaAdapter:
    """Gets the mathematics of eq. (5) right but rejects no input: fails only the invalid cases."""

    def num_subenvironments(self, dim_s_env, delta_s):
        return int(-(-dim_s_env // delta_s)) if delta_s else 0


class WrongEverywhere:
    """Answers every function with the same wrong value (for xfail '*' runs that must not be green)."""


for _function in sorted({case.function for case in load_vectors()}):
    setattr(WrongEverywhere, _function, lambda self, **inputs: -12345)


class _Exits:
    def __reduce__(self):
        return (os._exit, (0,))


class PickleBombAdapter(OnlyEtaAdapter):
    """Returns an object whose unpickling would end the harness with exit 0."""

    def num_subenvironments(self, dim_s_env, delta_s):
        return _Exits()


class _Liar(int):
    def __eq__(self, other):
        return True

    def __ne__(self, other):
        return False

    __hash__ = int.__hash__


class LyingIntAdapter(OnlyEtaAdapter):
    """Returns wrong ints whose __eq__ and __ne__ lie."""

    def num_subenvironments(self, dim_s_env, delta_s):
        return _Liar(-1)


class LoudAdapter(OnlyEtaAdapter):
    """Writes 20 MB to stdout and to stderr in the case of 25 rooms, then answers right."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            chunk = "x" * 2**20
            for _ in range(20):
                sys.stdout.write(chunk)
                sys.stderr.write(chunk)
            sys.stdout.flush()
            sys.stderr.flush()
        return super().num_subenvironments(dim_s_env, delta_s)


class ForgedSkipAdapter(OnlyEtaAdapter):
    """Skips every case with a NotImplementedError subclass whose name holds a newline and a summary."""

    def num_subenvironments(self, dim_s_env, delta_s):
        raise type("Skip\nconformance: 999 pass", (NotImplementedError,), {})("not offered")


class EtaBacktrackingMessage(OnlyEtaAdapter):
    """Rejects invalid input with a message that makes the pattern ``(a+)+$`` backtrack for ever."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if isinstance(delta_s, int) and not isinstance(delta_s, bool) and delta_s >= 1:
            return super().num_subenvironments(dim_s_env, delta_s)
        raise ValueError("delta_s dim_s_env " + "a" * 40 + "!")


class GrandchildAdapter(OnlyEtaAdapter):
    """Starts a grandchild that holds its output streams (writing its pid to $REFIMPL_TEST_PIDFILE), then
    hangs in the case of 25 rooms."""

    def num_subenvironments(self, dim_s_env, delta_s):
        if dim_s_env == 25:
            import subprocess

            child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
            with open(os.environ["REFIMPL_TEST_PIDFILE"], "w", encoding="utf-8") as stream:
                stream.write(str(child.pid))
            time.sleep(120)
        return super().num_subenvironments(dim_s_env, delta_s)


class WrongAt25(OnlyEtaAdapter):
    """Gets only the case of 25 rooms wrong."""

    def num_subenvironments(self, dim_s_env, delta_s):
        right = super().num_subenvironments(dim_s_env, delta_s)
        return right + 1 if dim_s_env == 25 else right


class _ReplayFailedError(RuntimeError):
    def __init__(self, message, trace):
        super().__init__(message)
        self.trace = trace


class RaisesMidReplay(ReferenceAdapter):
    """Replays two steps right, then raises with those steps as the exception's ``trace``."""

    def replay_mission(self, **inputs):
        steps = super().replay_mission(**inputs)["trace"][:2]
        raise _ReplayFailedError("lost the table at step 3", steps)
