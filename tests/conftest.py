"""Shared fixtures: tiny scenes generated from a seed, never downloaded."""

from __future__ import annotations

import os
import subprocess
import sys
import types

import pytest

R2S2R = [sys.executable, "-m", "r2s2r.cli"]


def r2s2r(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the command-line tool; return the finished process (text output)."""
    return subprocess.run([*R2S2R, *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="session")
def scene_dir(tmp_path_factory) -> str:
    """Two test scenes, seed 3."""
    out = tmp_path_factory.mktemp("scenes") / "test"
    r2s2r("scenes", "generate", "--split", "test", "--count", "2", "--seed", "3", "--out", os.fspath(out))
    return os.fspath(out)


SHIPPED_SCENE = os.path.join(os.path.dirname(__file__), "..", "scenes", "default", "test_0000.json")


@pytest.fixture(scope="session")
def small_labels(tmp_path_factory) -> str:
    """Labels of the shipped scene test_0000 (ground truth, Panda): 200 candidates x 3 trials, seed 0."""
    from r2s2r.label import label

    out = tmp_path_factory.mktemp("labels") / "test_0000.npz"
    label(SHIPPED_SCENE, out, candidates=200, trials=3, seed=0, progress=False)
    return os.fspath(out)


@pytest.fixture(scope="session")
def dense_labels(tmp_path_factory) -> str:
    """Labels of the shipped scene test_0000 (ground truth, Panda): 800 candidates x 3 trials, seed 0.

    Contact-GraspNet is trained on dense labels: with 200 candidates only 2-3 of its predicted
    points per step lie within 5 mm of a positive contact, too few to fit the approach."""
    from r2s2r.label import label

    out = tmp_path_factory.mktemp("dense_labels") / "test_0000.npz"
    label(SHIPPED_SCENE, out, candidates=800, trials=3, seed=0, progress=False)
    return os.fspath(out)


@pytest.fixture(scope="session")
def execute_top():
    """A function that executes each object's best grasps of a prediction on the shipped scene
    test_0000 in rapier and returns the outcome of every trial (bool array)."""
    import numpy as np
    from r2s2r.scenes import describe
    from r2s2r.sim import simulate_grasp
    from r2s2r_agents.evaluate import ranked

    objects = len(describe(SHIPPED_SCENE)["objects"])

    def run(prediction: dict, per_object: int = 2, seeds: tuple[int, ...] = (1000, 1001, 1002)) -> np.ndarray:
        """The top ``per_object`` grasps of every object (instance ids 1..n), each run once per
        seed with the labeller's planner noise, aimed at that object."""
        out = []
        for oid in range(1, objects + 1):
            chosen = ranked(prediction, oid)[:per_object]
            # A network that finds no grasp on an object has failed there, as evaluate counts it.
            out += [False] * ((per_object - len(chosen)) * len(seeds))
            for i in chosen:
                pose, width = prediction["poses"][i], prediction["widths"][i]
                out += [
                    bool(simulate_grasp(SHIPPED_SCENE, "panda", pose, width, oid - 1, s)["is_success"]) for s in seeds
                ]
        return np.asarray(out)

    return run


@pytest.fixture(scope="session")
def execute_random():
    """A function like ``execute_top`` that executes grasps drawn uniformly at random (seeded) from
    each object's grasps of a prediction instead of its best: what the prediction's scores are
    worth against chance."""
    import numpy as np

    def run(prediction: dict, execute_top, per_object: int = 2, seed: int = 0) -> np.ndarray:
        rng = np.random.default_rng(seed)
        shuffled = {**prediction, "scores": rng.permutation(len(prediction["scores"])).astype(np.float64)}
        return execute_top(shuffled, per_object=per_object)

    return run


@pytest.fixture(scope="session")
def check_executed():
    """The two comparisons of a fitted network's executed top grasps, shared by CGN and VGN.

    ``beats_chance(trained, shuffled, untrained)``: the fitted network beats the same network with
    random weights by 0.3 and its own grasps drawn at random by 0.15.
    ``beats_label_sampler(label_file, trained, oracle)``: it beats a labelled candidate drawn at
    random (the file's mean of ``mean_success``) by half the gap to ``oracle``, the labels' own
    best candidates executed the same way."""
    import numpy as np
    from r2s2r.label import load_labels

    def beats_chance(trained: float, shuffled: float, untrained: float) -> None:
        print(
            f"executed success: trained {trained:.3f}, its grasps at random {shuffled:.3f}, untrained {untrained:.3f}"
        )
        assert trained >= untrained + 0.3, (trained, untrained)
        assert trained >= shuffled + 0.15, (trained, shuffled)

    def beats_label_sampler(label_file: str, trained: float, oracle: float) -> None:
        chance = float(np.mean(load_labels(label_file)["mean_success"]))
        assert oracle > chance + 0.05, (oracle, chance)  # else the comparison says nothing
        bar = chance + 0.5 * (oracle - chance)
        print(
            f"executed success: trained {trained:.3f}, sampler {chance:.3f}, labels' best {oracle:.3f}, bar {bar:.3f}"
        )
        assert trained >= bar, (trained, bar, chance, oracle)

    return types.SimpleNamespace(beats_chance=beats_chance, beats_label_sampler=beats_label_sampler)
