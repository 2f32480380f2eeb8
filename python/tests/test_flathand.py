"""Tests of the Python package flathand (the bindings in python/src/lib.rs).

The physics checks here are computed with numpy from the returned arrays and the hand's numbers,
not by the library's verification: a plan whose forces, signs or column order were wrong fails them.
"""

import csv
import json
import os
import pathlib
import shutil

import numpy as np
import pytest

import flathand

ROOT = pathlib.Path(__file__).resolve().parents[2]
HANDS = ROOT / "hands"
G = 9.81


@pytest.fixture(scope="module")
def example6():
    return flathand.plan(str(HANDS / "special_hand.toml"))


@pytest.fixture(scope="module")
def disc():
    return flathand.plan(HANDS / "planar_disc.toml")


def test_done_when_shape(example6):
    # The acceptance line: p.trajectory['f3_z'].shape == (1001,).
    assert example6.trajectory["f3_z"].shape == (1001,)
    assert example6.trajectory["f3_z"].dtype == np.float64
    assert example6.structure == "special_hand"
    assert example6.columns[0] == "t"
    assert list(example6.trajectory) == example6.columns
    t = example6.trajectory["t"]
    assert t[0] == 0.0 and t[-1] == 1.0
    assert np.all(np.diff(t) > 0)


def test_object_newton_equation_from_the_arrays(example6):
    # m p̈_o = −m g e_z + Σ f_i (docs/output-contract.md), evaluated here with numpy.
    tr, m = example6.trajectory, example6.hand["object"]["mass"]
    fingers = len(example6.hand["fingers"])
    for k, axis in enumerate("xyz"):
        total = sum(tr[f"f{i}_{axis}"] for i in range(1, fingers + 1))
        lhs = m * tr[f"{axis}_o_ddot"] + (m * G if axis == "z" else 0.0)
        assert np.max(np.abs(lhs - total)) < 1e-9 * m * G, axis
    # gravity is carried: the vertical forces add up to about m g at rest
    total_z = sum(tr[f"f{i}_z"] for i in range(1, fingers + 1))
    assert abs(total_z[0] - m * G) < 1e-9


def test_derivative_columns_are_derivatives(example6):
    tr = example6.trajectory
    t = tr["t"]
    for name in ["x_o", "z_o", "phi", "q1_1", "q3_2", "sigma1_2"]:
        numeric = np.gradient(tr[name], t, edge_order=2)
        scale = max(1e-9, np.max(np.abs(tr[name + "_dot"])))
        assert np.max(np.abs(numeric - tr[name + "_dot"])) < 1e-4 * scale, name


def test_joint_torque_from_the_arrays(example6):
    # τ_i1 = M_i1 (q̈_i1 + g) + f_iz with M_i1 = m_i1 + m_i2 + m_i3 + m_tip (output contract).
    tr, finger = example6.trajectory, example6.hand["fingers"][0]
    mass = sum(finger["segment_masses"]) + finger["tip_mass"]
    expected = mass * (tr["q1_1_ddot"] + G) + tr["f1_z"]
    assert np.max(np.abs(expected - tr["tau1_1"])) < 1e-12 * np.max(np.abs(expected))


def test_torques_are_the_tau_columns(example6):
    torques = example6.torques
    assert list(torques)[0] == "t"
    assert len(torques) == 1 + 15
    for name, values in torques.items():
        assert name == "t" or name.startswith("tau")
        np.testing.assert_array_equal(values, example6.trajectory[name])


def test_kinematic_structure_has_no_torques():
    plan = flathand.plan(HANDS / "sphere_three_planes.toml")
    assert plan.torques == {}
    assert "tau1_1" not in plan.trajectory


def test_report_and_hand_dicts(example6):
    report = example6.report
    assert report["passed"] is True
    assert report["structure"] == "special_hand"
    assert report["samples"] == 1001
    assert {c["name"] for c in report["checks"]} >= {"newton_euler_force", "newton_euler_moment"}
    # minimum-norm forces of Example 6: finger 3 pulls (misprint 9); reported, not hidden
    assert [c["pushes_everywhere"] for c in report["contact_forces"]] == [True, True, False]
    hand = example6.hand
    assert hand["structure"] == "special_hand"
    assert hand["motion"]["samples"] == 1001
    assert hand["object"]["inertia"] == pytest.approx([0.0008] * 3)


def test_toml_string_dict_and_path_plan_alike(example6):
    text = (HANDS / "special_hand.toml").read_text()
    from_text = flathand.plan(text)
    from_dict = flathand.plan(example6.hand)
    for other in (from_text, from_dict):
        assert other.columns == example6.columns
        for name in ("x_o", "f3_z", "tau2_4", "q1_5"):
            np.testing.assert_array_equal(other.trajectory[name], example6.trajectory[name])


def test_write_then_files_match_and_verify(example6, tmp_path):
    out = tmp_path / "plan"
    example6.write(out)
    assert sorted(os.listdir(out)) == sorted(
        [".flathand-plan.json", "plan.json", "report.json", "torques.csv", "trajectory.csv"]
    )
    with open(out / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == example6.columns
    values = np.array(rows[1:], dtype=float)
    for j, name in enumerate(example6.columns):
        np.testing.assert_array_equal(values[:, j], example6.trajectory[name])
    assert json.loads((out / "plan.json").read_text()) == example6.hand
    report = flathand.verify(out)
    assert report["passed"] is True
    assert report["samples"] == 1001
    # again into the directory flathand wrote: allowed
    example6.write(str(out))


def test_verify_finds_a_tampered_force(disc, tmp_path):
    out = tmp_path / "disc"
    disc.write(out)
    path = out / "trajectory.csv"
    with open(path) as f:
        rows = list(csv.reader(f))
    j = rows[0].index("f1_z")
    for row in rows[1:]:
        row[j] = repr(float(row[j]) * 1.01)
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    report = flathand.verify(out)
    assert report["passed"] is False
    failed = {c["name"] for c in report["checks"] if not c["passed"]}
    assert "newton_euler_force" in failed
    # a looser tolerance scale does not hide a 1 % force error either
    assert flathand.verify(out, tolerance_scale=10.0)["passed"] is False


def test_verify_unusable_directory(tmp_path):
    with pytest.raises(ValueError, match="is not a directory"):
        flathand.verify(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises((ValueError, OSError), match="plan.json"):
        flathand.verify(tmp_path / "empty")


def test_write_refuses_a_foreign_directory(disc, tmp_path):
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("keep me")
    with pytest.raises(ValueError, match="refusing to write"):
        disc.write(foreign)
    assert os.listdir(foreign) == ["mine.txt"]
    assert (foreign / "mine.txt").read_text() == "keep me"


def test_bad_input_is_a_value_error_naming_the_field():
    text = (HANDS / "planar_disc.toml").read_text().replace("radius = 0.05", "radius = -0.05")
    with pytest.raises(ValueError, match=r"object\.radius") as error:
        flathand.plan(text)
    assert "\n" not in str(error.value)
    assert not isinstance(error.value, flathand.InfeasibleError)
    with pytest.raises(ValueError, match="structure"):
        flathand.plan({"structure": "no_such_hand"})
    with pytest.raises(ValueError, match="samples"):
        flathand.plan(text.replace("radius = -0.05", "radius = 0.05").replace(
            "samples = 1001", "samples = \"many\""))


def test_missing_file_and_wrong_type():
    with pytest.raises(FileNotFoundError, match="no_such_hand.toml"):
        flathand.plan("no_such_hand.toml")
    with pytest.raises(TypeError, match="hand must be"):
        flathand.plan(42)


def test_infeasible_is_its_own_exception():
    with pytest.raises(flathand.InfeasibleError, match=r"infeasible contact forces at t = ") as e:
        flathand.plan(HANDS / "planar_disc_infeasible.toml")
    assert isinstance(e.value, ValueError)
    assert "planar_disc_infeasible.toml" in str(e.value)
    assert "\n" not in str(e.value)


def test_verification_error_type():
    assert issubclass(flathand.VerificationError, RuntimeError)
    assert not issubclass(flathand.VerificationError, ValueError)
    assert flathand.VerificationError.__module__ == "flathand"


def test_at_matches_the_samples(example6):
    t = example6.trajectory["t"]
    row = example6.at(float(t[500]))
    assert list(row) == example6.columns
    assert row["x_o"] == example6.trajectory["x_o"][500]
    between = example6.at(0.5005)
    assert min(example6.trajectory["z_o"][500:502]) <= between["z_o"]
    assert between["z_o"] <= max(example6.trajectory["z_o"][500:502])
    with pytest.raises(ValueError, match="outside the plan"):
        example6.at(1.5)


def test_plan_many_in_order_and_identical(example6):
    hands = [HANDS / "special_hand.toml", HANDS / "planar_disc.toml"] * 3
    plans = flathand.plan_many(hands)
    assert [p.structure for p in plans] == ["special_hand", "planar_disc"] * 3
    np.testing.assert_array_equal(plans[4].trajectory["f3_z"], example6.trajectory["f3_z"])
    one_thread = flathand.plan_many(hands[:2], threads=1)
    np.testing.assert_array_equal(one_thread[0].trajectory["tau3_5"], example6.trajectory["tau3_5"])
    assert flathand.plan_many([]) == []


def test_plan_many_errors_name_the_hand():
    hands = [HANDS / "planar_disc.toml", HANDS / "planar_disc_infeasible.toml"]
    with pytest.raises(flathand.InfeasibleError, match=r"^hands\[1\]: "):
        flathand.plan_many(hands, threads=2)
    with pytest.raises(FileNotFoundError, match=r"^hands\[0\]: "):
        flathand.plan_many(["missing.toml"])
    with pytest.raises(ValueError, match="threads"):
        flathand.plan_many(hands, threads=0)


def test_analyze():
    unicycle = flathand.analyze("unicycle")
    assert unicycle["growth_vector"] == [2, 3]
    assert unicycle["rank_condition"] is True
    assert unicycle["point"] == pytest.approx([0.1, 0.2, 0.3])
    trailers = flathand.analyze("n_trailer", params={"trailers": 2}, at=[0.0] * 6)
    assert trailers["parameters"]["trailers"] == 2
    assert trailers["dimension"] == 6
    assert trailers["growth_vector"][-1] == 6
    assert trailers["degree_of_nonholonomy"] == len(trailers["growth_vector"])
    assert all(len(b["value"]) == 6 for b in trailers["brackets"])
    with pytest.raises(ValueError, match="unknown system"):
        flathand.analyze("no_such_system")
    with pytest.raises(ValueError, match=r"^invalid `at`: has 2 coordinates"):
        flathand.analyze("unicycle", at=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"^invalid `params\[\"speed\"\]`"):
        flathand.analyze("unicycle", params={"speed": 1.0})


def test_to_pandas(example6):
    pandas = pytest.importorskip("pandas")
    frame = example6.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == example6.columns
    assert frame.shape == (1001, len(example6.columns))
    np.testing.assert_array_equal(frame["f3_z"].to_numpy(), example6.trajectory["f3_z"])


def test_docstrings_and_stubs():
    for item in (flathand.plan, flathand.plan_many, flathand.verify, flathand.analyze,
                 flathand.Plan, flathand.Plan.write, flathand.Plan.to_pandas):
        assert item.__doc__ and len(item.__doc__) > 40, item
    package = pathlib.Path(flathand.__file__).parent
    assert (package / "py.typed").exists()
    stubs = (package / "_native.pyi").read_text()
    for name in ("def plan(", "def plan_many(", "def verify(", "def analyze(", "class Plan"):
        assert name in stubs
