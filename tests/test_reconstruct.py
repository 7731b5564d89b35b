"""`r2s2r reconstruct`, `r2s2r experiment reconstruction` and `r2s2r.reconstruct`: replicas,
training samples, inside tests, errors, and the shipped ConvONet against the hull baseline."""

from __future__ import annotations

import csv
import json
import os

import numpy as np
import pytest
import r2s2r as rr
from conftest import r2s2r


@pytest.fixture(scope="module")
def scene_file(scene_dir) -> str:
    return os.path.join(scene_dir, "test_0000.json")


@pytest.fixture(scope="module")
def obs_file(scene_file, tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("obs") / "obs.npz"
    rr.sensing.observe(scene_file, out, noise="kinect", seed=1)
    return os.fspath(out)


def test_reconstruct_cli_writes_a_replica_that_records_its_source(scene_file, obs_file, tmp_path):
    out = tmp_path / "rep" / "hull.json"
    os.makedirs(out.parent)
    p = r2s2r("reconstruct", obs_file, "--scene", scene_file, "--method", "hull", "--out", os.fspath(out))
    assert "hull replica of test_0000" in p.stdout
    doc = json.loads(out.read_text())
    assert doc["source"]["kind"] == "replica"
    assert doc["source"]["scene"] == "test_0000" and doc["source"]["method"] == "hull"
    replica = rr.scenes.describe(os.fspath(out))
    assert len(replica["objects"]) == len(rr.scenes.describe(scene_file)["objects"])


def test_ground_truth_replica_scores_perfectly(scene_file, obs_file, tmp_path):
    r = rr.reconstruct.reconstruct(scene_file, tmp_path, method="gt", observation=obs_file, metrics_points=20_000)
    assert r["method"] == "ground_truth"
    for o in r["objects"]:
        assert o["iou"] > 0.99 and o["chamfer_l1"] < 0.02


def test_bad_arguments_are_reported_by_name(scene_file, obs_file, tmp_path):
    with pytest.raises(ValueError, match="method"):
        rr.reconstruct.reconstruct(scene_file, tmp_path, method="poisson")
    with pytest.raises(FileNotFoundError, match="checkpoint"):
        rr.reconstruct.reconstruct(scene_file, tmp_path, method="convonet", checkpoint=tmp_path / "none.pt")
    missing = os.fspath(tmp_path / "missing.npz")
    p = r2s2r("reconstruct", missing, "--scene", scene_file, "--method", "hull", "--out", "x.json", check=False)
    assert p.returncode == 2 and "missing.npz" in p.stderr


class Broken:
    def encode(self, cloud):
        assert cloud.dtype == np.float32 and cloud.shape[1] == 3
        # Algorithm 2: the cloud is centred and its largest extent is 1.
        assert np.allclose(cloud.max(0) + cloud.min(0), 0, atol=1e-5)
        assert abs((cloud.max(0) - cloud.min(0)).max() - 1) < 1e-5

    def decode(self, points):
        raise RuntimeError("model exploded")


def test_a_python_model_error_surfaces_as_itself(scene_file, obs_file, tmp_path):
    with pytest.raises(RuntimeError, match="model exploded"):
        rr.reconstruct.reconstruct(scene_file, tmp_path, method="convonet", observation=obs_file, model=Broken())


def test_training_samples_are_normalized_and_labelled(scene_dir, tmp_path):
    one = tmp_path / "one"
    one.mkdir()
    r2s2r("scenes", "generate", "--split", "train", "--count", "1", "--seed", "5", "--out", os.fspath(one / "s"))
    d = rr.reconstruct.training_samples(one / "s", query_points=512, cloud_points=300)
    s = len(d["categories"])
    assert s >= 3
    assert d["clouds"].shape == (s, 300, 3) and d["points"].shape == (s, 512, 3)
    assert np.abs(d["clouds"]).max() <= 0.5 + 1e-5
    occ = d["occupancy"]
    assert occ.dtype == bool and 0.01 < occ.mean() < 0.9
    # Near-surface queries (second half) are far more often inside than uniform ones are not.
    assert occ[:, 256:].mean() > occ[:, :256].mean()


def test_mesh_contains(scene_file):
    mesh = os.path.join(os.path.dirname(scene_file), "meshes")
    ply = sorted(f for f in os.listdir(mesh) if f.endswith(".ply") and not f.endswith(".parts.ply"))[0]
    inside = rr.reconstruct.mesh_contains(os.path.join(mesh, ply), np.array([[0, 0, 0.02], [0, 0, 5.0]]))
    assert inside.tolist() == [True, False]


@pytest.mark.skipif(not rr.shipped.convonet_checkpoint().exists(), reason="no shipped ConvONet checkpoint")
def test_shipped_convonet_beats_the_hull_on_test_objects(scene_dir, tmp_path):
    out = tmp_path / "exp"
    r2s2r(
        "experiment", "reconstruction", "--scenes", scene_dir, "--methods", "convonet,hull",
        "--metrics-points", "20000", "--pictures", "1", "--out", os.fspath(out),
    )  # fmt: skip
    rows = {(r["method"], r["category"]): r for r in csv.DictReader(open(out / "reconstruction.csv"))}
    assert float(rows[("convonet", "all")]["iou"]) > float(rows[("hull", "all")]["iou"])
    assert (out / "reconstruction.md").exists() and list(out.glob("*_convonet.png"))


def test_convonet_training_learns_and_repeats_itself(tmp_path):
    """A few steps on two train scenes, two observations each: validation IoU rises, and the
    same seed writes the same weights."""
    import torch
    from r2s2r_agents.convonet.model import ConvONetConfig
    from r2s2r_agents.convonet.train import TrainArgs, train

    r2s2r("scenes", "generate", "--split", "train", "--count", "2", "--seed", "3", "--out", os.fspath(tmp_path / "s"))
    small = ConvONetConfig(hidden=16, c_dim=16, plane_resolution=16, unet_depth=2, unet_filters=8, input_points=500)

    def run(name: str) -> dict:
        return train(
            TrainArgs(
                scenes=os.fspath(tmp_path / "s"), out=os.fspath(tmp_path / name), cache_dir=os.fspath(tmp_path / "c"),
                steps=60, batch=4, query_points=512, val_every=20, observations=2, config=small,
            )
        )  # fmt: skip

    a = run("a.pt")
    assert a["samples"] % 2 == 0 and a["samples"] >= 8
    h = a["history"]
    assert [x["step"] for x in h] == [20, 40, 60]
    assert max(x["val_iou"] for x in h[1:]) > h[0]["val_iou"], h
    b = run("b.pt")
    sa = torch.load(tmp_path / "a.pt", weights_only=True)
    sb = torch.load(tmp_path / "b.pt", weights_only=True)
    assert sa["train"]["observations"] == 2 and sa["config"] == small.to_dict()
    assert all(torch.equal(sa["state_dict"][k], sb["state_dict"][k]) for k in sa["state_dict"])
    assert b["val_iou"] == a["val_iou"]


def test_box_symmetries_keep_the_normalization_box():
    from r2s2r_agents.convonet.train import box_symmetries

    m = box_symmetries(np.random.default_rng(0), 64)
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=np.float32)
    for t in m:
        assert np.allclose(t @ t.T, np.eye(3)) and t[2, 2] == 1.0
        moved = corners @ t
        assert {tuple(c) for c in np.round(moved, 6)} == {tuple(c) for c in corners}
    # All eight symmetries of the square that keep z appear.
    assert len({tuple(np.round(t, 6).ravel()) for t in m}) == 8


def test_encoder_pool_is_the_per_cell_max_of_every_plane():
    """The batch-flattened ``index_reduce`` pooling gives, for each point, the sum over planes
    of the max over the points sharing its cell, batch by batch, and passes gradients to them."""
    import torch
    from r2s2r_agents.convonet.model import PLANES, ConvONetConfig, LocalPoolPointnet, plane_coordinates, plane_index

    cfg = ConvONetConfig(hidden=8, c_dim=8, plane_resolution=4, unet_depth=2, unet_filters=4)
    enc = LocalPoolPointnet(cfg)
    torch.manual_seed(0)
    p = torch.rand(2, 50, 3) - 0.5
    net = torch.randn(2, 50, 5, requires_grad=True)
    index = {pl: plane_index(plane_coordinates(p, pl, cfg.padding), 4) for pl in PLANES}
    cells = {pl: (index[pl] + 16 * torch.arange(2)[:, None]).reshape(-1) for pl in PLANES}
    out = enc.pool(net, cells)
    expected = torch.zeros(2, 50, 5)
    for b in range(2):
        for pl in PLANES:
            for t in range(50):
                same = index[pl][b] == index[pl][b, t]
                expected[b, t] += net[b, same].max(0).values.detach()
    assert torch.allclose(out, expected)
    out.sum().backward()
    assert net.grad is not None and net.grad.abs().sum() > 0
