"""Plug in a new gripper: `r2s2r grippers import/show/check` and gripper paths from Python."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import gymnasium as gym
import pytest
from r2s2r import grippers, shipped
from r2s2r.sim import load_gripper

R2S2R = os.path.join(os.path.dirname(sys.executable), "r2s2r")

# A two-joint arm with a parallel hand on its flange, and a tag of another tool's namespace.
ARM_AND_HAND = """<?xml version="1.0"?>
<robot name="toy_arm" xmlns:drake="http://drake.mit.edu">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="upper"><collision><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="flange"/>
  <link name="palm"><collision><geometry><box size="0.04 0.1 0.04"/></geometry></collision></link>
  <link name="lf"><collision><origin xyz="0 0.005 0.05"/>
    <geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <link name="rf"><collision><origin xyz="0 0.005 0.05"/>
    <geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="80" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="flange"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="1"/></joint>
  <joint name="flange_palm" type="fixed"><parent link="flange"/><child link="palm"/>
    <origin xyz="0 0 0.05"/></joint>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="lf"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="1"/><drake:gear_ratio value="1"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="rf"/><origin rpy="0 0 3.14159265"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="40" velocity="1"/><mimic joint="left"/></joint>
</robot>
"""


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([R2S2R, *args], capture_output=True, text=True, timeout=600)


def test_an_arm_plus_hand_urdf_imports_shows_and_loads_as_its_hand(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ARM_AND_HAND)
    out = tmp_path / "toy"
    r = cli("grippers", "import", str(urdf), "--out", str(out), "--force", "30")
    assert r.returncode == 0, r.stderr
    assert "hand below palm" in r.stdout and "drake:" in r.stdout, r.stdout
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["force_limit"] == 30.0 and manifest["derivation"]["force_limit"] == "given on the command line"
    assert abs(manifest["max_width"] - 0.08) < 1e-6
    g = load_gripper(out)
    assert g.name == "toy_arm" and abs(g.grip_force - 30.0) < 1e-12
    # The URDF file works where its folder does.
    assert load_gripper(g.urdf).max_width == g.max_width
    # It loads wherever a gripper name does: the env takes the folder.
    env = gym.make("R2S2RGrasp", gripper=str(out))
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert "is_success" in info
    env.close()
    png = tmp_path / "toy.png"
    r = cli("grippers", "show", str(out), "--out", str(png), "--size", "240")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_check_compares_with_the_nearest_shipped_gripper_and_ends_with_json(tmp_path):
    out = tmp_path / "panda_copy"
    src = shipped.grippers() / "panda" / "panda_hand.urdf"
    r = cli("grippers", "import", str(src), "--out", str(out))
    assert r.returncode == 0, r.stderr
    r = cli("grippers", "check", str(out))
    assert r.returncode == 0, r.stderr
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["reference"] == "panda"
    assert 0.0 <= last["success"] <= 1.0 and last["reference_success"] > 0.5, last
    # A derived Panda grasps like the hand-written one.
    assert last["success"] >= 0.9 * last["reference_success"], last

    # A manifest that claims more opening than the pads have cannot be checked.
    m = json.loads((out / "manifest.json").read_text())
    m["max_width"] = 0.12
    (out / "manifest.json").write_text(json.dumps(m))
    r = cli("grippers", "check", str(out))
    assert r.returncode == 2, r.stdout
    assert "max_width" in r.stderr and "0.12" in r.stderr and "0.08" in r.stderr, r.stderr


def test_a_folder_with_two_urdfs_is_an_error_that_lists_them(tmp_path):
    src = shipped.grippers() / "panda"
    folder = tmp_path / "two"
    shutil.copytree(src, folder)
    shutil.copy(folder / "panda_hand.urdf", folder / "other.urdf")
    with pytest.raises(Exception, match="other.urdf") as e:
        load_gripper(folder)
    assert "panda_hand.urdf" in str(e.value)
    assert load_gripper(folder / "other.urdf").name == "panda"


def test_import_refuses_to_replace_a_folder_that_is_not_a_gripper(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ARM_AND_HAND)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "notes.txt").write_text("keep me")
    with pytest.raises(FileExistsError, match="did not write.*--overwrite"):
        grippers.import_urdf(urdf, theirs)
    assert (theirs / "notes.txt").read_text() == "keep me"
