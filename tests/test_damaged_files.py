"""Property-based tests of the readers: whatever happens to a run folder's file (cut off,
bytes of another encoding, rows copied or reordered, fields replaced, columns lost), it is
read as what it is or refused as damaged, in one line naming the file; never a traceback.

A series whose steps repeat or go back is damaged, not a longer shear: it was once
analysed as a critical state."""

from __future__ import annotations

import math
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from shearbox.storage import readers, runfolder
from shearbox.errors import ShearboxError

from analysis.synthetic import data_text, series_text, specimen_atoms

#: the examples are small files: a few dozen each keep the suite quick
SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def _series(n_rows: int = 40) -> str:
    d = np.linspace(0.0, 4e-3, n_rows)
    return series_text(d, 5e4 + 1e3 * np.sin(d * 3e3), 0.1 + 1e-2 * d, 1e5)


def _data() -> str:
    atoms = specimen_atoms(np.random.default_rng(3), n_columns=4, n_rows=3)
    return data_text(atoms, (-0.005, 0.205, -0.01, 0.12))


# --------------------------------------------------------------------------- damage
def _lines(text: str) -> list[str]:
    return text.splitlines()


@st.composite
def damaged(draw, text: str) -> bytes:
    """``text`` with one to three random kinds of damage."""
    lines = _lines(text)
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["cut", "bytes", "copy", "swap", "field", "drop", "blank",
                                     "column", "number"]))
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        if kind == "cut":                  # a killed writer: the file ends inside a line
            lines = lines[:i] + [lines[i][:draw(st.integers(0, len(lines[i])))]]
        elif kind == "copy":               # rows copied, anywhere
            j = draw(st.integers(0, len(lines) - 1))
            k = draw(st.integers(1, 20))
            lines = lines[:j] + lines[i:i + k] + lines[j:]
        elif kind == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "field":              # a field replaced by anything printable
            words = lines[i].replace(",", " ").split()
            if words:
                w = draw(st.integers(0, len(words) - 1))
                words[w] = draw(st.text(string.printable.strip(), max_size=8))
                sep = "," if "," in lines[i] else " "
                lines[i] = sep.join(words)
        elif kind == "number":             # a number that is not one a record holds
            words = lines[i].split(",") if "," in lines[i] else lines[i].split(" ")
            w = draw(st.integers(0, len(words) - 1))
            words[w] = draw(st.sampled_from(["nan", "inf", "-inf", "1e400", "-0", "1e-400",
                                             "9" * 30, "0x10", "1_000"]))
            lines[i] = ("," if "," in lines[i] else " ").join(words)
        elif kind == "drop":
            del lines[i]
        elif kind == "blank":
            lines.insert(i, draw(st.sampled_from(["", " ", "\t", "#", "# sphere"])))
        elif kind == "column":             # a header or section name changed
            lines[i] = lines[i].replace(draw(st.sampled_from(["step", "disp_m", "tau_pa",
                                                              "Atoms", "Velocities", "atoms",
                                                              "xlo"])), "x", 1)
    data = ("\n".join(lines) + draw(st.sampled_from(["\n", ""]))).encode()
    if draw(st.booleans()):                # bytes of another encoding, or none of any
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    return data


def _one_line_naming(error: Exception, path) -> None:
    message = str(error)
    assert isinstance(error, ShearboxError), repr(error)
    assert len(message.splitlines()) == 1, message
    assert str(path) in message, message


def _read_or_refused(path, data: bytes, read):
    """``read`` of ``data`` written to ``path``: what it read, or None when it refused the
    file in one line naming it."""
    path.write_bytes(data)
    try:
        return read(path)
    except ShearboxError as error:
        _one_line_naming(error, path)
        return None


# --------------------------------------------------------------------------- series
@SETTINGS
@given(data=damaged(_series()))
def test_a_damaged_series_is_read_as_it_is_or_refused_in_one_line(tmp_path, data):
    found = _read_or_refused(tmp_path / "shear.csv", data, readers.read_series)
    if found is None:
        return
    frame = found.frame
    # what is read is a series: every kept row has finite required values, its steps
    # strictly increase, and each problem is one line
    values = frame[list(readers.REQUIRED_SERIES_COLUMNS)].to_numpy(dtype=float)
    assert np.isfinite(values).all()
    if "step" in frame and len(frame) > 1:
        assert (np.diff(frame["step"].to_numpy()) > 0).all()
    assert all(len(p.splitlines()) == 1 for p in found.problems)
    assert found.truncated == bool(found.problems)


@SETTINGS
@given(start=st.integers(1, 30), count=st.integers(1, 200), reverse=st.booleans())
def test_rows_repeated_or_out_of_order_are_a_damaged_series(tmp_path, start, count, reverse):
    """Rows copied to the end (as a restart that wrote its records again would), in order
    or not, are refused naming the first line that goes back."""
    lines = _lines(_series(60))
    copied = lines[start:start + count]
    path = tmp_path / "shear.csv"
    path.write_text("\n".join(lines + (copied[::-1] if reverse else copied)) + "\n")
    with pytest.raises(runfolder.RunFolderError, match="damaged") as info:
        readers.read_series(path)
    _one_line_naming(info.value, path)
    assert f"line {len(lines) + 1}:" in str(info.value)


def test_two_hundred_copied_rows_are_not_a_critical_state(tmp_path):
    """The failure as it was found: 200 rows of shear.csv copied in reverse after its end
    were analysed as a critical state; the test is now skipped as damaged."""
    import warnings

    from shearbox.reduction import analysis

    from analysis.synthetic import make_run

    run = tmp_path / "run"
    make_run(run, laws={"spring": 20.0}, sigmas_kpa=(100, 200), seeds=(1,))
    folder = run / "tests" / "spring_n1500_s200_seed1"
    lines = _lines((folder / "shear.csv").read_text())
    (folder / "shear.csv").write_text("\n".join(lines + lines[100:300][::-1]) + "\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = analysis.analyze_run(run).results
    assert folder.name not in set(results["test_id"])
    assert any("damaged" in str(w.message) and folder.name in str(w.message) for w in caught)


def test_a_series_read_as_written_is_unchanged(tmp_path):
    path = tmp_path / "shear.csv"
    path.write_text(_series())
    found = readers.read_series(path)
    assert not found.problems and len(found.frame) == 40


def test_a_series_in_another_encoding_is_one_line(tmp_path):
    path = tmp_path / "shear.csv"
    path.write_bytes(_series().encode().replace(b"step", b"st\xe9p", 1))
    with pytest.raises(runfolder.RunFolderError, match="not UTF-8.*line 1, column 3"):
        readers.read_series(path)


# --------------------------------------------------------------------------- data files
@SETTINGS
@given(data=damaged(_data()))
def test_a_damaged_data_file_is_read_as_it_is_or_refused_in_one_line(tmp_path, data):
    found = _read_or_refused(tmp_path / "packed.data", data, readers.read_data_file)
    if found is None:
        return
    atoms = found.atoms
    assert atoms["id"].is_unique
    assert np.isfinite(atoms[["diameter_m", "x_m", "y_m"]].to_numpy(dtype=float)).all()
    for axis in ("x", "y"):
        lo, hi = found.box.get(f"{axis}lo"), found.box.get(f"{axis}hi")
        assert lo is None or (math.isfinite(lo) and math.isfinite(hi) and lo < hi)


def test_a_data_file_with_a_repeated_atom_is_refused(tmp_path):
    lines = _lines(_data())
    at = lines.index("Atoms # sphere") + 2
    path = tmp_path / "packed.data"
    path.write_text("\n".join(lines[:at + 1] + [lines[at]] + lines[at + 1:]) + "\n")
    with pytest.raises(runfolder.RunFolderError, match="appears twice|header says"):
        readers.read_data_file(path)


# --------------------------------------------------------------------------- JSON records
@pytest.mark.filterwarnings("ignore::UserWarning")   # an unreadable status.json is "not done"
@SETTINGS
@given(data=st.one_of(
    st.binary(max_size=60),
    st.text(max_size=60).map(str.encode),
    st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
                 lambda kids: st.lists(kids, max_size=3)
                 | st.dictionaries(st.sampled_from(["stages", "test_id", "law", "sigma_pa",
                                                    "n_particles", "x"]), kids, max_size=4),
                 max_leaves=8).map(lambda v: __import__("json").dumps(v).encode())))
def test_a_damaged_record_is_refused_in_one_line(tmp_path, data):
    for name, read in (("status.json", lambda f: runfolder.read_status(f, ("pack",))),
                       ("test.json", runfolder.read_test),
                       ("manifest.json", runfolder.read_manifest)):
        folder = tmp_path / name.split(".")[0]
        folder.mkdir(exist_ok=True)
        (folder / name).write_bytes(data)
        try:
            read(folder)
        except ShearboxError as error:
            _one_line_naming(error, folder / name)


def test_raw_records_whose_steps_repeat_are_refused_as_the_tidy_series_is(tmp_path):
    """One rule and one message for the engine's records and the series read back."""
    from shearbox.io import rawfiles

    def row(step):
        return " ".join(str(step) if name == "step" else "1.0" for name in rawfiles.RAW_COLUMNS)

    raw = tmp_path / "shear.raw"
    raw.write_text("\n".join(row(s) for s in (0, 10, 20, 10)) + "\n")
    with pytest.raises(runfolder.RunFolderError, match="damaged series: step 10 after step 20"):
        runfolder.raw_to_series(raw, {"width_m": 0.2, "thickness_m": 0.01},
                                sliding_available=True)
