"""VGN: shapes, determinism, the all-voxel negatives switch, a tiny overfit executed in physics, bad input."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from r2s2r.label import load_labels
from r2s2r_agents.pipeline import labels_policy
from r2s2r_agents.vgn import (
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
from r2s2r_agents.vgn.dataset import collate, yaw_quarter_turns

SMALL = VGNConfig(encoder_channels=(8, 16, 32), decoder_channels=(32, 16, 8))
# 0.5-0.85 s each on these shared cores (batch 6, small config). The labels of fresh contacts
# have more positives, spread wider: 100 steps placed 2 of 6 best grasps on them, 160 placed 5.
OVERFIT_STEPS = 160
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
    from r2s2r_agents.vgn.inference import select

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


@pytest.fixture(scope="module")
def overfit(small_labels, tmp_path_factory):
    """A small VGN fitted to the grids of ``small_labels`` (six per step)."""
    out = tmp_path_factory.mktemp("vgn") / "vgn.pt"
    args = TrainArgs(
        [small_labels], os.fspath(out), steps=OVERFIT_STEPS, batch=6, lr=2e-3, pos_weight=50.0, config=SMALL
    )
    return train(args)


def test_overfit_loss_drops_and_top_grasps_land_on_positives(overfit, small_labels):
    """The fitted model's best grasp per object lies on (or next to) a positive annotation far more
    often than a voxel drawn at random from the same surface mask would.

    The physics side is tested below: the executed grasps against chance, and (expected to fail)
    against the label sampler.
    """
    from r2s2r_agents.vgn.inference import dilate

    loss = overfit["loss"]
    assert np.mean(loss[-5:]) < 0.4 * np.mean(loss[:5])
    d = read_label_file(small_labels)
    ds = VGNDataset([small_labels])
    net = load(overfit["out"])
    n = len(d["grids"])
    hits, base = [], []
    for o in range(n):
        s = ds[o]
        positive = ((s["label"] > 0) & s["mask"]).float()[None, None]
        near = F.max_pool3d(positive, 3, stride=1, padding=1)[0, 0].numpy() > 0  # within one voxel (3³)
        valid = dilate(s["grid"][0].numpy() > 1e-3, 2, np.ones_like(near))
        out = predict(net, d["grids"][o : o + 1], d["origins"][o : o + 1], d["voxel_size"], [o], max_grasps=1)
        assert len(out["scores"]) == 1, f"no grasp for object {o}"
        idx = np.floor((out["poses"][0, :3, 3] - d["origins"][o]) / d["voxel_size"]).astype(int)
        hits.append(bool(near[tuple(idx)]))
        base.append(float(near[valid].mean()))
    # Measured: base rates 0.9-3.1 %, 5 of 6 hits. P(>= 3 of 6 | base rate 5 %) = 0.2 %.
    assert max(base) < 0.05, base
    assert sum(hits) >= 3, (hits, base)


def test_predict_observation_gives_grasps_on_the_observed_objects(overfit, tmp_path):
    from r2s2r import sensing
    from r2s2r_agents.vgn import predict_observation

    sensing.observe(SCENE, tmp_path / "obs.npz", cameras=6, seed=0)
    obs = sensing.load(tmp_path / "obs.npz")
    obs = {"segmentation": obs.pop("masks"), **obs}
    out = predict_observation(load(overfit["out"]), obs, max_grasps=10_000)
    points, ids = sensing.fused_cloud({**obs, "masks": obs["segmentation"]})
    with open(SCENE) as f:
        n = len(json.load(f)["objects"])
    assert set(np.unique(out["object_ids"])) <= set(range(1, n + 1)) and len(out["scores"]) > 0
    for i in np.unique(out["object_ids"]):
        p = points[ids == i]
        centre = 0.5 * (p.min(0) + p.max(0))
        tcp = out["poses"][out["object_ids"] == i, :3, 3]
        assert np.all(np.abs(tcp - centre) <= 0.15 + 1e-9)  # inside that object's 30 cm grid


@pytest.fixture(scope="module")
def vgn_executed(small_labels, execute_top):
    """A function that returns the executed success of ``pick`` (``execute_top`` or a variant of
    it) on the top 2 grasps per object of a network's prediction from the label file's own grids."""
    d = read_label_file(small_labels)
    ids = np.arange(1, len(d["grids"]) + 1)  # instance ids, as evaluate ranks them
    raw = load_labels(small_labels)

    def run(net, pick=execute_top) -> float:
        # The label file's cloud attributes each grasp to the object nearest its TCP and centres
        # the TCP between the fingers, as predict_observation does with the observed cloud.
        out = predict(
            net,
            d["grids"],
            d["origins"],
            d["voxel_size"],
            ids,
            max_grasps=10_000,
            points=raw["cloud_points"],
            point_ids=raw["cloud_ids"],
        )
        return float(pick(out).mean())

    return run


def test_overfit_grasps_beat_chance_when_executed(overfit, vgn_executed, execute_top, execute_random, check_executed):
    """The fitted model's top 2 grasps per object, predicted from the label file's own grids and
    executed in rapier (3 planner-noise seeds each), succeed more often than chance: than the same
    network with random weights, and than 2 of the fitted model's own grasps per object drawn at
    random (three draws) instead of by its quality.
    """
    torch.manual_seed(0)
    untrained = vgn_executed(VGN(SMALL).eval())
    net = load(overfit["out"])
    trained = vgn_executed(net)
    shuffled = np.mean([vgn_executed(net, lambda g, s=s: execute_random(g, execute_top, seed=s)) for s in range(3)])
    # Measured: trained 0.40, at random 0.07, untrained 0.0 (it keeps no grasp).
    check_executed.beats_chance(trained, shuffled, untrained)


@pytest.mark.xfail(
    strict=True,
    reason="measured: trained 0.40 vs the sampler's 0.76 and the labels' best 0.88 (bar 0.82); 480 steps "
    "0.30. Most failures are collisions at the planned pose: the 7.5 mm grid puts TCPs up to 3.75 mm "
    "off, and the labels' widest grasps (7-8 cm on bottles and cans) leave under 1 mm per finger in "
    "the 8 cm opening; open, see issue 8",
)
def test_overfit_grasps_beat_the_label_sampler_when_executed(
    overfit, small_labels, vgn_executed, execute_top, check_executed
):
    """The fitted model's top 2 grasps per object (as in the test above) succeed more often than a
    labelled candidate drawn uniformly at random, whose success rate is the file's mean of
    ``mean_success``, by at least half the gap to the labels' own best 2 candidates per object
    executed the same way (the most a network fitted to these labels can reproduce).
    """
    oracle = float(execute_top(labels_policy(small_labels)(None)).mean())
    trained = vgn_executed(load(overfit["out"]))
    check_executed.beats_label_sampler(small_labels, trained, oracle)


def test_centring_on_the_closing_axis_matches_the_points_between_the_fingers():
    """The core's closing extents give what the per-grasp numpy loop gave: the TCP moves along x to
    the middle of the points between the open fingers, by at most one voxel."""
    from r2s2r_agents.vgn.inference import FINGER_DEPTH, FINGER_HALF_THICKNESS, centre_on_closing_axis

    rng = np.random.default_rng(1)
    rot = quaternion_to_rotation(rng.normal(size=(40, 4)))
    poses = np.tile(np.eye(4), (40, 1, 1))
    poses[:, :3, :3], poses[:, :3, 3] = rot, rng.uniform(-0.05, 0.05, (40, 3))
    widths, points, voxel = rng.uniform(0.02, 0.08, 40), rng.uniform(-0.1, 0.1, (3000, 3)), 0.0075
    expected = poses.copy()
    for g in range(len(poses)):
        local = (points - poses[g, :3, 3]) @ poses[g, :3, :3]
        inside = (
            (np.abs(local[:, 0]) <= 0.5 * widths[g] + voxel)
            & (np.abs(local[:, 1]) <= FINGER_HALF_THICKNESS)
            & (local[:, 2] >= -FINGER_DEPTH)
            & (local[:, 2] <= 0.5 * voxel)
        )
        if inside.any():
            x = local[inside, 0]
            expected[g, :3, 3] += np.clip(0.5 * (x.min() + x.max()), -voxel, voxel) * poses[g, :3, 0]
    got = centre_on_closing_axis(poses, widths, points, voxel)
    assert np.allclose(got, expected, atol=1e-12)
    assert not np.allclose(got, poses)  # some grasps did move
