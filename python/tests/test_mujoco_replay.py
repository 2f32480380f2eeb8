"""The MuJoCo model of a plan (Plan.to_mjcf, flathand export-mjcf) and the replay of
examples/mujoco_replay.py, against the errors documented in docs/mujoco.md."""

import importlib.util
import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import flathand

mujoco = pytest.importorskip("mujoco")

ROOT = pathlib.Path(__file__).resolve().parents[2]
HANDS = ROOT / "hands"

# docs/mujoco.md: Example 6 with friction cones (hands/special_hand_friction.toml) stays within
# 1 mm and 1° of the plan in MuJoCo (measured 0.17 mm and 0.13°).
POSITION_BOUND_M = 1e-3
ORIENTATION_BOUND_RAD = math.radians(1.0)


def load_replay():
    spec = importlib.util.spec_from_file_location("mujoco_replay", ROOT / "examples/mujoco_replay.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def replay():
    return load_replay()


@pytest.fixture(scope="module")
def friction_replay(replay, tmp_path_factory):
    out = tmp_path_factory.mktemp("friction")
    return replay.replay(str(HANDS / "special_hand_friction.toml"), str(out)), out


def test_model_masses_friction_and_start(tmp_path):
    plan = flathand.plan(HANDS / "special_hand_friction.toml")
    model = mujoco.MjModel.from_xml_string(plan.to_mjcf())
    hand = plan.hand
    assert model.body_mass[model.body("object").id] == pytest.approx(hand["object"]["mass"])
    assert model.body_inertia[model.body("object").id] == pytest.approx(hand["object"]["inertia"])
    for i, finger in enumerate(hand["fingers"], start=1):
        # joint 1 moves M_i1 = m_i1 + m_i2 + m_i3 + m_tip (docs/output-contract.md)
        moved = sum(finger["segment_masses"]) + finger["tip_mass"]
        assert model.body_subtreemass[model.body(f"finger{i}_1").id] == pytest.approx(moved)
        tip = model.geom(f"tip{i}")
        assert tip.size[0] == finger["tip_radius"]
        assert tip.friction[0] == hand["forces"]["friction"]
        assert model.joint(f"q{i}_1").axis.tolist() == [0, 0, 1]
        assert model.joint(f"q{i}_3").axis.tolist() == [1, 0, 0]
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    tr = plan.trajectory
    # the keyframe is the plan's first sample: the tips touch the object (distance 0)
    for i in range(1, len(hand["fingers"]) + 1):
        tip = data.xpos[model.body(f"tip{i}").id]
        assert tip == pytest.approx([tr[f"d{i}_{a}"][0] for a in "xyz"], abs=1e-12)
        gap = np.linalg.norm(tip - data.xpos[model.body("object").id])
        assert gap == pytest.approx(hand["object"]["radius"] + hand["fingers"][i - 1]["tip_radius"])
    assert model.opt.gravity.tolist() == [0, 0, -9.81]


def test_planar_disc_model():
    plan = flathand.plan(HANDS / "planar_disc.toml")
    model = mujoco.MjModel.from_xml_string(plan.to_mjcf())
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    tr = plan.trajectory
    for i in (1, 2):
        tip = data.xpos[model.body(f"tip{i}").id]
        assert tip[[0, 2]] == pytest.approx([tr[f"d{i}_x"][0], tr[f"d{i}_z"][0]], abs=1e-12)
        assert tip[1] == 0.0
    # φ about +y turns +z towards +x (docs/output-contract.md)
    data.qpos[model.joint("phi_o").qposadr[0]] = 0.3
    mujoco.mj_forward(model, data)
    z_axis = data.xmat[model.body("object").id].reshape(3, 3)[:, 2]
    assert z_axis == pytest.approx([math.sin(0.3), 0.0, math.cos(0.3)])


def test_kinematic_structures_have_no_model():
    plan = flathand.plan(HANDS / "sphere_three_planes.toml")
    with pytest.raises(ValueError, match="structure"):
        plan.to_mjcf()


def test_friction_cone_replay_within_the_documented_error(friction_replay):
    result, out = friction_replay
    assert json.loads((out / "replay.json").read_text()) == result
    assert result["max_position_error_m"] <= POSITION_BOUND_M
    assert result["max_orientation_error_rad"] <= ORIENTATION_BOUND_RAD
    # the engine's contact forces carry the object: their sum is the plan's (the object's
    # weight and acceleration) to a few percent of the weight
    assert result["rms_total_force_error_N"] < 0.05 * result["object_weight_N"]
    for contact in result["contacts"]:
        assert contact["measured_max_normal_force_N"] > 0.2
    assert result["steps"] == 2000


def test_min_norm_replay_drops_the_object(replay, tmp_path):
    # finger 3 pulls in the minimum-norm plan (misprint 9): a MuJoCo contact cannot pull, and the
    # ball does not follow the plan
    result = replay.replay(str(HANDS / "special_hand.toml"), str(tmp_path))
    assert result["force_method"] == "min_norm"
    pulling = result["contacts"][2]
    assert pulling["planned_min_normal_force_N"] < 0.0
    assert pulling["measured_min_normal_force_N"] >= 0.0
    assert result["max_position_error_m"] > 0.01


def test_export_mjcf_command(tmp_path):
    binary = ROOT / "target" / "release" / "flathand"
    if not binary.exists():
        pytest.skip("target/release/flathand not built")
    plan_dir = tmp_path / "plan"
    flathand.plan(HANDS / "special_hand_friction.toml").write(plan_dir)
    run = subprocess.run([str(binary), "export-mjcf", str(plan_dir)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    model = mujoco.MjModel.from_xml_path(str(plan_dir / "model.xml"))
    assert model.nq == 7 + 3 * (3 + 4)
    run = subprocess.run([str(binary), "export-mjcf", str(tmp_path / "missing")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "is not a directory" in run.stderr


def test_planar_disc_held_by_friction_at_the_cone_boundary(replay, tmp_path):
    # hands/planar_disc_friction.toml holds the disc from the sides: the plan's forces reach the
    # cone boundary (|f_t|/f_n = μ = 0.8). With the plan's μ MuJoCo's disc slips out; with 0.9 it
    # follows the plan (docs/mujoco.md).
    at_boundary = replay.replay(str(HANDS / "planar_disc_friction.toml"), str(tmp_path / "a"))
    assert at_boundary["engine_friction"] == 0.8
    assert at_boundary["max_position_error_m"] > 0.01
    margin = replay.replay(str(HANDS / "planar_disc_friction.toml"), str(tmp_path / "b"),
                           friction=0.9)
    assert margin["max_position_error_m"] <= POSITION_BOUND_M
    assert margin["max_orientation_error_rad"] <= ORIENTATION_BOUND_RAD
