"""Property-based tests over the case schema: a case file with any values in any of its
fields is either a study shearbox can build and run — every figure finite, every step
count one LAMMPS's `run N` takes, its decks written — or refused in one line naming the
file and the field; never a traceback, never a deck of 10^28 steps.

The values drawn are the quick case's own scaled by powers of ten (the slips of a unit or
a decimal point), the numbers that break arithmetic (0, negatives, inf, nan, 1e300,
1e-300), and quantities written with random unit symbols, case changed."""

from __future__ import annotations

import copy
import math
import tempfile
import tomllib
import warnings
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings, strategies as st

from shearbox import units
from shearbox.model import cost
from shearbox.run import deck
from shearbox.model.case import CaseError, CaseModel, TimeStepWarning, load_case, parse_case
from shearbox.errors import ShearboxError

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "cases" / "quick.toml"
BASE = tomllib.loads(QUICK.read_text())
#: LAMMPS's `run N` and `every` take 32-bit integers
MAX_STEPS = 2**31 - 1

SETTINGS = settings(max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _defaults() -> dict[str, dict]:
    """Each table's fields and the quick case's (or the schema's default) value."""
    model = CaseModel()
    found = {}
    for table, info in CaseModel.model_fields.items():
        values = getattr(model, table).model_dump()
        values.update(BASE.get(table, {}))
        found[table] = values
    return found


DEFAULTS = _defaults()
NUMERIC = [(table, key) for table, values in DEFAULTS.items() for key, value in values.items()
           if isinstance(value, (int, float)) and not isinstance(value, bool)]
SYMBOLS = sorted({s for table in units._table().values() for s in table}
                 | {"kpa", "KPA", "MM", "S", "mpa", "Ms", "furlong", "", "%"})

ABSURD = st.sampled_from([0, 0.0, -1.0, -1e5, 1e300, 1e-300, math.inf, -math.inf, math.nan,
                          2**63, 10**30, 1e-30])


@st.composite
def value_for(draw, default):
    """A value for a field whose quick-case value is ``default``."""
    kind = draw(st.sampled_from(["scaled", "scaled", "scaled", "absurd", "unit", "type"]))
    if kind == "scaled" and isinstance(default, (int, float)) and default:
        # mostly near the default (cases that are run), sometimes a unit's slip away
        value = default * draw(st.sampled_from([0.5, 0.8, 1.0, 1.25, 2.0, 0.1, 10.0,
                                                1e-3, 1e3, 1e-4, 1e4]))
        return int(value) if isinstance(default, int) and value >= 1 else value
    if kind == "absurd":
        return draw(ABSURD)
    if kind == "unit":
        number = draw(st.sampled_from(["1", "0.5", "100", "1e-3", "2e5", "-1", "nan", "inf",
                                       "1e400", "x"]))
        return f"{number} {draw(st.sampled_from(SYMBOLS))}".strip()
    return draw(st.sampled_from([True, "", "text", [], [1.0], {"a": 1}, "1,5 mm"]))


@st.composite
def random_case(draw) -> tuple[dict, list[str]]:
    """The quick case with one to four fields changed; and the fields changed."""
    raw = copy.deepcopy(BASE)
    changed = []
    for table, key in draw(st.lists(st.sampled_from(NUMERIC), min_size=1, max_size=4,
                                    unique=True)):
        default = DEFAULTS[table][key]
        raw.setdefault(table, {})[key] = draw(value_for(default))
        changed.append(f"{table}.{key}")
    if draw(st.booleans()):        # the lists of the study, too
        stresses = draw(st.lists(value_for(1e5), min_size=1, max_size=3))
        raw["study"]["normal_stresses_pa"] = stresses
        changed.append("study.normal_stresses_pa")
    return raw, changed


def _parse(raw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, "random.toml")


def _steps(case) -> list[float]:
    m = case.model
    dt = m.time.dt_s
    return [m.packing.max_time_s / case.packing_dt_s, m.compaction.max_time_s / dt,
            m.shear.distance_m / (m.shear.velocity_m_s * dt), m.output.record_every_steps]


@SETTINGS
@given(drawn=random_case())
def test_a_random_case_is_a_runnable_study_or_one_line_naming_the_field(drawn):
    raw, changed = drawn
    try:
        case = _parse(raw)
    except CaseError as error:
        event("refused")
        message = str(error)
        assert len(message.splitlines()) == 1, message
        assert message.startswith("random.toml: "), message
        # it names a field: one that was changed, or one whose bound depends on it
        assert any(name in message for name in changed) \
            or any(name in message for name in DEFAULT_FIELDS), message
        return
    event("accepted")
    assert all(math.isfinite(n) and 0 < n <= MAX_STEPS for n in _steps(case)), _steps(case)
    estimate = cost.study_estimate(case)
    assert math.isfinite(estimate.core_hours) and estimate.core_hours > 0
    # the decks of an accepted case are written (no figure the templates refuse)
    test = case.tests()[0]
    with tempfile.TemporaryDirectory() as folder:
        deck.write_test_decks(case, test, Path(folder))
        deck.write_pack_deck(case, test.specimen, Path(folder))
        for name in ("in.compact", "in.shear", "in.pack"):
            text = (Path(folder) / name).read_text()
            assert "nan" not in text.lower().split() and "inf" not in text.lower().split()


#: every field of the schema, dotted: a bound computed from the case may name a field the
#: draw did not change (the plate's mass bound names box.plate_mass_kg when σ changed)
DEFAULT_FIELDS = {f"{table}.{key}" for table, values in DEFAULTS.items() for key in values}


@SETTINGS
@given(text=st.text(min_size=1, max_size=12), kind=st.sampled_from(sorted(units._FORMS)))
def test_any_quantity_text_is_a_finite_number_or_a_value_error(text, kind):
    try:
        value = units.parse_quantity(text, kind)
    except ValueError as error:
        assert len(str(error).splitlines()) <= 1
        return
    assert isinstance(value, float) and math.isfinite(value)


@SETTINGS
@given(number=st.floats(1e-6, 1e6), prefix=st.sampled_from(sorted(units.PREFIXES)),
       kind=st.sampled_from(["length", "stress", "time", "force"]))
def test_a_prefix_is_its_power_of_ten_exactly_as_written(number, prefix, kind):
    symbol = {"length": "m", "stress": "Pa", "time": "s", "force": "N"}[kind]
    value = units.parse_quantity(f"{number!r} {prefix}{symbol}", kind)
    assert math.isclose(value, number * 10.0 ** units.PREFIXES[prefix], rel_tol=1e-12)


@settings(max_examples=40, deadline=None)
@given(junk=st.binary(min_size=1, max_size=6), where=st.sampled_from(["comment", "value", "start"]))
def test_a_case_file_with_bytes_of_another_encoding_is_one_line(junk, where):
    """A Latin-1 "é" in a comment ended in a UnicodeDecodeError's traceback."""
    text = QUICK.read_bytes()
    if where == "comment":
        text = text.replace(b"#", b"# " + junk, 1)
    elif where == "value":
        text = text.replace(b'"quick"', b'"qu' + junk + b'ick"', 1)
    else:
        text = junk + text
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "c.toml"
        path.write_bytes(text)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TimeStepWarning)
                load_case(path)
        except ShearboxError as error:
            assert len(str(error).splitlines()) == 1 and str(path) in str(error), str(error)
