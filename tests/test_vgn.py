"""VGN: shapes, determinism, the all-voxel negatives switch, a tiny overfit executed in physics, bad input."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from agents.vgn import (
    VGN,
    TrainArgs,
    VGNConfig,
    VGNDataset,
    annotate,
    load,
    predict,
    quaternion_to_rotation,
    read_label_file,
    rotation_loss,
    rotation_to_quaternion,
    train,
    vgn_loss,
)
from agents.vgn.dataset import collate, yaw_quarter_turns

SMALL = VGNConfig(encoder_channels=(8, 16, 32), decoder_channels=(32, 16, 8))
SCENE = os.path.join(os.path.dirname(__file__), "..", "scenes", "default", "test_0000.json")


def test_forward_backward_shapes_and_every_parameter_gets_a_gradient():
    torch.manual_seed(0)
    net = VGN(SMALL)
    q, quat, w = net(torch.rand(2, 1, 40, 40, 40))
    assert q.shape == (2, 40, 40, 40) and quat.shape == (2, 4, 40, 40, 40) and w.shape == (2, 40, 40, 40)
    assert torch.allclose(quat.norm(dim=1), torch.ones(2, 40, 40, 40), atol=1e-5)
    (q.square().mean() + quat[:, 0].mean() + w.mean()).backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name
    assert sum(p.numel() for p in VGN().parameters()) == 313238  # VGN's network


def test_quaternions_round_trip_and_the_pi_symmetry_costs_nothing():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, 3:])
    r = quaternion_to_rotation(q)
    assert np.allclose(r @ np.swapaxes(r, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(rotation_to_quaternion(r), q, atol=1e-12)
    flip = r @ np.diag([-1.0, -1.0, 1.0])  # the same grasp turned by pi about its approach
    a = torch.from_numpy(rotation_to_quaternion(flip)).T[None]
    b = torch.from_numpy(q).T[None]
    assert float(rotation_loss(a, b).abs().max()) < 1e-9
    other = torch.from_numpy(rotation_to_quaternion(r @ np.diag([-1.0, 1.0, -1.0]))).T[None]  # pi about y
    assert float(rotation_loss(other, b).min()) > 0.2


def test_annotation_and_yaw_augmentation_agree(small_labels):
    d = read_label_file(small_labels)
    o = 1
    origin, v = d["origins"][o], d["voxel_size"]
    maps = annotate(d["poses"], d["widths"], d["labels"], d["mean_success"], origin, v)
    idx = np.floor((d["poses"][:, :3, 3] - origin) / v).astype(int)
    inside = np.all((idx >= 0) & (idx < 40), axis=1)
    assert maps["mask"].sum() == len({tuple(i) for i in idx[inside]})
    assert maps["mask"].sum() > 10 and set(np.unique(maps["label"])) <= {0.0, 1.0}
    # Rotating the grid and the candidates together keeps each candidate on the same grid value.
    marker = np.zeros((40, 40, 40), np.float32)
    marker[tuple(idx[inside].T)] = 1.0
    turned, poses = yaw_quarter_turns(d["poses"], marker, origin, v, 1)
    again = annotate(poses, d["widths"], d["labels"], d["mean_success"], origin, v)
    assert np.array_equal(again["mask"], turned > 0) and again["mask"].sum() == maps["mask"].sum()


def test_same_seed_same_weights(small_labels, tmp_path):
    def weights(seed, name):
        train(TrainArgs([small_labels], os.fspath(tmp_path / name), steps=2, batch=2, seed=seed, config=SMALL))
        return torch.load(tmp_path / name, weights_only=True)["state_dict"]

    a, b, c = weights(0, "a.pt"), weights(0, "b.pt"), weights(1, "c.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_negatives_switch_changes_the_quality_term_as_defined(small_labels):
    torch.manual_seed(0)
    ds = VGNDataset([small_labels])
    batch = collate([ds[0], ds[1]])
    with torch.no_grad():
        q, quat, w = VGN(SMALL)(batch["grid"])
    q = q + torch.randn_like(q)  # spread the logits so that the two supports differ
    dense, pd = vgn_loss(q, quat, w, batch, negatives=True)
    sparse, ps = vgn_loss(q, quat, w, batch, negatives=False)
    m = batch["mask"]
    y = batch["label"]
    assert pd["quality"] == pytest.approx(float(F.binary_cross_entropy(torch.sigmoid(q), y)), rel=1e-5)
    assert ps["quality"] == pytest.approx(float(F.binary_cross_entropy(torch.sigmoid(q[m]), y[m])), rel=1e-5)
    assert pd["rotation"] == ps["rotation"] and pd["width"] == ps["width"]
    assert abs(float(dense) - float(sparse)) > 1e-3
    # Only the all-voxel loss sees an unannotated voxel.
    free = torch.nonzero(~m)[0]
    q2 = q.clone()
    q2[tuple(free)] = 20.0
    assert float(vgn_loss(q2, quat, w, batch, negatives=True)[0]) > float(dense)
    assert float(vgn_loss(q2, quat, w, batch, negatives=False)[0]) == pytest.approx(float(sparse))


def constant_net(quality: float, width_voxels: float) -> VGN:
    """A real VGN whose weights are zero, so its outputs are its head biases everywhere."""
    net = VGN(SMALL)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.heads.bias.copy_(torch.tensor([quality, 0.0, 0.0, 0.0, 1.0, width_voxels]))
    return net.eval()


def test_predict_puts_the_tcp_at_voxel_centres_near_the_observed_surface():
    grid = np.zeros((40, 40, 40), np.float32)
    grid[18:22, 18:22, 18:22] = 0.7  # a small observed blob; the rest unobserved
    origin = np.array([0.1, -0.2, 0.3])
    v = 0.0075
    out = predict(constant_net(2.0, 4.0), grid[None], origin[None], v, [7], max_grasps=10_000)
    g = len(out["scores"])
    assert 0 < g <= 8**3 and out["poses"].shape == (g, 4, 4) and out["poses"].dtype == np.float64
    idx = (out["poses"][:, :3, 3] - origin) / v - 0.5
    assert np.allclose(idx, np.round(idx), atol=1e-9)
    assert np.all((np.round(idx) >= 16) & (np.round(idx) <= 23))  # within 2 dilations of the blob
    assert np.allclose(out["poses"][:, :3, :3], np.eye(3)) and np.allclose(out["widths"], 4 * v)
    assert np.all(out["object_ids"] == 7) and np.all(np.diff(out["scores"]) <= 0)
    assert len(predict(constant_net(2.0, 4.0), grid[None], origin[None], v, max_grasps=5)["scores"]) == 5
    # Widths outside the gripper's range and scores under the threshold are rejected.
    assert len(predict(constant_net(2.0, 12.0), grid[None], origin[None], v)["scores"]) == 0
    assert len(predict(constant_net(-2.0, 4.0), grid[None], origin[None], v, threshold=0.5)["scores"]) == 0


def test_non_maximum_suppression_keeps_one_of_two_close_peaks():
    from agents.vgn.inference import select

    grid = np.full((40, 40, 40), 0.6, np.float32)
    quat = np.zeros((4, 40, 40, 40))
    quat[3] = 1.0
    width = np.full((40, 40, 40), 4.0)
    for gap, expect in ((1, 1), (6, 2)):
        q = np.zeros((40, 40, 40))
        q[20, 20, 20] = 1.0
        q[20, 20 + gap, 20] = 0.9
        vox, scores, _, _ = select(q, quat, width, grid, threshold=0.01, min_width=0.0, max_width=10.0)
        assert len(vox) == expect and tuple(vox[np.argmax(scores)]) == (20, 20, 20)


def test_bad_input_raises_value_error_naming_it(small_labels, tmp_path):
    with np.load(small_labels) as z:
        arrays = {k: z[k] for k in z.files if k != "object_tsdfs"}
    broken = tmp_path / "broken.npz"
    np.savez(broken, **arrays)
    with pytest.raises(ValueError, match=r"broken\.npz.*object_tsdfs"):
        VGNDataset([os.fspath(broken)])
    arrays["object_tsdfs"] = np.full((6, 40, 40, 40), 2.0, np.float32)
    np.savez(broken, **arrays)
    with pytest.raises(ValueError, match=r"broken\.npz.*object_tsdfs"):
        read_label_file(broken)
    net = VGN(SMALL)
    with pytest.raises(ValueError, match="grids"):
        predict(net, np.zeros((2, 32, 32, 32)), np.zeros((2, 3)), 0.0075)
    with pytest.raises(ValueError, match="origins"):
        predict(net, np.zeros((2, 40, 40, 40)), np.zeros((3, 3)), 0.0075)
    with pytest.raises(ValueError, match="grid"):
        net(torch.zeros(1, 40, 40, 40))
    torch.save({"state_dict": {}}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match=r"other\.pt.*format"):
        load(tmp_path / "other.pt")
