"""Clients of ``r2s2r serve``: the envs' core over dm_env_rpc (gRPC), so that
``gym.make("R2S2RGrasp", server="HOST:PORT")`` and ``gym.make_vec(..., server=...)`` run their
episodes in a server's process while spaces, seeding, info and autoreset stay the local env's.

A remote batch of N envs is N worlds on one gRPC channel (one HTTP/2 connection, a stream per
world), stepped concurrently. The server names observations as the local env does;
``segmentation`` travels as uint32 (dm_env_rpc has no uint16) and is returned as uint16.
Paths among the settings (``scenes``, ``replica``, ``gripper``) are the server's paths.
"""

from __future__ import annotations

import json
import os
import queue
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from r2s2r import _r2s2r
from r2s2r.envs._core import RESET_OPTIONS

#: The largest message the client accepts, bytes: the server's own default limit.
MAX_MESSAGE_BYTES: int = _r2s2r.serve_defaults()["max_message_bytes"]

#: google.rpc codes of the server's error responses, and the Python exception each becomes.
_ERRORS = {3: ValueError, 5: LookupError, 7: PermissionError, 8: RuntimeError, 9: RuntimeError, 16: PermissionError}


#: numpy dtypes of the tensor payloads the server sends.
_DTYPES = {
    "floats": np.float32,
    "doubles": np.float64,
    "int32s": np.int32,
    "int64s": np.int64,
    "uint8s": np.uint8,
    "uint32s": np.uint32,
    "uint64s": np.uint64,
    "bools": np.bool_,
}


def unpack(tensor):
    """A tensor the server sent as a numpy array (or a Python scalar or string for shape ()).
    The server sends full shapes, so this skips dm_env_rpc's general unpacking, which reads a
    4096-point cloud element by element (1.1 ms against 0.02 ms here)."""
    kind = tensor.WhichOneof("payload")
    if kind == "strings":
        values = list(tensor.strings.array)
        return values[0] if not tensor.shape else np.array(values).reshape(tensor.shape)
    if kind == "uint8s":
        a = np.frombuffer(tensor.uint8s.array, dtype=np.uint8)
    else:
        a = np.array(getattr(tensor, kind).array, dtype=_DTYPES[kind])
    return a[0].item() if not tensor.shape else a.reshape(tuple(tensor.shape))


def _require_client():
    try:
        import grpc
        from dm_env_rpc.v1 import dm_env_rpc_pb2, error, tensor_utils
    except ImportError as e:  # pragma: no cover - both are dependencies of r2s2r
        raise ImportError(f"a remote env needs grpcio and dm-env-rpc ({e}): pip install grpcio dm-env-rpc") from e
    return grpc, dm_env_rpc_pb2, error, tensor_utils


class _Stream:
    """One world's stream. Unlike dm_env_rpc's ``Connection``, which waits for each answer
    before it sends the next request, ``send`` writes several requests ahead and then reads
    their answers in order: a reset and its first step cost one round trip."""

    def __init__(self, channel, metadata=None):
        from dm_env_rpc.v1 import dm_env_rpc_pb2_grpc

        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        stub = dm_env_rpc_pb2_grpc.EnvironmentStub(channel)
        self._responses = stub.Process(iter(self._requests.get, None), metadata=metadata)

    def send(self, *requests):
        """The answers to ``requests``, in order; the first error among them is raised (as
        dm_env_rpc's ``DmEnvRpcError``) once all were read."""
        from dm_env_rpc.v1 import message_utils

        packed = [message_utils.pack_environment_request(r) for r in requests]
        for p in packed:
            self._requests.put(p.environment_request)
        answers = [next(self._responses) for _ in packed]
        out = [message_utils.unpack_environment_response(a, p.field_name) for a, p in zip(answers, packed)]
        return out[0] if len(out) == 1 else out

    def close(self) -> None:
        self._requests.put(None)


def _tensor(tensor_utils, name: str, value) -> Any:
    """A world setting as a dm_env_rpc tensor (strings, bools, ints, floats and flat arrays)."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, (bool, np.bool_)):
        return tensor_utils.pack_tensor(np.bool_(value))
    if isinstance(value, (int, np.integer)):
        return tensor_utils.pack_tensor(np.int64(value))
    if isinstance(value, (float, np.floating)):
        return tensor_utils.pack_tensor(np.float64(value))
    if isinstance(value, str):
        return tensor_utils.pack_tensor(value)
    a = np.asarray(value)
    if a.dtype.kind in "iu":
        return tensor_utils.pack_tensor(a.astype(np.int64).ravel())
    if a.dtype.kind == "f":
        return tensor_utils.pack_tensor(a.astype(np.float64).ravel())
    raise ValueError(f"{name}: value {value!r}: cannot be sent to a server (a string, number, or numbers)")


def world_settings(env_id: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The create-world settings of an env's keyword arguments (None values left to the server)."""
    *_, tensor_utils = _require_client()
    out = {"id": _tensor(tensor_utils, "id", env_id)}
    for name, value in kwargs.items():
        if value is None:
            continue
        if name == "grasp_config":
            fields = value.to_dict() if hasattr(value, "to_dict") else dict(value)
            value = json.dumps(fields)
        if name == "gripper" and isinstance(value, _r2s2r.Gripper):
            raise ValueError("gripper: a loaded Gripper cannot be sent to a server; name it or give its path there")
        out[name] = _tensor(tensor_utils, name, value)
    return out


def _is_array(name: str) -> bool:
    """Whether observation ``name`` is one of the env's arrays (not reward, info, outcome, spec or
    a picture)."""
    return "." not in name and name not in ("reward", "spec") and not name.startswith("render_")


def _status(e) -> str:
    code = getattr(e, "code", None)
    return f"{code().name}: {e.details()}" if callable(code) else "the stream ended"


class RemoteCore:
    """The interface of the native ``GraspEnvs`` batch, over ``num_envs`` worlds of a server."""

    def __init__(
        self,
        server: str,
        num_envs: int,
        settings: Mapping[str, Any],
        *,
        token: str | None = None,
        ca: str | os.PathLike | None = None,
        render_mode: str | None = None,
        timeout: float = 30.0,
    ):
        grpc, pb, error, tensor_utils = _require_client()
        self._grpc, self._pb, self._error, self._tu = grpc, pb, error, tensor_utils
        options = [
            ("grpc.max_receive_message_length", MAX_MESSAGE_BYTES),
            ("grpc.max_send_message_length", MAX_MESSAGE_BYTES),
        ]
        if ca is not None:
            creds = grpc.ssl_channel_credentials(root_certificates=Path(ca).read_bytes())
            self._channel = grpc.secure_channel(server, creds, options=options)
        else:
            self._channel = grpc.insecure_channel(server, options=options)
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout)
        except grpc.FutureTimeoutError:
            self._channel.close()
            raise ConnectionError(
                f"server {server}: no answer within {timeout:g} s (is `r2s2r serve` running?)"
            ) from None
        metadata = [("authorization", f"Bearer {token}")] if token else None
        self.server = server
        self._conns = [_Stream(self._channel, metadata=metadata) for _ in range(int(num_envs))]
        self._pool = ThreadPoolExecutor(max_workers=len(self._conns)) if len(self._conns) > 1 else None
        self._worlds: list[str] = []
        self._closed = False
        env_id = "R2S2RClutterRemoval" if settings.get("clutter") else "R2S2RGrasp"
        request = pb.CreateWorldRequest(settings=world_settings(env_id, settings))
        specs = None
        try:
            for conn in self._conns:
                self._worlds.append(self._send(conn, request).world_name)
                specs = self._send(conn, pb.JoinWorldRequest(world_name=self._worlds[-1])).specs
        except BaseException:
            self.close()
            raise
        self._names = {uid: s.name for uid, s in specs.observations.items()}
        uid = {name: u for u, name in self._names.items()}
        self._action_uid = next(iter(specs.actions))
        # The constant spec is read once; every step asks for the rest, and for the picture of
        # the render mode (the server renders the state it stepped to).
        render = {"rgb_array": "render_rgb", "depth_array": "render_depth"}.get(render_mode)
        skip = {"spec", "render_rgb", "render_depth"} - {render}
        self._requested = sorted(u for u, n in self._names.items() if n not in skip)
        self._render = render
        self._pictures: list = [None] * len(self._conns)
        first = self._send(self._conns[0], pb.StepRequest(requested_observations=[uid["spec"]]))
        self._spec = json.loads(tensor_utils.unpack_tensor(first.observations[uid["spec"]]))
        self._spec["num_envs"] = len(self._conns)
        # A single-grasp episode's final observation repeats the reset's (the core's rule), so
        # its step asks only for reward, info and outcome and reuses what the reset sent.
        self._repeat = not self._spec["clutter"]
        small = [u for u in self._requested if not _is_array(self._names[u])]
        self._step_requested = small if self._repeat else self._requested
        self._last: list[dict | None] = [None] * len(self._conns)
        self._logs: list[dict | None] = [None] * len(self._conns)

    def _send(self, conn, *requests):
        try:
            return conn.send(*requests)
        except self._error.DmEnvRpcError as e:
            raise _ERRORS.get(e.code, RuntimeError)(f"server {self.server}: {e.message}") from None
        except (self._grpc.RpcError, StopIteration) as e:
            raise ConnectionError(f"server {self.server}: the connection failed ({_status(e)})") from None

    def _map(self, f, items):
        return list(self._pool.map(f, items)) if self._pool and len(items) > 1 else [f(x) for x in items]

    def spec(self) -> dict:
        return dict(self._spec)

    def _observe(self, response) -> tuple[dict, dict, dict]:
        obs, info, outcome = {}, {}, {}
        for u, t in response.observations.items():
            name, value = self._names[u], unpack(t)
            if name.startswith("info."):
                info[name[5:]] = value
            elif name.startswith("outcome."):
                outcome[name[8:]] = value
            elif name.startswith("render_"):
                outcome["_picture"] = value
            elif name == "segmentation":
                obs[name] = np.asarray(value, dtype=np.uint16)
            else:
                obs[name] = value
        return obs, info, outcome

    @staticmethod
    def _stack(observations: list[dict]) -> dict:
        return {k: np.stack([o[k] for o in observations]) for k in observations[0] if k != "reward"}

    def reset(self, indices, seeds, *, scene_index=None, scene_id=None, variant=None, target=None):
        indices, seeds = [int(i) for i in indices], [int(s) for s in seeds]
        if len(indices) != len(seeds):
            raise ValueError(f"seeds: {len(seeds)} seeds for {len(indices)} indices {indices}: one seed per index")
        given = {"scene_index": scene_index, "scene_id": scene_id, "variant": variant, "target": target}
        options = {k: v for k, v in given.items() if v is not None}
        settings = {k: _tensor(self._tu, k, v) for k, v in options.items()}

        def one(job):
            i, seed = job
            conn = self._conns[i]
            request = self._pb.ResetRequest(settings={**settings, "seed": self._tu.pack_tensor(np.uint64(seed))})
            _, first = self._send(conn, request, self._pb.StepRequest(requested_observations=self._requested))
            obs, info, extra = self._observe(first)
            self._pictures[i] = extra.get("_picture")
            self._last[i] = obs
            self._logs[i] = {"seed": seed, **given, "actions": []}
            return obs, info

        out = self._map(one, list(zip(indices, seeds)))
        return self._stack([o for o, _ in out]), [i for _, i in out]

    def step(self, actions):
        rows = np.asarray(actions, dtype=np.float64)
        if rows.shape != (len(self._conns), 8):
            raise ValueError(f"actions: shape {rows.shape}, expected {(len(self._conns), 8)}")
        out = self._map(lambda i: self._step_env(i, rows[i]), list(range(len(self._conns))))
        obs = self._stack([o[0] for o in out])
        reward = np.array([o[1] for o in out], dtype=np.float64)
        terminated = np.array([o[2] for o in out], dtype=bool)
        truncated = np.array([o[3] for o in out], dtype=bool)
        return obs, reward, terminated, truncated, [o[4] for o in out]

    def _step_env(self, i: int, action):
        """World ``i``'s step with ``action`` (8 floats): observation, reward, terminated,
        truncated, info; the action is logged for replay."""
        if self._logs[i] is None:
            raise RuntimeError("step() before reset(): call reset() first")
        # The local env clips to [-1, 1]; the protocol refuses values outside the spec's bounds.
        row = np.where(np.isnan(action), action, np.clip(action, -1.0, 1.0))
        request = self._pb.StepRequest(
            actions={self._action_uid: self._tu.pack_tensor(row)}, requested_observations=self._step_requested
        )
        response = self._send(self._conns[i], request)
        obs, info, outcome = self._observe(response)
        if self._repeat:
            obs = {**self._last[i], "reward": obs["reward"]}
        self._pictures[i] = outcome.pop("_picture", None)
        self._logs[i]["actions"].append([float(v) for v in action])
        outcome["failure_reason"] = outcome["failure_reason"] or None
        state = response.state
        return (
            obs,
            float(obs["reward"]),
            state == self._pb.TERMINATED,
            state == self._pb.INTERRUPTED,
            {**info, **outcome},
        )

    def _picture(self, index: int, render: str):
        if self._render != render:
            raise ValueError(f"a remote env renders only its own render_mode ({self._render!r})")
        if self._pictures[index] is None:
            raise RuntimeError("render() before reset(): call reset() first")
        return self._pictures[index]

    def render_rgb(self, index: int, width: int, height: int):
        """The last reset's or step's picture (the server drew it at the env's render_size)."""
        return self._picture(index, "render_rgb")

    def render_depth(self, index: int):
        """The first camera's depth in the last observation."""
        return self._picture(index, "render_depth")

    def grasp_to_action(self, pose, width: float):
        s = self._spec
        return _r2s2r.grasp_to_action(pose, width, s["workspace_min"], s["workspace_max"], s["max_width"])

    def episodes(self) -> list[dict | None]:
        return [None if log is None else {**log, "actions": list(log["actions"])} for log in self._logs]

    def replay(self, episodes) -> None:
        """Rebuilds each world's episode: a reset with its seed and options, its actions again."""
        for i, ep in enumerate(episodes):
            if ep is None:
                continue
            self.reset([i], [ep["seed"]], **{k: ep.get(k) for k in RESET_OPTIONS})
            for a in ep["actions"]:
                self._step_env(i, np.asarray(a, dtype=np.float64))

    def close(self) -> None:
        """Ends the streams and closes the channel: the server frees a connection's worlds when
        its stream ends, so nothing waits on a server that may be gone."""
        if getattr(self, "_closed", True):
            return
        self._closed = True
        for conn in self._conns:
            conn.close()
        if self._pool is not None:
            self._pool.shutdown(wait=False)
        self._channel.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass
