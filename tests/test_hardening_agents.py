"""Hardening of the agents: malformed checkpoints are one clear error naming the file and the field,
a checkpoint's config is bounded before any tensor is allocated, and training refuses bad settings
and stops when the loss turns NaN (issue 30, items 4 and 7)."""

import math

import pytest
import torch
from r2s2r_agents import checkpoint
from r2s2r_agents.cgn import inference as cgn_inference
from r2s2r_agents.cgn.model import CGNConfig
from r2s2r_agents.checkpoint import CheckpointError, TrainingDiverged, check_loss, check_training
from r2s2r_agents.convonet import occupancy
from r2s2r_agents.convonet.model import ConvONet, ConvONetConfig
from r2s2r_agents.vgn import inference as vgn_inference
from r2s2r_agents.vgn.model import VGN, VGNConfig


def small_convonet() -> dict:
    cfg = ConvONetConfig(hidden=8, c_dim=8, plane_resolution=8, unet_depth=2, unet_filters=4, decoder_blocks=1)
    return {"config": cfg.to_dict(), "state_dict": ConvONet(cfg).state_dict()}


def vgn_checkpoint() -> dict:
    cfg = VGNConfig()
    return {"format": "r2s2r-vgn", "version": 1, "config": cfg.to_dict(), "state_dict": VGN(cfg).state_dict()}


def test_a_small_convonet_checkpoint_loads(tmp_path):
    torch.save(small_convonet(), tmp_path / "c.pt")
    assert occupancy.load(tmp_path / "c.pt").cfg.hidden == 8


@pytest.mark.parametrize(
    "content, field",
    [
        (b"not a zip at all", "not a readable torch checkpoint"),
        (b"PK\x03\x04" + b"\0" * 40, "not a readable torch checkpoint"),
    ],
)
def test_regress_a_file_that_is_no_checkpoint_is_one_clear_error(tmp_path, content, field):
    for load in (occupancy.load, vgn_inference.load, cgn_inference.load):
        (tmp_path / "c.pt").write_bytes(content)
        with pytest.raises(CheckpointError, match=rf"c\.pt: {field}"):
            load(tmp_path / "c.pt")


def test_regress_a_truncated_checkpoint_is_one_clear_error(tmp_path):
    torch.save(small_convonet(), tmp_path / "full.pt")
    data = (tmp_path / "full.pt").read_bytes()
    (tmp_path / "c.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=r"c\.pt: not a readable torch checkpoint"):
        occupancy.load(tmp_path / "c.pt")


@pytest.mark.parametrize(
    "field, value",
    [("hidden", 200_000), ("c_dim", 0), ("unet_depth", 40), ("padding", math.nan), ("hidden", 3.5), ("hidden", True)],
)
def test_regress_a_convonet_config_out_of_bounds_is_refused_before_any_allocation(tmp_path, field, value):
    # `hidden: 200000` tried to allocate 320 GB: the config is checked before the network is built.
    ckpt = small_convonet()
    ckpt["config"][field] = value
    torch.save(ckpt, tmp_path / "c.pt")
    with pytest.raises(CheckpointError, match=rf"c\.pt: field config\.{field}: value"):
        occupancy.load(tmp_path / "c.pt")


def test_regress_unknown_config_fields_and_wrong_weights_are_refused(tmp_path):
    ckpt = small_convonet()
    ckpt["config"]["layers"] = 3
    torch.save(ckpt, tmp_path / "c.pt")
    with pytest.raises(CheckpointError, match=r"field config\.'layers': not a convonet config field"):
        occupancy.load(tmp_path / "c.pt")
    ckpt = small_convonet()
    ckpt["state_dict"] = {"weight": torch.zeros(2)}
    torch.save(ckpt, tmp_path / "c.pt")
    with pytest.raises(CheckpointError, match=r"c\.pt: field state_dict: does not fit the network"):
        occupancy.load(tmp_path / "c.pt")
    torch.save({"config": ckpt["config"]}, tmp_path / "c.pt")
    with pytest.raises(CheckpointError, match=r"field state_dict: missing"):
        occupancy.load(tmp_path / "c.pt")
    torch.save([1, 2], tmp_path / "c.pt")
    with pytest.raises(CheckpointError, match=r"field \(top level\): a list"):
        occupancy.load(tmp_path / "c.pt")


def test_regress_vgn_and_cgn_configs_are_bounded(tmp_path):
    ckpt = vgn_checkpoint()
    ckpt["config"]["encoder_channels"] = [16, 100_000, 64]
    torch.save(ckpt, tmp_path / "v.pt")
    with pytest.raises(CheckpointError, match=r"v\.pt: field config\.encoder_channels: value 100000"):
        vgn_inference.load(tmp_path / "v.pt")
    ckpt = vgn_checkpoint()
    ckpt["config"]["resolution"] = 44  # in bounds, but not divisible by 8: the network refuses it
    torch.save(ckpt, tmp_path / "v.pt")
    with pytest.raises(CheckpointError, match=r"v\.pt: field config: does not build the network"):
        vgn_inference.load(tmp_path / "v.pt")
    ckpt = vgn_checkpoint()
    ckpt["format"] = "x" * 1000
    torch.save(ckpt, tmp_path / "v.pt")
    with pytest.raises(CheckpointError, match=r"field format: 'xxx.*\.\.\., expected 'r2s2r-vgn'") as e:
        vgn_inference.load(tmp_path / "v.pt")
    assert len(str(e.value)) < 200, "a foreign value is not echoed whole"
    cfg = CGNConfig().to_dict()
    cfg["npoint"] = [1024, 10**9, 64]
    torch.save({"format": "r2s2r-cgn", "version": 1, "config": cfg, "state_dict": {}}, tmp_path / "g.pt")
    with pytest.raises(CheckpointError, match=r"g\.pt: field config\.npoint: value 1000000000"):
        cgn_inference.load(tmp_path / "g.pt")


def test_every_config_field_has_a_bound():
    for network, cls in (("convonet", ConvONetConfig), ("vgn", VGNConfig), ("cgn", CGNConfig)):
        fields = set(cls().to_dict())
        assert fields == set(checkpoint.CONFIG_BOUNDS[network]), network
        checkpoint.check_config("defaults", network, cls().to_dict())


@pytest.mark.parametrize(
    "steps, lr, match",
    [(0, 1e-3, "steps: value 0"), (-5, 1e-3, "steps"), (1.5, 1e-3, "steps"), (10, 1e30, "lr: value 1e"),
     (10, math.nan, "lr: value nan"), (10, -1e-3, "lr"), (10, 0.0, "lr"), (10, math.inf, "lr")],
)  # fmt: skip
def test_regress_bad_training_settings_are_refused(steps, lr, match):
    with pytest.raises(ValueError, match=match):
        check_training(steps, lr)


def test_regress_a_nan_loss_stops_training():
    check_loss(torch.tensor(0.5), 1)
    with pytest.raises(TrainingDiverged, match=r"step 7: loss is nan: training diverged"):
        check_loss(torch.tensor(float("nan")), 7)


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "vgn", "x.npz", "--steps", "0", "--out", "o.pt"],
        ["train", "cgn", "x.npz", "--lr", "1e30", "--out", "o.pt"],
        ["train", "convonet", "--steps", "0", "--out", "o.pt"],
        ["train", "convonet", "--lr", "nan", "--out", "o.pt"],
        ["train", "convonet", "--unet-filters", "100000", "--out", "o.pt"],
    ],
)
def test_regress_train_cli_refuses_bad_settings_before_any_work(tmp_path, monkeypatch, argv, capsys):
    from r2s2r.cli import main

    monkeypatch.chdir(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as e:  # refused by the argument parser itself
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and any(w in err for w in ("steps", "lr", "unet")), err
    assert not (tmp_path / "o.pt").exists()
