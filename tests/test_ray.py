"""Labelling and evaluation on a local Ray cluster (2 CPUs) give what a local run gives."""

from __future__ import annotations

import sys

import pytest
from conftest import SHIPPED_SCENE

ray = pytest.importorskip("ray")

from r2s2r import _r2s2r, distributed  # noqa: E402
from r2s2r.label import label, label_config  # noqa: E402
from r2s2r.sim import load_gripper  # noqa: E402

SETTINGS = {"candidates": 40, "trials": 2, "chunk": 8}


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def local_labels(tmp_path_factory) -> bytes:
    out = tmp_path_factory.mktemp("local") / "labels.npz"
    label(SHIPPED_SCENE, out, seed=9, progress=False, **SETTINGS)
    return out.read_bytes()


def ray_label(out, **kw) -> dict:
    config = label_config(**SETTINGS)
    return distributed.label(SHIPPED_SCENE, out, load_gripper("panda"), config, 9, progress=False, **kw)


def test_ray_labels_equal_the_local_run_byte_for_byte(cluster, local_labels, tmp_path):
    out = tmp_path / "ray.npz"
    r = label(SHIPPED_SCENE, out, seed=9, progress=False, ray="local", **SETTINGS)
    assert r["candidates"] > SETTINGS["chunk"]  # several chunks, so several tasks
    assert out.read_bytes() == local_labels


def test_a_killed_task_is_retried_and_nothing_is_lost_or_doubled(cluster, local_labels, tmp_path):
    out = tmp_path / "killed.npz"
    marker = tmp_path / "killed-once"
    ray_label(out, fail_once=(1, str(marker)))
    # The worker of chunk 1 died on its first attempt (leaving the marker) and Ray ran it again;
    # the file is still exactly the local one: every candidate once.
    assert marker.exists()
    assert out.read_bytes() == local_labels


def test_an_interrupted_run_resumes_from_the_gathered_chunks(cluster, local_labels, tmp_path):
    out = tmp_path / "resumed.npz"
    gripper, config = load_gripper("panda"), label_config(**SETTINGS)
    plan = _r2s2r.LabelPlan(SHIPPED_SCENE, gripper, config, 9, str(out))
    chunks = plan.missing()
    index, start, end = chunks[0]
    codes = _r2s2r.label_trials(SHIPPED_SCENE, gripper, config, 9, plan.candidates(start, end), start)
    plan.accept(index, codes)
    del plan  # the driver stops here, with one chunk gathered
    again = _r2s2r.LabelPlan(SHIPPED_SCENE, gripper, config, 9, str(out))
    assert len(again.missing()) == len(chunks) - 1
    ray_label(out)
    assert out.read_bytes() == local_labels


def test_bad_chunk_codes_are_refused(tmp_path):
    plan = _r2s2r.LabelPlan(SHIPPED_SCENE, load_gripper("panda"), label_config(**SETTINGS), 9, str(tmp_path / "x.npz"))
    with pytest.raises(ValueError, match="codes"):
        plan.accept(0, b"\x00")
    with pytest.raises(ValueError, match="chunk"):
        plan.accept(999, b"")


def test_without_ray_the_flag_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"pip install 'r2s2r\[ray\]'"):
        distributed.require_ray()


def test_ray_evaluation_gives_the_local_rows(cluster, small_labels):
    from r2s2r.envs._core import scene_dir
    from r2s2r_agents import evaluate as ev
    from r2s2r_agents import pipeline

    args = ev.EvalArgs(scenes=scene_dir("default"), scene_ids=["test_0000"], seeds=[0, 1], progress=False)
    local = ev.evaluate(pipeline.labels_policy(small_labels), args)
    from r2s2r_agents import distributed as agents_distributed

    remote = agents_distributed.evaluate("labels", small_labels, args)
    assert remote == local and len(local) > 0
