"""The env server (``r2s2r serve``): dm_env_rpc's own compliance suite against it, the remote
Gymnasium env against the local one byte for byte, access rules, limits, and hostile requests."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import grpc
import gymnasium as gym
import numpy as np
import pytest
from dm_env_rpc.v1 import connection as dc
from dm_env_rpc.v1 import dm_env_adaptor, error, tensor_utils
from dm_env_rpc.v1 import dm_env_rpc_pb2 as pb
from dm_env_rpc.v1.compliance import create_destroy_world, join_leave_world, reset, reset_world, step
from gymnasium.utils.env_checker import check_env
from r2s2r import serve

# A small pointcloud world keeps the compliance suite's hundred steps quick.
SMALL = {"obs_mode": "pointcloud", "points": 64, "num_cameras": 2, "image_size": (80, 60)}


@pytest.fixture(scope="module")
def server():
    with serve.start("127.0.0.1:0") as s:
        yield s


def connect(address: str, metadata=None) -> dc.Connection:
    channel = grpc.insecure_channel(address)
    grpc.channel_ready_future(channel).result(timeout=30)
    return dc.Connection(channel, metadata=metadata)


def settings(env_id: str = "R2S2RGrasp", **kw) -> dict:
    from r2s2r.remote import world_settings

    return world_settings(env_id, kw)


def wait_for(predicate, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


# --- dm_env_rpc's compliance suite, subclassed against the server -------------------------------
# Each class gets a connection of its own on the module's server (the suite's tests are unittest
# methods; pytest runs them).


class _Served:
    address: str

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls._server = serve.start("127.0.0.1:0")
        cls.address = cls._server.address

    @classmethod
    def tearDownClass(cls):
        cls._server.stop()
        super().tearDownClass()


class TestCreateDestroyWorld(_Served, create_destroy_world.CreateDestroyWorld):
    def setUp(self):
        super().setUp()
        self._connection = connect(self.address)

    def tearDown(self):
        self._connection.close()
        super().tearDown()

    @property
    def required_world_settings(self):
        return {"id": tensor_utils.pack_tensor("R2S2RGrasp")}

    @property
    def invalid_world_settings(self):
        return {
            "obs_mode": tensor_utils.pack_tensor("lidar"),
            "bogus": tensor_utils.pack_tensor(1),
            "points": tensor_utils.pack_tensor(np.int64(0)),
            "scenes": tensor_utils.pack_tensor("/etc"),
        }

    @property
    def has_multiple_world_support(self):
        return True

    @property
    def connection(self):
        return self._connection


class _Joined(_Served):
    """A connection with a small world created (and, for the step and reset suites, joined)."""

    join = True

    def setUp(self):
        super().setUp()
        self._connection = connect(self.address)
        self._world = self._connection.send(pb.CreateWorldRequest(settings=settings(**SMALL))).world_name
        if self.join:
            self._specs = self._connection.send(pb.JoinWorldRequest(world_name=self._world)).specs

    def tearDown(self):
        super().tearDown()  # the suite's own tear-down leaves the world over this connection
        self._connection.send(pb.LeaveWorldRequest())
        self._connection.send(pb.DestroyWorldRequest(world_name=self._world))
        self._connection.close()

    @property
    def connection(self):
        return self._connection

    @property
    def world_name(self):
        return self._world


class TestJoinLeaveWorld(_Joined, join_leave_world.JoinLeaveWorld):
    join = False

    @property
    def invalid_join_settings(self):
        return {"bogus": tensor_utils.pack_tensor(1)}


class TestReset(_Joined, reset.Reset):
    join = False

    def join_world(self):
        return self._connection.send(pb.JoinWorldRequest(world_name=self._world)).specs


class TestResetWorld(_Joined, reset_world.ResetWorld):
    join = False


class TestStep(_Joined, step.Step):
    @property
    def specs(self):
        return self._specs

    @property
    def required_actions(self):
        # A top-down grasp in the middle of the workspace: every step runs a trial.
        a = np.array([0.0, 0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.5])
        return {1: tensor_utils.pack_tensor(a)}


# --- the remote Gymnasium env against the local one --------------------------------------------


@pytest.mark.parametrize("env_id,kw", [("R2S2RGrasp", {}), ("R2S2RClutterRemoval", {"obs_mode": "tsdf"})])
def test_remote_env_equals_local_byte_for_byte(server, env_id, kw):
    local = gym.make(env_id, **kw).unwrapped
    remote = gym.make(env_id, server=server.address, **kw).unwrapped
    assert remote.observation_space == local.observation_space
    assert remote.action_space == local.action_space
    assert remote._spec == local._spec
    rng = np.random.default_rng(0)
    for seed in (0, 7):
        (o1, i1), (o2, i2) = local.reset(seed=seed), remote.reset(seed=seed)
        assert i1 == i2
        for k in o1:
            assert o1[k].dtype == o2[k].dtype and o1[k].tobytes() == o2[k].tobytes(), k
        for _ in range(3):
            a = rng.uniform(-1, 1, 8).astype(np.float32)
            a[:3] = [0.0, 0.0, -0.6]
            r1, r2 = local.step(a), remote.step(a)
            assert r1[1:] == r2[1:], (r1[1:], r2[1:])
            for k in r1[0]:
                assert r1[0][k].tobytes() == r2[0][k].tobytes(), k
            if r1[2] or r1[3]:
                break
    check_env(remote)
    remote.close()
    assert wait_for(lambda: server.worlds == 0), "closing the env frees its world"


def test_remote_vector_env_and_rendering(server):
    kw = {"obs_mode": "pointcloud", "points": 128}
    local = gym.make_vec("R2S2RGrasp", num_envs=2, vectorization_mode="vector_entry_point", **kw)
    remote = gym.make_vec(
        "R2S2RGrasp", num_envs=2, vectorization_mode="vector_entry_point", server=server.address, **kw
    )
    (o1, _), (o2, _) = local.reset(seed=3), remote.reset(seed=3)
    assert all(np.array_equal(o1[k], o2[k]) for k in o1)
    a = np.tile(np.array([0.0, 0.0, -0.6, 0, 0, 0, 0, 0.5], dtype=np.float32), (2, 1))
    s1, s2 = local.step(a), remote.step(a)
    assert np.array_equal(s1[1], s2[1]) and np.array_equal(s1[2], s2[2])
    assert [i["episode_seed"] for i in s1[4]["final_info"]] == [i["episode_seed"] for i in s2[4]["final_info"]]
    remote.close()
    env = gym.make("R2S2RGrasp", server=server.address, render_mode="rgb_array", **kw)
    env.reset(seed=0)
    picture = env.render()
    mine = gym.make("R2S2RGrasp", render_mode="rgb_array", **kw)
    mine.reset(seed=0)
    assert picture.dtype == np.uint8 and np.array_equal(picture, mine.render())
    env.close()


def test_dm_env_adaptor_runs_episodes_and_bad_input_gets_a_status(server):
    conn = connect(server.address)
    env, world = dm_env_adaptor.create_and_join_world(
        conn, {"id": "R2S2RGrasp", **SMALL}, {}, requested_observations=dm_env_adaptor.AutoObservations.REQUEST_REWARD
    )
    assert env.reset().first()
    ts = env.step({"grasp": np.array([0.0, 0.0, -0.6, 0, 0, 0, 0, 0.5])})
    assert ts.last() and ts.reward in (0.0, 1.0)
    env.reset()
    bad = {
        "NaN": {1: tensor_utils.pack_tensor(np.array([np.nan] * 8))},
        "shape": {1: tensor_utils.pack_tensor(np.zeros((2, 8)))},
        "dtype": {1: tensor_utils.pack_tensor(np.zeros(8, np.float32))},
        "uid": {9: tensor_utils.pack_tensor(np.zeros(8))},
        "bounds": {1: tensor_utils.pack_tensor(np.full(8, 2.0))},
    }
    for what, actions in bad.items():
        with pytest.raises(error.DmEnvRpcError) as e:
            conn.send(pb.StepRequest(actions=actions))
        assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT.value[0], what
    assert "grasp[0]: value NaN" in _message(conn, {1: tensor_utils.pack_tensor(np.array([np.nan] * 8))})
    # The server goes on serving this connection and others.
    env.step({"grasp": np.zeros(8)})
    env.close()
    conn.send(pb.DestroyWorldRequest(world_name=world))
    with pytest.raises(error.DmEnvRpcError, match="before joining"):
        conn.send(pb.StepRequest())
    with pytest.raises(error.DmEnvRpcError, match="unknown setting"):
        conn.send(pb.CreateWorldRequest(settings={**settings(), "obs_moed": tensor_utils.pack_tensor("depth")}))
    with pytest.raises(error.DmEnvRpcError, match="outside the folders this server serves"):
        conn.send(pb.CreateWorldRequest(settings=settings(scenes="/etc")))
    conn.close()


def _message(conn, actions) -> str:
    try:
        conn.send(pb.StepRequest(actions=actions))
    except error.DmEnvRpcError as e:
        return e.message
    return ""


# --- access: token and binding rules -------------------------------------------------------------


def test_token_is_required_and_checked(tmp_path):
    token = tmp_path / "token"
    token.write_text("s3cret\n")
    with serve.start("127.0.0.1:0", token_file=token) as s:
        for metadata in (None, [("authorization", "Bearer wrong")], [("authorization", "s3cret")]):
            with pytest.raises(grpc.RpcError) as e:
                connect(s.address, metadata).send(pb.CreateWorldRequest(settings=settings()))
            assert e.value.code() == grpc.StatusCode.UNAUTHENTICATED
        ok = connect(s.address, [("authorization", "Bearer s3cret")])
        assert ok.send(pb.CreateWorldRequest(settings=settings())).world_name
        ok.close()
        env = gym.make("R2S2RGrasp", server=s.address, server_token="s3cret", **SMALL)
        env.reset(seed=1)
        env.close()
    token.write_text("\n")
    with pytest.raises(ValueError, match="token-file"):
        serve.start("127.0.0.1:0", token_file=token)


def test_binding_beyond_loopback_needs_a_token_or_insecure(tmp_path):
    with pytest.raises(ValueError, match="--insecure"):
        serve.start("0.0.0.0:0")
    with serve.start("0.0.0.0:0", insecure=True) as s:
        assert s.address.startswith("0.0.0.0:")
    token = tmp_path / "t"
    token.write_text("abc")
    serve.start("0.0.0.0:0", token_file=token).stop()
    out = subprocess.run(
        [sys.executable, "-m", "r2s2r.cli", "serve", "--address", "0.0.0.0:0"], capture_output=True, text=True
    )
    assert out.returncode == 2 and "--insecure" in out.stderr and "Traceback" not in out.stderr


# --- limits, dropped and idle connections, hostile bytes -----------------------------------------


def test_limits_are_error_statuses_and_dropped_connections_free_worlds():
    with serve.start("127.0.0.1:0", max_worlds_per_connection=2, max_worlds=3) as s:
        a = connect(s.address)
        a.send(pb.CreateWorldRequest(settings=settings()))
        a.send(pb.CreateWorldRequest(settings=settings()))
        with pytest.raises(error.DmEnvRpcError, match="max-worlds-per-connection") as e:
            a.send(pb.CreateWorldRequest(settings=settings()))
        assert e.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED.value[0]
        b = connect(s.address)
        b.send(pb.CreateWorldRequest(settings=settings()))
        with pytest.raises(error.DmEnvRpcError, match="--max-worlds"):
            b.send(pb.CreateWorldRequest(settings=settings()))
        assert s.worlds == 3
        # A client killed mid-episode: its world goes with its connection.
        code = (
            "import sys, grpc, numpy as np\n"
            "from dm_env_rpc.v1 import connection as dc, dm_env_rpc_pb2 as pb\n"
            "from r2s2r.remote import world_settings\n"
            "c = dc.Connection(grpc.insecure_channel(sys.argv[1]))\n"
            "w = c.send(pb.CreateWorldRequest(settings=world_settings('R2S2RGrasp', {}))).world_name\n"
            "c.send(pb.JoinWorldRequest(world_name=w)); c.send(pb.StepRequest())\n"
            "print('mid-episode', flush=True); import time; time.sleep(60)\n"
        )
        a.close()
        assert wait_for(lambda: s.worlds == 1)
        child = subprocess.Popen([sys.executable, "-c", code, s.address], stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "mid-episode"
        assert s.worlds == 2
        child.send_signal(signal.SIGKILL)
        child.wait()
        assert wait_for(lambda: s.worlds == 1), "a killed client's world is freed"
        b.close()


def test_idle_connections_are_closed():
    with serve.start("127.0.0.1:0", idle_timeout=0.5) as s:
        c = connect(s.address)
        c.send(pb.CreateWorldRequest(settings=settings()))
        assert wait_for(lambda: s.worlds == 0, timeout=5)
        with pytest.raises((grpc.RpcError, ValueError)):
            c.send(pb.CreateWorldRequest(settings=settings()))


def test_fuzzed_requests_never_crash_the_server(server):
    rng = np.random.default_rng(0)
    channel = grpc.insecure_channel(server.address)
    raw = channel.stream_stream(
        "/dm_env_rpc.v1.Environment/Process", request_serializer=lambda b: b, response_deserializer=lambda b: b
    )
    valid = pb.EnvironmentRequest(create_world=pb.CreateWorldRequest(settings=settings())).SerializeToString()
    frames = [rng.bytes(int(n)) for n in rng.integers(1, 400, 40)]
    frames += [valid[: len(valid) // 2], valid[:-1], b"\x0a\xff\xff\xff\xff\x0f" + b"\x00" * 8]
    frames += [bytes(b ^ 0x5A for b in valid), valid + rng.bytes(30)]
    for f in frames:
        try:
            for _ in raw(iter([f]), timeout=10):
                pass
        except grpc.RpcError:
            pass
    # Raw bytes that are not HTTP/2 at all, and a declared frame far larger than sent.
    for junk in (rng.bytes(4096), b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x7f\xff\xff\x00\x00\x00\x00\x00\x01"):
        host, port = server.address.rsplit(":", 1)
        with socket.create_connection((host, int(port)), timeout=5) as sock:
            sock.sendall(junk)
            sock.settimeout(2)
            try:
                sock.recv(1024)
            except OSError:
                pass
    # A message above the size limit is refused with a status naming the limit.
    big = pb.CreateWorldRequest(settings={"id": tensor_utils.pack_tensor("x" * (65 << 20))})
    with pytest.raises(grpc.RpcError) as e:
        connect(server.address).send(big)
    assert e.value.code() == grpc.StatusCode.OUT_OF_RANGE and "the limit is" in e.value.details()
    c = connect(server.address)
    assert c.send(pb.CreateWorldRequest(settings=settings())).world_name, "still serving"
    c.close()
    channel.close()


def test_serve_cli_help_and_ctrl_c(tmp_path):
    out = subprocess.run([sys.executable, "-m", "r2s2r.cli", "serve", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "dm_env_rpc" in out.stdout and "--token-file" in out.stdout
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = subprocess.Popen(
            [sys.executable, "-m", "r2s2r.cli", "serve", "--address", "127.0.0.1:0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        line = proc.stdout.readline()
        assert "dm_env_rpc on grpc://127.0.0.1:" in line, line
        proc.send_signal(sig)
        assert proc.wait(timeout=20) == 0, sig
        proc.stdout.close()
        proc.stderr.close()


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl to make a test certificate")
def test_tls_with_a_token(tmp_path):
    key, cert, token = tmp_path / "key.pem", tmp_path / "cert.pem", tmp_path / "token"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out", cert, "-days", "1"]
        + ["-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"],
        check=True,
        capture_output=True,
    )
    token.write_text("tls-token")
    with serve.start("127.0.0.1:0", tls_cert=cert, tls_key=key, token_file=token) as s:
        env = gym.make("R2S2RGrasp", server=s.address, server_ca=cert, server_token="tls-token", **SMALL)
        obs, info = env.reset(seed=2)
        assert info["episode_seed"] > 0
        env.close()
        # A plaintext client gets no service from a TLS server.
        with pytest.raises((grpc.RpcError, ConnectionError, grpc.FutureTimeoutError)):
            channel = grpc.insecure_channel(s.address)
            grpc.channel_ready_future(channel).result(timeout=3)
            dc.Connection(channel).send(pb.CreateWorldRequest(settings=settings()))
    with pytest.raises(ValueError, match="tls-key"):
        serve.start("127.0.0.1:0", tls_cert=cert)
