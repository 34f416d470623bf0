"""Fuzzing the public API: every public function, started from valid arguments, gets some of them replaced
by arbitrary values (wrong types, NaN, ±inf, empty, huge, wrong shapes, mutated arrays); only ``ValueError``
and ``TypeError`` may escape (and ``PolicyError`` where a policy is run).

Sizes (rooms, agents, steps, iterations …) are fuzzed only up to small values here; absurd sizes are the
CLI's up-front memory check (test_cli_one_line.py).
"""

import contextlib
import importlib
import importlib.util
import math
import pkgutil
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from fuzz_cases import B3, CASES, net
from fuzz_cases_runs import FIGURES, claim_args, pse_rows, shipped, tiny_study_args
from fuzz_exempt import EXEMPT, EXEMPT_PACKAGES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

from refimpl import (
    distribution,
    evaluation,
    figures,
    firesearch20,
    success,
)
from refimpl.baselines import Greedy
from refimpl.mission import replay_mission
from refimpl.policies import QPolicy
from refimpl.qnet import Adam, train_step
from refimpl.sensitivity import cluster as study_cluster
from refimpl.sensitivity import report as study_report
from refimpl.sensitivity import results as study_results
from refimpl.sensitivity import study as study_design

HUGE_INTS = (2**31, 2**63 - 1, 2**63, 2**64, 10**30, -(2**63) - 1, -(10**30))
FIXED = (
    None,
    True,
    False,
    0,
    -1,
    1,
    2,
    0.0,
    -0.0,
    0.5,
    1.5,
    -1e-300,
    5e-324,
    1e308,
    math.nan,
    math.inf,
    -math.inf,
    1j,
    "",
    "1",
    "end",
    b"1",
    [],
    [[]],
    [1, [2]],
    (),
    {},
    {"a": 1},
    set(),
    object(),
    Fraction(1, 2),
    Decimal("NaN"),
    range(3),
    len,
    lambda *args: np.nan,
    np.float64(np.nan),
    np.int64(2),
    np.bool_(True),
    np.array(np.nan),
    np.array([]),
    np.zeros((0, 3)),
    np.full(3, np.nan),
    np.array([np.inf, -np.inf]),
    np.array([0.5, 0.5]),
    np.array([1e308, 1e308]),
    np.array([0.5, 0.5], dtype=np.float32),
    np.array([1, 0], dtype=bool),
    np.array(["a", "b"]),
    np.array([1 + 2j]),
    np.array([None, 1], dtype=object),
    np.ones((2, 2, 2)),
    np.arange(3),
    np.datetime64("2020-01-01"),
)

ARRAYS = st.one_of(
    arrays(np.float64, array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)),
    arrays(np.int64, array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=4)),
    arrays(np.bool_, array_shapes(min_dims=1, max_dims=2, min_side=0, max_side=4)),
    arrays(np.complex128, array_shapes(min_dims=1, max_dims=1, min_side=1, max_side=3)),
)


def not_a_path(value):
    return not isinstance(value, (str, Path))


def small(limit):
    return lambda value: not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value <= limit


@st.composite
def mutated(draw, value, is_size):
    """The valid ``value`` with one thing broken: an entry, the dtype or the shape."""
    try:
        array = np.array(value)
    except ValueError:  # ragged, e.g. a list of (W, b) pairs
        return draw(st.sampled_from(FIXED))
    if array.dtype.kind not in "biuf" or array.ndim == 0:
        return draw(st.sampled_from(FIXED))
    kind = draw(st.sampled_from(["entry", "dtype", "shape"]))
    if kind == "entry" and array.size:
        broken = array.astype(np.float64)
        index = tuple(draw(st.integers(0, n - 1)) for n in broken.shape)
        pool = [math.nan, math.inf, -math.inf, -1e-300, 1e308, -1.0, 0.0, 2.0]
        broken[index] = draw(st.sampled_from(pool if is_size else [*pool, 1e30]))
        return broken
    if kind == "dtype":
        return array.astype(
            draw(st.sampled_from([np.float32, np.int64, np.bool_, np.complex128, np.str_, object]))
        )
    shapes = [array[..., :-1], array[None], array.ravel(), array.T, np.empty((0, *array.shape[1:]))]
    return draw(st.sampled_from(shapes))


def bad_values(value, is_size, is_path, max_size):
    huge = st.nothing() if is_size else st.sampled_from(HUGE_INTS)
    integers = st.integers(-(2**70), max_size) if is_size else st.integers()
    pool = st.one_of(
        st.sampled_from(FIXED),
        huge,
        integers,
        st.floats(),
        ARRAYS,
        mutated(value, is_size) if value is not None else st.nothing(),
    )
    pool = pool.filter(not_a_path) if is_path else pool
    return pool.filter(small(max_size)) if is_size else pool


@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz_cases_start_from_valid_arguments(name):
    case = CASES[name]
    if case.paths:
        pytest.skip("a path case has no valid starting value that leaves no file behind")
    case.call(**case.valid())


@pytest.mark.parametrize("name", sorted(CASES))
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_only_documented_errors_escape(name, data):
    case = CASES[name]
    kwargs = case.valid()
    names = sorted(kwargs)
    if not names:
        return  # nothing to fuzz: the case takes no argument
    replaced = data.draw(st.lists(st.sampled_from(names), min_size=1, unique=True), label="replaced")
    for arg in replaced:
        values = bad_values(kwargs[arg], arg in case.sizes, arg in case.paths, case.max_size)
        kwargs[arg] = data.draw(values, label=arg)
    with contextlib.suppress(*case.escapes):
        case.call(**kwargs)


# Bugs the fuzzing found in other modules, fixed; these tests keep them fixed.


def test_greedy_act_checks_its_model():
    with pytest.raises(TypeError, match=r"model=None"):
        Greedy().act(None, 1, B3, 0, 2)


def test_qpolicy_act_checks_its_model():
    with pytest.raises(TypeError, match=r"model=None"):
        QPolicy(lambda x: x[:4], 3).act(None, 1, B3, 0, 2)


def test_replay_mission_checks_its_record():
    with pytest.raises(TypeError, match=r"record=None"):
        replay_mission(None, [Greedy()])


def test_summarise_checks_its_records():
    with pytest.raises(TypeError, match=r"records"):
        evaluation.summarise(["not a record"])


@pytest.mark.parametrize("broken", ["network", "optimizer"])
def test_train_step_checks_network_and_optimizer(broken):
    kwargs = {"network": net(), "optimizer": Adam(), "x": np.ones((2, 4)), "targets": np.zeros((2, 3))}
    kwargs[broken] = None
    with pytest.raises(TypeError, match=rf"{broken}=None"):
        train_step(**kwargs)


def test_agent_counts_rejects_counts_beyond_int64():
    with pytest.raises(ValueError, match=r"r="):
        distribution.agent_counts(2**63, 1)


@pytest.mark.parametrize(
    ("location", "agent", "pattern"),
    [(25, 0, r"location=25: must be <= 20 \(rooms 0 … 19, home 20\)"), (3, -1, r"agent=-1: must be >= 0")],
)
def test_tour_row_20_checks_location_and_agent(location, agent, pattern):
    with pytest.raises(ValueError, match=pattern):
        firesearch20.tour_row_20(location, agent)


@pytest.mark.parametrize(
    ("arg", "value", "pattern"),
    [
        ("starts", [0, 2], r"starts=\[0, 2\]: starts\[1\] must be 3: 0, then each start plus"),
        ("subenv", [0, 2, 0], r"subenv=\[0, 2, 0\]: subenv\[1\] must name one of the 2 sub-environments"),
        ("subenv", [0, 0, 0], r"subenv=\[0, 0, 0\]: must give every sub-environment an agent"),
        ("local", [0, 0, 2], r"local=\[0, 0, 2\]: sub-environment 0 must hold agents 0, 1, … once each"),
        ("beliefs", [np.ones(4) / 4] * 3, r"beliefs\[1\]=.*: must have its model's n_rooms \+ 1 = 3 entries"),
        ("beliefs", [np.ones(4) / 4, np.ones(3), np.ones(4)], r"beliefs\[1\]=.*: must sum to 1 within"),
        ("beliefs", [np.ones(4) / 4, np.ones(3) / 3, np.array([np.nan, 1, 0, 0])], r"beliefs\[2\]=.*finite"),
        ("beliefs", [np.array([1.5, -0.5, 0, 0]), np.ones(3) / 3, np.ones(4) / 4], r"beliefs\[0\]=.*>= 0"),
        ("fire_room", 5, r"fire_room=5: must be a room of the building, < 5"),
        ("rule", "best", r"rule='best': must be one of"),
    ],
)
def test_claim_checks_the_layout_and_beliefs_it_is_given(arg, value, pattern):
    """A-187: claim used to check only the rule, and answered for a layout no mission has."""
    with pytest.raises(ValueError, match=pattern):
        success.claim(**claim_args() | {arg: value})


@pytest.mark.parametrize(
    ("call", "error", "pattern"),
    [
        (lambda: figures.budget_text([]), ValueError, r"policies=\[\]: must hold at least one trained team"),
        (
            lambda: figures.budget_text(shipped()),
            TypeError,
            r"policies=.*: must be an iterable of StoredPolicy",
        ),
        (
            lambda: figures.smoothed([True, False]),
            TypeError,
            r"values=\[True, False\]: must be an array of real",
        ),
        (lambda: figures.smoothed([1.0], window=0), ValueError, r"window=0: must be >= 1"),
        (lambda: figures.reward_limits([]), ValueError, r"rewards=.*: must hold at least one episode"),
        (
            lambda: figures.reward_limits([1e308, -1e308]),
            ValueError,
            r"rewards=.*: must sum within the float64",
        ),
        (lambda: figures.bar_kind(None), TypeError, r"row=None: must be a refimpl.experiments.TableRow"),
        (
            lambda: figures.write_figures({"10Lx3A": shipped()["10Lx3A"]}, pse_rows(), FIGURES),
            ValueError,
            r"policies=.*: lacks the teams of \['18Lx5A', '20Lx6A', '25Lx8A'\]",
        ),
        (
            lambda: figures.write_figures(shipped(), [], FIGURES),
            ValueError,
            r"rows=\[\]: must be one or more",
        ),
        (lambda: figures.write_figures(shipped(), pse_rows(), 3), TypeError, r"folder=3: must be a str"),
    ],
)
def test_figure_helpers_check_their_arguments(call, error, pattern):
    """Issue 14's figure helpers: a set without a scenario was a KeyError, no team "different budgets", no
    reward an IndexError, overflowing rewards inf limits."""
    with pytest.raises(error, match=pattern):
        call()


@pytest.mark.parametrize(
    ("arg", "value", "error", "pattern"),
    [
        (
            "scenarios",
            ((12, 4),),
            ValueError,
            r"scenarios=\(\(12, 4\),\): must be buildings of Table I .*A-250",
        ),
        ("scenarios", (10, 3), TypeError, r"scenarios=\(10, 3\): must hold \(rooms, agents\) pairs, got 10"),
        ("scenarios", ((10, 3), (10, 3)), ValueError, r"must be one or more distinct buildings of Table I"),
        ("policies", {}, ValueError, r"policies=\{\}: lacks the teams of \['10Lx3A'\]"),
        ("seeds", 3, TypeError, r"seeds=3: must be a sequence"),
        ("readings", "spread", TypeError, r"readings='spread': must be a sequence"),
        ("companion", 1, TypeError, r"companion=1: must be True or False"),
        ("trained", {"paper": {}}, ValueError, r"trained\['paper'\]=\{\}: lacks the teams of"),
        ("executor", 1, TypeError, r"executor=1: must be None or a concurrent.futures.Executor"),
        ("progress", 1, TypeError, r"progress=1: must be None or a callable"),
    ],
)
def test_sensitivity_checks_its_arguments_before_any_mission(arg, value, error, pattern):
    """The study read a policy set without a building's team as a KeyError, a progress that is not callable
    failed after the first task, and a building outside Table I broke the report (KeyError)."""
    with pytest.raises(error, match=pattern):
        study_design.sensitivity(**tiny_study_args() | {arg: value})


@pytest.mark.parametrize(
    ("scheduler", "workers", "pattern"),
    [
        ("end", None, r"scheduler='end': must be 'local' or an address scheme://host:port or host:port"),
        (None, 2, r"workers=2: sets the processes of scheduler='local' only, not of None"),
        ("local", 0, r"workers=0: must be >= 1"),
    ],
)
def test_dask_executor_checks_before_reaching_a_cluster(scheduler, workers, pattern):
    """A scheduler 'end' waited for a connection timeout; --workers without --scheduler local was ignored."""
    with pytest.raises(ValueError, match=pattern):
        study_cluster.dask_executor(scheduler, workers)  # at the call, before the with statement


@pytest.mark.parametrize(
    "report", [study_report.format_study, study_report.iteration_gap, study_report.study_json]
)
def test_the_reports_need_a_study_paired_with_the_paper_profile(report):
    with pytest.raises(TypeError, match=r"study=None: must be a refimpl.sensitivity.Study"):
        report(None)
    unpaired = study_results.Study((0,), 1, 2, ("reading=half",), ())
    with pytest.raises(ValueError, match=r"study=.*: must have the 'paper' variant first"):
        report(unpaired)


def public_callables():
    """(module, name) of every callable in every refimpl module's ``__all__``, but for the packages of
    :data:`EXEMPT_PACKAGES`."""
    import refimpl

    found = []
    for info in pkgutil.walk_packages(refimpl.__path__, "refimpl."):
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # a module of an absent extra
            continue
        if info.name.startswith(tuple(EXEMPT_PACKAGES)):
            continue
        found += [(info.name, n) for n in getattr(module, "__all__", []) if callable(getattr(module, n))]
    return found


def test_every_public_callable_is_fuzzed_or_exempt_with_a_reason():
    """Data in ``__all__`` (constants, tables) is not callable and needs no fuzzing."""
    missing = [
        f"{module}.{name}"
        for module, name in public_callables()
        if name not in CASES and f"{module.rsplit('.', 1)[-1]}.{name}" not in CASES and name not in EXEMPT
    ]
    assert missing == []
    assert all(len(reason) > 10 for reason in EXEMPT.values())
    stale = sorted(set(EXEMPT) - {name for _, name in public_callables()})
    assert stale == []  # an exemption for a name that no longer exists is removed


# --- every fuzz case rejects an argument that is invalid for any parameter -------------------------------

ACCEPTS_ANYTHING = {
    ("coordinated_action", "policy_action"),  # returned as given: any action type (eq. (12))
    ("coordinated_action", "end_action"),
    ("decode_layers", "source"),
}


class Alien:
    """A value no parameter of the package accepts: not a number, array, string, path, callable or model."""

    def __repr__(self):
        return "Alien()"


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_fuzz_case_rejects_an_invalid_argument(name):
    case = CASES[name]
    for arg in sorted(case.valid()):
        if (name, arg) in ACCEPTS_ANYTHING:
            continue
        kwargs = case.valid() | {arg: Alien()}
        with pytest.raises((TypeError, ValueError), match=r"\S"):
            case.call(**kwargs)
            pytest.fail(f"{name}({arg}=Alien()) was accepted")
