"""Contact-GraspNet: shapes and gradients, seeded determinism, a tiny training run that beats
chance in the physics simulator, and clear errors on bad files."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch
from r2s2r.label import load_labels
from r2s2r_agents.cgn.dataset import load_targets, sample
from r2s2r_agents.cgn.inference import load, predict, predict_observation
from r2s2r_agents.cgn.loss import LossConfig, cgn_loss
from r2s2r_agents.cgn.model import CGNConfig, ContactGraspNet
from r2s2r_agents.cgn.train import TrainArgs, at_predictions, make_batch, train
from r2s2r_agents.pipeline import labels_policy

SCENE = os.path.join(os.path.dirname(__file__), "..", "scenes", "default", "test_0000.json")
TINY = CGNConfig(input_points=512, npoint=(128, 32, 8), nsample=((8, 8, 16),) * 3)
SMALL = CGNConfig(input_points=2048, npoint=(512, 128, 32), nsample=((8, 16, 32),) * 3)


def test_forward_backward_shapes(small_labels):
    torch.manual_seed(0)
    torch.set_num_threads(1)
    net = ContactGraspNet(TINY)
    scene = load_targets(small_labels, crop=TINY.crop)
    assert scene.positive.sum() > 0
    # Make every sampled point positive so that all four heads get a loss term.
    scene.positive[:] = True
    scene.approach[:] = (0.0, 0.0, -1.0)
    scene.baseline[:] = (1.0, 0.0, 0.0)
    scene.width[:] = 0.03
    batch = make_batch([scene], [0, 0], TINY.input_points, np.random.default_rng(0))
    out = net(batch["points"])
    m = TINY.npoint[0]
    assert out["idx"].shape == (2, m) and out["idx"].dtype == torch.long
    assert int(out["idx"].max()) < TINY.input_points
    assert out["score_logits"].shape == (2, m)
    assert out["approach"].shape == (2, m, 3) and out["baseline"].shape == (2, m, 3)
    assert out["width_logits"].shape == (2, m, 10)
    a, b = out["approach"].detach(), out["baseline"].detach()
    assert torch.allclose(a.norm(dim=-1), torch.ones(2, m), atol=1e-5)
    assert torch.allclose(b.norm(dim=-1), torch.ones(2, m), atol=1e-5)
    assert float((a * b).sum(-1).abs().max()) < 1e-5
    losses = cgn_loss(out, at_predictions(batch, out["idx"]), LossConfig(), 10, 0.08)
    assert all(torch.isfinite(v) for v in losses.values())
    losses["loss"].backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), name
        assert float(p.grad.abs().sum()) > 0, name


def test_training_is_deterministic(small_labels, tmp_path):
    runs = []
    for i in range(2):
        out = tmp_path / f"run{i}.pt"
        train(TrainArgs(labels=[small_labels], out=os.fspath(out), steps=3, config=TINY, seed=5, log_every=1))
        runs.append(torch.load(out, weights_only=True))
    a, b = runs[0]["state_dict"], runs[1]["state_dict"]
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert runs[0]["format"] == "r2s2r-cgn" and runs[0]["version"] == 1
    assert runs[0]["train"]["labels"] == [small_labels]
    other = tmp_path / "other.pt"
    train(TrainArgs(labels=[small_labels], out=os.fspath(other), steps=3, config=TINY, seed=6, log_every=1))
    c = torch.load(other, weights_only=True)["state_dict"]
    assert any(not torch.equal(a[k], c[k]) for k in a)


def auc(scores: np.ndarray, positive: np.ndarray) -> float:
    """Probability that a random positive outscores a random negative (ties count half)."""
    p, n = scores[positive], scores[~positive]
    return float(((p[:, None] > n[None]).sum() + 0.5 * (p[:, None] == n[None]).sum()) / (len(p) * len(n)))


@torch.no_grad()
def score_auc(model: ContactGraspNet, scene, seeds: int = 4) -> tuple[float, float]:
    """Score AUC of the label file's positive points at the network's prediction points, over a few
    subsamples: against all negatives, and against negatives on objects only (not the table)."""
    s, pos, obj = [], [], []
    for seed in range(seeds):
        item = sample(scene, model.cfg.input_points, np.random.default_rng(100 + seed))
        out = model(torch.from_numpy(item["points"]).unsqueeze(0))
        idx = out["idx"][0].numpy()
        s.append(out["score_logits"][0].numpy())
        pos.append(item["positive"][idx])
        obj.append(item["on_object"][idx])
    s, pos, obj = np.concatenate(s), np.concatenate(pos), np.concatenate(obj)
    return auc(s, pos), auc(s[obj], pos[obj])


def test_tiny_training_overfits(small_labels, tmp_path):
    out = tmp_path / "cgn.pt"
    r = train(TrainArgs(labels=[small_labels], out=os.fspath(out), steps=150, lr=3e-3, config=SMALL, log_every=10))
    first, last = r["history"][0]["loss"], np.mean([h["loss"] for h in r["history"][-3:]])
    model = load(out)
    scene = load_targets(small_labels, crop=SMALL.crop)
    all_auc, object_auc = score_auc(model, scene)
    untrained = score_auc(ContactGraspNet(SMALL).eval(), scene)
    print(f"loss {first:.3f} -> {last:.3f}, score AUC {all_auc:.3f} (objects {object_auc:.3f}), untrained {untrained}")
    assert last < 0.6 * first, r["history"]
    assert all_auc > 0.8 and all_auc > untrained[0] + 0.2
    assert object_auc > 0.6

    data = load_labels(small_labels)
    g = predict(model, data["cloud_points"], data["cloud_ids"], max_grasps=2048, seed=1)
    assert len(g["scores"]) > 0
    assert np.all(np.diff(g["scores"]) <= 0)
    assert set(np.unique(g["object_ids"])) <= set(range(1, 65535))
    r_ = g["poses"][:, :3, :3]
    assert np.allclose(np.einsum("gji,gjk->gik", r_, r_), np.eye(3), atol=1e-6)
    assert np.all((g["widths"] >= 0) & (g["widths"] <= 0.08))


def test_bad_files_raise_value_error(small_labels, tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="junk.npz"):
        load_targets(junk)

    data = dict(np.load(small_labels, allow_pickle=False))
    data["contacts"] = data["contacts"][:, 0]  # (N, 3) instead of (N, 2, 3)
    bad = tmp_path / "bad.npz"
    np.savez(bad, **data)
    with pytest.raises(ValueError, match=r"bad\.npz.*contacts"):
        load_targets(bad)

    data = dict(np.load(small_labels, allow_pickle=False))
    del data["cloud_points"]
    missing = tmp_path / "missing.npz"
    np.savez(missing, **data)
    with pytest.raises(ValueError, match=r"missing\.npz.*cloud_points"):
        load_targets(missing)

    with pytest.raises(ValueError, match="junk.npz"):
        load(junk)
    notcgn = tmp_path / "notcgn.pt"
    torch.save({"format": "something-else", "version": 1}, notcgn)
    with pytest.raises(ValueError, match="format"):
        load(notcgn)


def test_predict_observation_skips_table_and_background(tmp_path):
    from r2s2r.sensing import load as load_observation
    from r2s2r.sensing import observe

    observe(SCENE, tmp_path / "obs.npz", cameras=2, seed=0)
    o = load_observation(tmp_path / "obs.npz")
    obs = {
        "depth": o["depth"],
        "segmentation": o["masks"],
        "intrinsics": o["intrinsics"],
        "extrinsics": o["extrinsics"],
    }
    torch.manual_seed(0)
    model = ContactGraspNet(TINY).eval()
    g = predict_observation(model, obs, max_grasps=50, nms_distance=0.0)
    assert g["poses"].shape == (len(g["scores"]), 4, 4) and 0 < len(g["scores"]) <= 50
    assert g["poses"].dtype == np.float64 and g["object_ids"].dtype == np.int64
    assert not np.isin(g["object_ids"], [0, 65535]).any()
    again = predict_observation(model, obs, max_grasps=50, nms_distance=0.0)
    assert np.array_equal(g["poses"], again["poses"])
    del obs["segmentation"]
    assert np.all(predict_observation(model, obs, max_grasps=5)["object_ids"] == 0)


# The executed overfit needs dense supervision: with the 200-candidate labels and 2048 input points
# only 2-3 predicted points per step are positive and the approach stays 30-100 deg off (executed
# 0.22); 800 candidates and 4096 points (1024 predicted) give ~20 per step. Measured on test_0000:
# 150 steps 0.19; at 2048 points 400 steps 0.39, 600 steps 0.42; at 4096 points 250 steps 0.72, 400 0.69
# (those with the contacts before the grasp-scale fix; now 250 steps 0.62, 600 steps 0.63-0.73).
DENSE = CGNConfig(input_points=4096, npoint=(1024, 256, 64), nsample=((8, 16, 32),) * 3)
DENSE_STEPS = 250
# One input subsample moves the executed rate by up to 0.15 (test_0000: 0.53-0.70), so rates are
# means over three.
SUBSAMPLES = (1, 2, 3)


@pytest.fixture(scope="module")
def dense_fit(dense_labels, tmp_path_factory) -> str:
    """The checkpoint of a DENSE network fitted to ``dense_labels`` for DENSE_STEPS steps."""
    out = tmp_path_factory.mktemp("cgn_dense") / "cgn.pt"
    train(TrainArgs(labels=[dense_labels], out=os.fspath(out), steps=DENSE_STEPS, lr=3e-3, config=DENSE))
    return os.fspath(out)


@pytest.fixture(scope="module")
def executed(dense_labels, execute_top):
    """A function that runs a prediction maker (input subsample seed -> prediction) through
    evaluate's collision filter for CGN and returns the mean executed success over SUBSAMPLES of
    ``pick`` (``execute_top`` or a variant of it) on the top 2 grasps per object."""
    from r2s2r.sensing import voxel_down_sample
    from r2s2r.sim import cloud_collisions

    data = load_labels(dense_labels)
    # evaluate.drop_colliding's settings: 4 mm voxels, 5 points inside the gripper make a collision.
    cloud = voxel_down_sample(data["cloud_points"].astype(np.float64), 0.004)["points"]

    def run(make, pick=execute_top, subsamples=SUBSAMPLES) -> float:
        rates = []
        for seed in subsamples:
            g = make(seed)
            hit = cloud_collisions("panda", g["poses"], g["widths"], cloud, 5)
            rates.append(float(pick({k: v[~hit] for k, v in g.items()}).mean()))
        return float(np.mean(rates))

    return run


def network_grasps(net, data):
    """Prediction maker of ``executed`` for a network on the label file's own cloud."""
    return lambda seed: predict(net, data["cloud_points"], data["cloud_ids"], max_grasps=2048, seed=seed)


def test_overfit_grasps_beat_chance_when_executed(
    dense_fit, dense_labels, executed, execute_top, execute_random, check_executed
):
    """The fitted model's top 2 grasps per object, predicted from the label file's own cloud,
    through the planner's collision filter as evaluate runs CGN, and executed in rapier (3
    planner-noise seeds each), succeed more often than chance: than the same network with random
    weights through the same pipeline, and than 2 of the fitted model's own grasps per object drawn
    at random instead of by its score.
    """
    data = load_labels(dense_labels)
    torch.manual_seed(0)
    untrained = executed(network_grasps(ContactGraspNet(DENSE).eval(), data))
    fitted = network_grasps(load(dense_fit), data)
    trained = executed(fitted)
    shuffled = executed(fitted, lambda g: execute_random(g, execute_top))
    # Measured: trained 0.62, at random 0.43, untrained 0.06 (60 trials per subsample).
    check_executed.beats_chance(trained, shuffled, untrained)


@pytest.mark.xfail(
    strict=True,
    reason="measured: trained 0.62 vs the sampler's 0.745 and the labels' best 0.88 (bar 0.81); a third "
    "of the fitted grasps are in collision at the planned pose with geometry the 6-view cloud does not "
    "show, which the sampler checked exactly; open, see issue 8",
)
def test_overfit_grasps_beat_the_label_sampler_when_executed(dense_fit, dense_labels, executed, check_executed):
    """The fitted model's top 2 grasps per object (as in the test above) succeed more often than a
    labelled candidate drawn uniformly at random, whose success rate is the file's mean of
    ``mean_success``, by at least half the gap to the labels' own best 2 candidates per object
    executed the same way (the most a network fitted to these labels can reproduce).

    The sampler is a strong baseline: it drew antipodal grasps on the true surface and kept only
    those the true geometry left collision-free, where the network sees a noisy 6-view cloud.
    """
    oracle = executed(lambda seed: labels_policy(dense_labels)(None), subsamples=(0,))
    trained = executed(network_grasps(load(dense_fit), load_labels(dense_labels)))
    check_executed.beats_label_sampler(dense_labels, trained, oracle)
