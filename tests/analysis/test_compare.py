"""`shearbox compare` on synthetic run folders: what it pools, what it refuses, and its
figures against an independent per-specimen calculation."""

import math
import shutil

import numpy as np
import pytest

from shearbox import cli
from shearbox.reduction import statistics
from shearbox.studies import compare

from .synthetic import make_run, write_case

SIGMAS = (100, 200, 300, 400)


@pytest.fixture(autouse=True)
def with_compare(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", {"compare": "pool run folders"})


def _folder(path, phi, seeds=(1, 2, 3), **overrides):
    make_run(path, laws={"spring": phi}, sigmas_kpa=SIGMAS, seeds=seeds, data_files=False)
    write_case(path, overrides)
    return path


def _phi_by_hand(run):
    """phi through the origin per seed, from the folders' own results (numpy only)."""
    res = run.results
    out = {}
    for seed, g in res.groupby("seed"):
        s, t = g["sigma_kpa"].to_numpy(float), g["tau_f_kpa"].to_numpy(float)
        out[seed] = math.degrees(math.atan(float(s @ t) / float(s @ s)))
    return out


def test_pools_two_velocities_and_pairs_by_specimen(tmp_path):
    slow = _folder(tmp_path / "slow", 20.0, **{"shear.velocity_m_s": 0.005})
    fast = _folder(tmp_path / "fast", 19.0, **{"shear.velocity_m_s": 0.015})
    pooled = compare.pool([slow, fast], ["shear.velocity_m_s"])
    assert pooled.varied == ["shear.velocity_m_s"] and len(pooled.results) == 24
    found = compare.compare(pooled)
    assert len(found.specimens) == 6 and not found.left_out
    # independently: each folder's per-seed phi, then the paired t-interval by hand
    from shearbox.reduction import analysis
    a = _phi_by_hand(analysis.analyze_run(slow))
    b = _phi_by_hand(analysis.analyze_run(fast))
    d = np.array([a[s] - b[s] for s in (1, 2, 3)])
    half = 4.302653 * d.std(ddof=1) / math.sqrt(3)       # t(0.975, 2)
    row = found.pairs.iloc[0]
    assert row["setting_a"] == "shear.velocity_m_s=0.005" and row["n"] == 3
    assert row["mean_deg"] == pytest.approx(d.mean())
    assert (row["low_deg"], row["high_deg"]) == pytest.approx((d.mean() - half, d.mean() + half),
                                                              abs=1e-5)
    assert row["mean_deg"] == pytest.approx(1.0, abs=0.3)     # 20 against 19 degrees
    interval = found.intervals.set_index("setting").loc["shear.velocity_m_s=0.005"]
    expected = statistics.mean_interval(list(a.values()))
    assert (interval["specimens"], interval["mean_deg"]) == (3, pytest.approx(expected.mean))


def test_refuses_folders_that_differ_in_a_setting_not_named(tmp_path):
    slow = _folder(tmp_path / "slow", 20.0, **{"shear.velocity_m_s": 0.005})
    fast = _folder(tmp_path / "fast", 19.0, **{"shear.velocity_m_s": 0.015, "time.dt_s": 5e-7})
    with pytest.raises(compare.CompareError) as caught:
        compare.pool([slow, fast], [])
    message = str(caught.value)
    assert f"shear.velocity_m_s: {slow} = 0.005; {fast} = 0.015" in message
    assert f"time.dt_s: {slow} = 4e-07; {fast} = 5e-07" in message
    # naming the velocity is not enough: the time step still differs
    with pytest.raises(compare.CompareError, match="time.dt_s") as caught:
        compare.pool([slow, fast], ["shear.velocity_m_s"])
    assert "shear.velocity_m_s:" not in str(caught.value)
    # naming the table admits all its keys
    assert compare.pool([slow, fast], ["shear", "time"]).varied == ["shear.velocity_m_s",
                                                                    "time.dt_s"]


def test_pools_other_seeds_without_naming_anything(tmp_path):
    first = _folder(tmp_path / "a", 20.0, seeds=(1, 2), **{"study.seeds": [1, 2]})
    second = _folder(tmp_path / "b", 20.0, seeds=(3,),
                     **{"study.seeds": [3], "output.visual_tests": []})
    found = compare.compare(compare.pool([first, second]))
    assert list(found.intervals["specimens"]) == [3] and found.pairs.empty


def test_refuses_a_test_twice_and_an_unknown_key(tmp_path):
    one = _folder(tmp_path / "one", 20.0)
    shutil.copytree(one, tmp_path / "two")
    with pytest.raises(compare.CompareError, match="more than one folder"):
        compare.pool([one, tmp_path / "two"])
    with pytest.raises(compare.CompareError, match="--compare shear.velocity_mm_s: no such"):
        compare.pool([one], ["shear.velocity_mm_s"])


def test_a_specimen_short_of_a_load_is_left_out(tmp_path):
    run = _folder(tmp_path / "run", 20.0)
    shutil.rmtree(run / "tests" / "spring_n1500_s300_seed2")
    found = compare.compare(compare.pool([run]))
    assert list(found.specimens["specimen"]) == ["n1500-s1", "n1500-s3"]
    assert len(found.left_out) == 1 and "n1500-s2" in found.left_out[0]


def test_the_command_prints_refuses_and_writes(tmp_path, capsys):
    slow = _folder(tmp_path / "slow", 20.0, **{"shear.velocity_m_s": 0.005})
    fast = _folder(tmp_path / "fast", 19.0, **{"shear.velocity_m_s": 0.015})
    assert cli.main(["compare", str(slow), str(fast)]) == 2
    assert "differ in more than the compared settings" in capsys.readouterr().err
    out = tmp_path / "out"
    assert cli.main(["compare", str(slow), str(fast), "--compare", "shear.velocity_m_s",
                     "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "## Paired differences" in text and "| spring | 1500 |" in text
    for name in ("compare_specimens.csv", "compare_intervals.csv", "compare_pairs.csv"):
        assert (out / name).exists()


def test_pairs_two_laws_on_the_same_specimens(tmp_path):
    run = tmp_path / "run"
    make_run(run, laws={"spring": 20.0, "distance": 25.0}, sigmas_kpa=SIGMAS, seeds=(1, 2, 3),
             data_files=False)
    write_case(run)
    found = compare.compare(compare.pool([run], ["law"]))
    row = found.pairs.iloc[0]
    assert (row["setting_a"], row["setting_b"], row["n"]) == ("law=distance", "law=spring", 3)
    assert row["mean_deg"] == pytest.approx(5.0, abs=0.5)
    assert set(found.intervals["setting"]) == {"law=distance", "law=spring"}


def test_rate_fits_over_three_velocities(tmp_path, capsys):
    folders = []
    for velocity, phi in ((0.005, 20.0), (0.015, 19.5), (0.03, 18.75)):  # -0.05 deg per mm/s
        folders.append(_folder(tmp_path / f"v{velocity:g}", phi,
                               **{"shear.velocity_m_s": velocity}))
    found = compare.compare(compare.pool(folders, ["shear.velocity_m_s"]))
    fits = compare.rate_fits(found, 5.0, 1.0).set_index("model")
    assert fits.loc["linear in V", "specimens"] == 3
    assert fits.loc["linear in V", "slope"] == pytest.approx(-0.05, abs=0.02)
    assert cli.main(["compare", *map(str, folders), "--compare", "shear.velocity_m_s"]) == 0
    assert "## Rate laws" in capsys.readouterr().out


def test_specimens_packed_on_different_rank_counts_are_not_paired(tmp_path):
    """Two folders whose specimen n300-s1 was poured on 2 and on 1 MPI rank(s) (one read
    from its status, one from its log.pack's processor grid) hold two specimens, not one."""
    for name, ranks, how in (("a", 2, "status"), ("b", 1, "log")):
        folder = tmp_path / name / "specimens" / "n300-s1"
        folder.mkdir(parents=True)
        (folder / "packed.data").write_text("packed\n")
        if how == "status":
            (folder / "status.json").write_text(
                '{"stages": {"pack": "done"}, "np_ranks": {"pack": %d}}' % ranks)
        else:
            (folder / "log.pack").write_text(f"  {ranks} by 1 by 1 MPI processor grid\n")
    with pytest.raises(compare.CompareError, match="different MPI rank counts"):
        compare._same_specimens([tmp_path / "a", tmp_path / "b"])
    # the same count both ways is one specimen
    (tmp_path / "b" / "specimens" / "n300-s1" / "log.pack").write_text(
        "  2 by 1 by 1 MPI processor grid\n")
    compare._same_specimens([tmp_path / "a", tmp_path / "b"])
