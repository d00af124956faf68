"""Muscle.force / contraction / stiffness: the CLI's numbers, broadcasting, errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import bpm_design as bd
from conftest import read_csv


def proto(row: dict) -> str:
    b = row.get("bladder_cm") or "2.0"
    return f"n{row['n']}_D{row['d_o_cm']}_E{row['end_cm']}_B{b}"


@pytest.mark.parametrize("model", bd.MODELS)
def test_force_equals_bpm_predict_on_the_thesis_isometric_table(bpm, root, model):
    data = root / "tests/data/isometric_force.csv"
    out = bpm("predict", "--data", data, "--model", model).stdout
    rows = read_csv(out)
    assert len(rows) == 24
    for r in rows:
        m = bd.Muscle.prototype(proto(r))
        f = m.force(float(r["pressure_kpa"]) * 1e3, float(r["length_cm"]) / 100, model=model)
        # bpm predict reports max(F, 0) with three decimals: the same digits.
        assert f"{max(f, 0.0):.3f}" == r["predicted_force_n"], (r, f)


def test_force_band_equals_bpm_predict_band(bpm, root):
    """Muscle.force(band=0.9) gives the band of `bpm predict --band "90 %"` (issue 24)."""
    data = root / "tests/data/isometric_force.csv"
    rows = read_csv(bpm("predict", "--data", data, "--band", "90 %").stdout)
    assert len(rows) == 24
    for r in rows:
        m = bd.Muscle.prototype(proto(r))
        p, l = float(r["pressure_kpa"]) * 1e3, float(r["length_cm"]) / 100
        f, lo, hi = m.force(p, l, band=0.9)
        assert lo < f < hi
        assert f"{lo:.3f}" == r["force_lo_n"] and f"{hi:.3f}" == r["force_hi_n"], (r, lo, hi)
    # Arrays broadcast, and a wider level gives a wider band.
    m = bd.Muscle.prototype("n2_D1.9_E2.5_B2.0")
    f, lo, hi = m.force(207e3, np.array([0.26, 0.30]), band=0.99)
    assert lo.shape == (2,) and np.all(hi - lo > 0)
    _, lo90, hi90 = m.force(207e3, np.array([0.26, 0.30]), band=0.9)
    assert np.all(hi - lo > hi90 - lo90)
    with pytest.raises(bd.ModelError):
        m.force(207e3, 0.3, band=1.5)


def test_envelope_equals_bpm_predict_envelope(bpm, tmp_path):
    """Muscle.envelope says what `bpm predict` says of a state outside the validated ranges."""
    data = tmp_path / "out.csv"
    data.write_text("n,d_o_cm,end_cm,pressure_kpa,length_cm\n2,1.9,2.5,300,30\n2,1.9,2.5,207,30\n")
    rows = read_csv(bpm("predict", "--data", data).stdout)
    m = bd.Muscle.prototype("n2_D1.9_E2.5_B2.0")
    assert m.envelope(300e3, 0.30) == rows[0]["envelope"] and "pressure 300 kPa" in rows[0]["envelope"]
    assert m.envelope(207e3, 0.30) is None and rows[1]["envelope"] == ""
    assert m.envelope(np.array([207e3, 300e3]), 0.30)[0] is None


def test_force_equals_bpm_predict_for_a_muscle_file_on_a_grid(bpm, root, tmp_path):
    m = bd.Muscle.prototype("n2_D1.9_E1.3_B2.0")
    muscle = tmp_path / "m.toml"
    muscle.write_text(m.to_toml())
    assert bd.Muscle.from_toml(muscle) == m
    lo, hi = m.length_range_m()
    lengths = np.linspace(lo + 0.01, hi - 0.001, 7)
    pressures = np.array([0.0, 50e3, 125e3, 207e3, 300e3])
    pts = tmp_path / "pts.csv"
    with open(pts, "w") as f:
        f.write("length_m,pressure_kpa\n")
        for p in pressures:
            for l in lengths:
                f.write(f"{float(l)!r},{float(p) / 1e3!r}\n")
    rows = read_csv(bpm("predict", "--muscle", muscle, "--data", pts).stdout)
    grid = m.force(pressures[:, None], lengths[None, :])
    assert grid.shape == (5, 7)
    got = [f"{max(x, 0.0):.3f}" for x in grid.reshape(-1)]
    assert got == [r["predicted_force_n"] for r in rows]


def test_contraction_equals_bpm_validate_on_the_thesis_concentric_table(bpm, root):
    table = read_csv((root / "tests/data/concentric_contraction.csv").read_text())
    csv_out = bpm("validate", "--format", "csv", "--model", "force-based").stdout
    lines = [l.split(",") for l in csv_out.splitlines()
             if l.startswith("concentric,") and ",force-based," in l]
    rows = json.loads(bpm("validate", "--format", "json", "--model", "force-based").stdout)
    assert len(lines) == len(table) == len(rows["concentric"])
    for r, line, row in zip(table, lines, rows["concentric"]):
        # The turns the row's muscle had: as built from its deflated length where its group
        # gave them (`as_built_turns`), the code's n otherwise.
        n = row.get("as_built_turns", r["n"])
        b = r.get("bladder_cm") or "2.0"
        m = bd.Muscle.prototype(f"n{n}_D{r['d_o_cm']}_E{r['end_cm']}_B{b}")
        c = m.contraction(float(r["supply_kpa"]) * 1e3, float(r["mass_kg"]),
                          deflated_length_m=float(r["deflated_length_cm"]) / 100)
        assert f"{c * 100:.3f}" == line[5], (r, c, line)


def test_validate_equals_bpm_validate_json(bpm):
    cli = json.loads(bpm("validate", "--format", "json").stdout)
    assert bd.validate() == cli
    one = bd.validate(models=["force-based"])
    assert one == json.loads(bpm("validate", "--format", "json", "--model", "force-based").stdout)
    floor = bd.validate(models=["force-based"], floor=True)
    cli = json.loads(bpm("validate", "--floor", "--format", "json", "--model", "force-based").stdout)
    assert floor == cli and "floor" not in one
    assert floor["floor"]["concentric"]["minimax_abs_bias_cm"] > 0.5
    assert len(floor["floor"]["ends"]) == 26


def test_broadcasting_shapes():
    m = bd.Muscle.prototype("n2_D1.9_E1.3_B2.0")
    assert type(m.force(200e3, 0.3)) is float and type(m.contraction(207e3, 4.6)) is float
    assert type(m.force(np.array(200e3), np.array(0.3))) is float
    assert m.force([1e5, 2e5], 0.3).shape == (2,)
    assert m.force(np.full((3, 1), 2e5), np.linspace(0.25, 0.32, 4)).shape == (3, 4)
    assert m.force(np.full((2, 3, 1), 2e5), np.full((1, 5), 0.3)).shape == (2, 3, 5)
    assert m.force(np.zeros((0,)), 0.3).shape == (0,)
    # Every element of a broadcast grid is the scalar call.
    p, l = np.array([[1e5], [2e5]]), np.array([0.26, 0.30])
    grid = m.force(p, l)
    for i in range(2):
        for j in range(2):
            assert grid[i, j] == m.force(p[i, 0], l[j])
    # Non-contiguous and integer inputs.
    big = np.linspace(0.25, 0.32, 20)[::3]
    assert np.array_equal(m.force(2e5, big), m.force(2e5, np.ascontiguousarray(big)))
    assert m.force(200000, 0.3) == m.force(200e3, 0.3)
    k = m.stiffness(np.array([[1e5], [2e5]]), np.array([0.26, 0.28, 0.30]))
    assert k.shape == (2, 3) and np.all(np.isfinite(k))
    c = m.contraction(np.array([150e3, 207e3]), np.array([[2.3], [4.6]]))
    assert c.shape == (2, 2)
    full = m.contraction(207e3, 4.6, full_output=True)
    assert set(full) == {"contraction_m", "length_m", "lifts", "at_limit"}
    with pytest.raises(bd.InputError, match="cannot broadcast"):
        m.force(np.zeros(3), np.zeros(4))


def test_thread_count_does_not_change_results():
    m = bd.Muscle.prototype("n3_D1.9_E2.5_B2.0")
    lo, hi = m.length_range_m()
    rng = np.random.default_rng(1)
    p, l = rng.uniform(0, 300e3, 50_000), rng.uniform(lo, hi, 50_000)
    try:
        bd.set_threads(1)
        one = m.force(p, l)
        bd.set_threads(2)
        two = m.force(p, l)
    finally:
        bd.set_threads(None)
    assert np.array_equal(one, two)


def test_model_errors_name_the_point_and_range():
    m = bd.Muscle.prototype("n2_D1.9_E1.3_B2.0")
    with pytest.raises(bd.ModelError, match=r"point 2 .*length 50\.00 cm is outside the reachable range"):
        m.force([1e5, 1e5, 1e5, 1e5], [0.3, 0.3, 0.5, 0.6])
    with pytest.raises(bd.ModelError, match="must be finite and not negative"):
        m.force(-1.0, 0.3)
    with pytest.raises(bd.ModelError):
        m.force(float("nan"), 0.3)
    f = m.force([1e5, 1e5], [0.3, 0.6], errors="nan")
    assert math.isfinite(f[0]) and math.isnan(f[1])
    with pytest.raises(bd.InputError, match="unknown model \"nope\"; valid models"):
        m.force(1e5, 0.3, model="nope")
    with pytest.raises(bd.InputError, match="motion"):
        m.force(1e5, 0.3, motion="sideways")
    with pytest.raises(bd.InputError, match='"raise" or "nan"'):
        m.force(1e5, 0.3, errors="ignore")
    with pytest.raises(bd.ModelError, match="n_g"):
        m.stiffness(1e5, 0.3, n_g=2.0)
    with pytest.raises(bd.ModelError, match="mass_kg"):
        m.contraction(207e3, -1.0)
    with pytest.raises(bd.InputError, match="not numbers"):
        m.force("high", 0.3)


def test_muscle_constructors_and_their_errors(tmp_path):
    m = bd.Muscle.prototype("n2_D1.9_E1.3_B2.0")
    assert m.turns == 2 and abs(m.d_o_m - 0.019) < 1e-15 and abs(m.end_diameter_m - 0.013) < 1e-15
    assert abs(m.bladder_diameter_m - 0.02) < 1e-15
    assert m.to_dict()["braid"]["turns"] == 2
    fam = bd.Muscle.family("doumit-pet", turns=3, d_o_m=0.0145, end_diameter_m=0.0087)
    assert fam.turns == 3 and abs(fam.d_o_m - 0.0145) < 1e-12
    same = bd.Muscle.family(m, turns=2, d_o_m=0.019, end_diameter_m=0.013)
    assert abs(same.cone_generator_m - m.cone_generator_m) < 1e-12
    with pytest.raises(bd.InputError, match='unknown part "X1"; e.g. n2_D1.9_E1.3_B2.0'):
        bd.Muscle.prototype("n2_X1")
    with pytest.raises(bd.ModelError, match="end_diameter_m"):
        bd.Muscle.prototype("n2_D1.9_E6_B2.0")
    bad = m.to_toml().replace("turns = 2.0", "turns = -2.0")
    with pytest.raises(bd.ModelError, match="braid.turns"):
        bd.Muscle.from_toml_str(bad, "bad.toml")
    with pytest.raises(bd.SpecError) as e:
        bd.Muscle.from_toml_str("[braid]\nturns = \n", "broken.toml")
    assert e.value.file == "broken.toml" and e.value.line == 2
    with pytest.raises(bd.InputError, match="cannot read"):
        bd.Muscle.from_toml(tmp_path / "missing.toml")
    with pytest.raises(TypeError):
        bd.Muscle(42)
