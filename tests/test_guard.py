"""The runner's divergence guard (runner/fmi/guard.py) against a plain reading of its rule:
every value finite and |value| <= its limit, names without a limit only finite."""
import math
import random

import numpy as np

from kaxan.runner.fmi.guard import KAXAN_LIMITS, StateGuard
from kaxan.runner.fmi.session import OUTPUTS


def rule_holds(names, values) -> bool:
    for name, v in zip(names, values):
        if not math.isfinite(v):
            return False
        if name in KAXAN_LIMITS and abs(v) > KAXAN_LIMITS[name][0]:
            return False
    return True


def test_guard_agrees_with_its_rule_on_random_states():
    names = OUTPUTS + ("unlimited",)
    guard = StateGuard(names)
    rng = random.Random(7)
    specials = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0]
    verdicts = set()
    for trial in range(20000):
        values = [rng.uniform(-1.0, 1.0) for _ in names]
        for _ in range(rng.choice((0, 0, 1, 2))):
            i = rng.randrange(len(names))
            lim = KAXAN_LIMITS.get(names[i], (1e300, ""))[0]
            values[i] = rng.choice(specials + [lim, -lim, math.nextafter(lim, math.inf),
                                               -math.nextafter(lim, math.inf), lim * 0.999])
        problem = guard.check(values)
        expected = rule_holds(names, values)
        assert (problem is None) == expected, (values, problem)
        verdicts.add(expected)
        if problem is not None:
            assert "=" in problem
    assert verdicts == {True, False}


def test_guard_names_the_value_beyond_its_limit():
    guard = StateGuard(("x", "p", "V1"))
    assert guard.check([1.0, 0.5, 5.0]) is None
    assert guard.check([1.0, -101.0, 5.0]).startswith("p = -101 rad/s beyond +-100")
    assert guard.check([math.nan, 0.0, 0.0]) == "x = nan"
    assert guard.check((1.0, 0.0, 0.0)) is None               # a tuple as well as a list
    single = StateGuard(("u",))
    assert single.check([99.0]) is None and single.check([-100.5]) is not None


def test_a_block_of_states_fails_at_its_first_failing_row():
    """first_failing (the live loop's blocks of steps) names the first row the rule fails, with
    check's words for it; None when every row holds."""
    names = OUTPUTS + ("unlimited",)
    guard = StateGuard(names)
    rng = random.Random(11)
    specials = [math.nan, math.inf, -math.inf, 1e308]
    for trial in range(300):
        rows = [[rng.uniform(-1.0, 1.0) for _ in names] for _ in range(rng.randrange(1, 70))]
        for _ in range(rng.choice((0, 1, 3))):
            row, i = rng.randrange(len(rows)), rng.randrange(len(names))
            lim = KAXAN_LIMITS.get(names[i], (1e300, ""))[0]
            rows[row][i] = rng.choice(specials + [lim, -lim, math.nextafter(lim, math.inf)])
        failing = [k for k, values in enumerate(rows) if not rule_holds(names, values)]
        for got in (guard.first_failing(rows), guard.first_failing(np.array(rows))):   # lists or an array
            if not failing:
                assert got is None
            else:
                assert got == (failing[0], guard.check(rows[failing[0]])) and got[1]
