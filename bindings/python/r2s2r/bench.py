"""The benchmarks of ``r2s2r bench``: release-build timings of labelling, Ray, reconstruction and
the env, as medians. Each takes the parsed ``r2s2r bench`` arguments and returns a JSON-ready dict.
"""

from __future__ import annotations

import json
import os
import time


def ten_object_scene(seed: int) -> str:
    """A generated 10-object test scene in a temporary folder."""
    import tempfile

    from r2s2r import scenes

    out = tempfile.mkdtemp(prefix="r2s2r-bench-scene-")
    scenes.generate("test", 1, seed, out, min_objects=10, max_objects=10)
    return os.path.join(out, sorted(f for f in os.listdir(out) if f.endswith(".json"))[0])


def pybullet_trial_ms(path: str) -> float | None:
    """Median CPU ms per clutter trial of VGN's PyBullet configuration in a peers' results file."""
    with open(path) as lines:
        for line in lines:
            if not line.startswith("{"):
                continue
            r = json.loads(line)
            if r.get("sim") == "pybullet" and "vgn" in r.get("config", "") and "variants" in r:
                return r["variants"]["clutter"]["cpu_ms"]["median"]
    return None


def bench_label(args) -> dict:
    """Labels one scene once with every core and reports the cost per labelled grasp."""
    import tempfile

    from r2s2r.label import label

    scene = args.scene or ten_object_scene(args.seed)
    out = os.path.join(tempfile.mkdtemp(prefix="r2s2r-bench-label-"), "labels.npz")
    cpu0 = time.process_time()
    r = label(scene, out, seed=args.seed, progress=False, candidates=args.candidates, trials=args.label_trials)
    r["cpu_seconds"] = time.process_time() - cpu0
    trials = r["candidates"] * r["trials"]
    r["ms_per_trial_wall"] = 1e3 * r["seconds"] / max(trials, 1)
    r["load_average"] = os.getloadavg()
    if args.peer_results:
        ms = pybullet_trial_ms(args.peer_results)
        if ms is not None:
            # The same trials in VGN's labeller, one PyBullet process per core.
            est = ms * trials / 1e3 / r["threads"]
            r["pybullet_vgn_estimate_seconds"] = est
            r["speedup_vs_pybullet_vgn"] = est / r["seconds"]
    return r


def bench_reconstruct(args) -> dict:
    """Median over ``--repeats`` replicas of one scene (after one untimed run that loads the model)."""
    import statistics
    import tempfile

    from r2s2r import reconstruct, shipped

    scene = args.scene or os.path.join(shipped.scenes(), "test_0000.json")
    model = reconstruct.occupancy_model(None) if args.method == "convonet" else None
    runs = []
    repeats = max(1, args.repeats)
    for k in range(repeats + 1):
        with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
            r = reconstruct.reconstruct(scene, out, method=args.method, model=model, cache_dir=cache, metrics_points=0)
        n = len(r["objects"])
        if k > 0:
            runs.append({"wall": r["seconds"] / n, **{s: v / n for s, v in r["stage_seconds"].items()}})
    return {
        "scene": scene,
        "method": args.method,
        "objects": n,
        "repeats": repeats,
        "seconds_per_object": {key: statistics.median(r[key] for r in runs) for key in runs[0]},
        "wall_per_object_runs": [round(r["wall"], 3) for r in runs],
        "load_average": os.getloadavg(),
    }


def bench_ray(args) -> dict:
    """Labelling throughput (labelled candidates per second) locally and on Ray with 1 and 2
    workers, the same run each time (same seed, same bytes), median of ``--repeats``."""
    import statistics
    import tempfile

    import ray

    from r2s2r.label import label

    scene = args.scene or ten_object_scene(args.seed)
    settings = {"candidates": args.candidates, "trials": args.label_trials}
    result: dict = {"scene": scene, **settings, "load_average_start": os.getloadavg()}
    for name, workers in [("local", None), ("ray_1_worker", 1), ("ray_2_workers", 2)]:
        if workers is not None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        times = []
        for _ in range(max(1, args.repeats)):
            out = os.path.join(tempfile.mkdtemp(prefix="r2s2r-bench-ray-"), "labels.npz")
            t = time.perf_counter()
            r = label(scene, out, seed=args.seed, progress=False, ray=None if workers is None else "local", **settings)
            times.append(time.perf_counter() - t)
        if workers is not None:
            ray.shutdown()
        med = statistics.median(times)
        result[name] = {"seconds_median": med, "candidates_per_second": r["candidates"] / med, "runs": times}
    base = result["local"]["seconds_median"]
    for name in ("ray_1_worker", "ray_2_workers"):
        result[name]["speed_vs_local"] = base / result[name]["seconds_median"]
    result["load_average_end"] = os.getloadavg()
    return result


def top_down_actions(obs: dict, env):
    """Per sub-env, a top-down grasp 3 cm below the top of the target's points, at their centre."""
    import numpy as np

    rows = []
    for points, seg, target in zip(obs["points"], obs["segmentation"], obs["target"][:, 0], strict=True):
        mine = points[seg == target]
        if len(mine) == 0:
            rows.append(np.zeros(8))
            continue
        (lo, hi), top = np.percentile(mine[:, :2], [5, 95], axis=0), mine[:, 2].max()
        pose = np.diag([1.0, -1.0, -1.0, 1.0])
        pose[:3, 3] = [*(0.5 * (lo + hi)), max(top - 0.03, 0.01)]
        rows.append(env.grasp_to_action(pose, 0.08))
    return np.asarray(rows, dtype=np.float32)


def bench_env(args) -> dict:
    """Grasp attempts per second (reset + policy + step, observation included), single env and
    native vector env, over the same episodes; the median of ``--repeats`` timed passes.

    Process CPU time (all threads) per attempt is reported beside the wall time: on a loaded
    machine the wall time mostly measures waiting for a core, the CPU time still the work.
    """
    import statistics
    import time

    import gymnasium as gym
    import numpy as np

    kwargs = {"variant": args.scene_variant, "obs_mode": args.obs_mode}
    if args.policy == "top-down":
        kwargs.update(obs_mode="pointcloud", target="random")
    n = args.num_envs
    out = {"attempts": args.attempts, "repeats": args.repeats, "num_envs": n, "policy": args.policy, **kwargs}
    env = gym.make("R2S2RGrasp", **kwargs)
    # Sub-env i reset with seed s runs what R2S2RGraspEnv.reset(seed=s) runs, so the vector env
    # times the very same episodes; its resets are explicit (autoreset disabled) and timed.
    vec = gym.make_vec("R2S2RGrasp", num_envs=n, autoreset_mode="disabled", **kwargs)
    seeds = [args.seed + k for k in range(args.attempts - args.attempts % n)]

    def act(obs: dict, seeds: list[int]) -> np.ndarray:
        """(len(seeds), 8) actions; a random action depends only on its episode's seed."""
        if args.policy == "random":
            return np.stack([np.random.default_rng(s).uniform(-1, 1, 8) for s in seeds]).astype(np.float32)
        return top_down_actions(obs, env.unwrapped)

    def single_pass() -> int:
        wins = 0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            wins += env.step(act({k: v[None] for k, v in obs.items()}, [s])[0])[4]["is_success"]
        return wins

    def vector_pass() -> int:
        wins = 0
        for i in range(0, len(seeds), n):
            obs, _ = vec.reset(seed=seeds[i : i + n])
            wins += int(vec.step(act(obs, seeds[i : i + n]))[1].sum())
        return wins

    for name, run_pass in (("single", single_pass), ("vector", vector_pass)):
        run_pass()  # fills the per-scene caches (worlds, clean views)
        rates, cpu = [], []
        for _ in range(args.repeats):
            t, c = time.perf_counter(), time.process_time()
            wins = run_pass()
            rates.append(len(seeds) / (time.perf_counter() - t))
            cpu.append((time.process_time() - c) / len(seeds))
        out[name] = {
            "attempts_per_s": statistics.median(rates),
            "cpu_s_per_attempt": statistics.median(cpu),
            "successes": wins,
        }
    out["speedup"] = out["vector"]["attempts_per_s"] / out["single"]["attempts_per_s"]
    return out


#: The env of ``r2s2r bench serve``: point clouds, and a random target for the top-down policy.
SERVE_ENV = {"obs_mode": "pointcloud", "target": "random"}
#: Episodes the killed client completes before it is killed in the middle of its next one.
KILL_AFTER = 3
#: Seconds between two malformed requests: a steady stream that leaves the cores to the clients.
MALFORMED_INTERVAL = 0.02


def client_seeds(args, client: int) -> list[int]:
    """The episode seeds of a client of ``bench serve``: disjoint, from its index."""
    return [args.seed + client * args.episodes + k for k in range(args.episodes)]


def new_record() -> dict:
    """What :func:`run_episodes` fills."""
    return {"outcomes": [], "reset_s": [], "step_s": [], "error": None}


def run_episodes(env, seeds, deadline: float, record: dict) -> None:
    """Runs a top-down grasp per seed until ``deadline`` (time.monotonic), appending each
    episode's (seed, reward, failure reason) and its reset and step seconds to ``record``."""
    for s in seeds:
        if time.monotonic() > deadline:
            return
        t = time.perf_counter()
        obs, _ = env.reset(seed=s)
        record["reset_s"].append(time.perf_counter() - t)
        action = top_down_actions({k: v[None] for k, v in obs.items()}, env.unwrapped)[0]
        t = time.perf_counter()
        _, reward, _, _, info = env.step(action)
        record["step_s"].append(time.perf_counter() - t)
        record["outcomes"].append((s, reward, info["failure_reason"]))


def serve_client(address, key, seeds, start, deadline, queue, started=None) -> None:
    """A client process of ``bench serve``: its env on the server, then its episodes once
    ``start`` is set. With ``started`` (the client to kill) all but the last episode, then the
    last one's reset; it sets ``started`` and waits, mid-episode, to be killed."""
    import gymnasium as gym

    record = new_record()
    try:
        env = gym.make("R2S2RGrasp", server=address, **SERVE_ENV)
        queue.put(("ready", key))
        start.wait()
        cpu = time.process_time()
        run_episodes(env, seeds if started is None else seeds[:-1], deadline, record)
        record["cpu_s"] = time.process_time() - cpu
        if started is not None:
            env.reset(seed=seeds[-1])
            started.set()
            time.sleep(max(deadline - time.monotonic(), 0))
        env.close()
    except Exception as e:  # noqa: BLE001 - reported to the parent, which fails the run
        record["error"] = repr(e)
    record["finished"] = time.monotonic()
    queue.put(("done", key, record))


def malformed_stream(address, start, stop, deadline, queue) -> None:
    """A process of ``bench serve`` that sends malformed requests beside the clients until
    ``stop``, counting per kind those sent and those refused (an error response or a gRPC
    error status); the first answer of each kind that was not a refusal is kept."""
    import grpc
    import numpy as np
    from dm_env_rpc.v1 import connection, error, tensor_utils
    from dm_env_rpc.v1 import dm_env_rpc_pb2 as pb
    from google.protobuf import any_pb2

    from r2s2r import remote

    pack = tensor_utils.pack_tensor
    report: dict = {"counts": {}, "unanswered": {}, "stream_broken": None, "world_alive": None, "error": None}
    try:
        channel = grpc.insecure_channel(address)
        raw = channel.stream_stream(
            "/dm_env_rpc.v1.Environment/Process", request_serializer=lambda b: b, response_deserializer=lambda b: b
        )
        # One stream holds a world mid-episode (the action cases need one), one never joins.
        joined, free = connection.Connection(channel), connection.Connection(channel)
        settings = remote.world_settings("R2S2RGrasp", SERVE_ENV)
        joined.send(pb.JoinWorldRequest(world_name=joined.send(pb.CreateWorldRequest(settings=settings)).world_name))

        def begin(seed: int) -> None:
            joined.send(pb.ResetRequest(settings={"seed": pack(np.uint64(seed))}))
            joined.send(pb.StepRequest())

        def action(a) -> pb.StepRequest:
            return pb.StepRequest(actions={1: pack(a)})

        begin(0)
        rng = np.random.default_rng(0)
        cases = {
            "action_wrong_shape": (joined, lambda: action(np.zeros(7))),
            "action_nan": (joined, lambda: action(np.full(8, np.nan))),
            "action_out_of_bounds": (joined, lambda: action(np.full(8, 2.0))),
            "action_string": (joined, lambda: action(np.array("grasp"))),
            "action_unknown_uid": (joined, lambda: pb.StepRequest(actions={7: pack(np.zeros(8))})),
            "observation_unknown_uid": (joined, lambda: pb.StepRequest(requested_observations=[10**6])),
            "reset_unknown_setting": (joined, lambda: pb.ResetRequest(settings={"bogus": pack(1)})),
            "reset_negative_seed": (joined, lambda: pb.ResetRequest(settings={"seed": pack(np.int64(-1))})),
            "join_unknown_world": (free, lambda: pb.JoinWorldRequest(world_name="no-such-world")),
            "step_before_join": (free, lambda: pb.StepRequest()),
            "create_unknown_setting": (free, lambda: pb.CreateWorldRequest(settings={**settings, "bogus": pack(1)})),
            "create_unknown_id": (free, lambda: pb.CreateWorldRequest(settings={"id": pack("Nope")})),
            "create_without_id": (free, lambda: pb.CreateWorldRequest()),
            # Each on a raw stream of its own: a message the server cannot decode ends its stream.
            "empty_request": (None, lambda: b""),
            "extension_request": (None, lambda: pb.EnvironmentRequest(extension=any_pb2.Any()).SerializeToString()),
            "random_bytes": (None, lambda: rng.bytes(int(rng.integers(1, 256)))),
        }

        def refused(conn, request) -> str | None:
            """None when the server refused ``request``, else what it answered."""
            try:
                if conn is not None:
                    return str(conn.send(request))
                answers = [pb.EnvironmentResponse.FromString(b) for b in raw(iter([request]), timeout=30)]
                if answers and answers[0].WhichOneof("payload") == "error":
                    return None
                return str(answers[0]) if answers else "no response: the stream ended with status OK"
            except error.DmEnvRpcError:
                return None
            except grpc.RpcError as e:
                if e.code() == grpc.StatusCode.DEADLINE_EXCEEDED:
                    return "no answer within 30 s"
                if conn is not None:
                    report["stream_broken"] = repr(e)
                return None

        counts = report["counts"] = {kind: [0, 0] for kind in cases}
        queue.put(("ready", "malformed"))
        start.wait()
        while report["stream_broken"] is None and not stop.is_set() and time.monotonic() < deadline:
            for kind, (conn, make) in cases.items():
                answer = refused(conn, make())
                counts[kind][0] += 1
                counts[kind][1] += answer is None
                if answer is not None:
                    report["unanswered"].setdefault(kind, answer[:300])
                if report["stream_broken"]:
                    break
                time.sleep(MALFORMED_INTERVAL)
        if report["stream_broken"] is None:
            # The world that took every bad action still runs an episode.
            begin(1)
            report["world_alive"] = joined.send(action(np.zeros(8))).state == pb.TERMINATED
        channel.close()
    except Exception as e:  # noqa: BLE001 - reported to the parent, which fails the run
        report["error"] = repr(e)
    queue.put(("done", "malformed", report))


def creatable_worlds(address: str, limit: int) -> int:
    """How many worlds a fresh client may create, one per stream, on a server started with
    ``--max-worlds limit``: ``limit`` when every other client's worlds were freed (limit + 1
    when the server allows more)."""
    import grpc
    from dm_env_rpc.v1 import connection, error
    from dm_env_rpc.v1 import dm_env_rpc_pb2 as pb

    from r2s2r import remote

    request = pb.CreateWorldRequest(settings=remote.world_settings("R2S2RGrasp", SERVE_ENV))
    created = 0
    with grpc.insecure_channel(address) as channel:
        conns = [connection.Connection(channel) for _ in range(limit + 1)]
        try:
            for conn in conns:
                conn.send(request)
                created += 1
        except error.DmEnvRpcError as e:
            if e.code != 8:  # RESOURCE_EXHAUSTED is the limit; anything else is a failure
                raise
        for conn in conns:
            conn.close()
    return created


def cpu_seconds(pid: int) -> float:
    """A process's CPU seconds so far, all threads (utime + stime of /proc/PID/stat)."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mib(pid: int) -> dict:
    """A process's resident memory now and at its peak (VmRSS, VmHWM), MiB."""
    with open(f"/proc/{pid}/status") as status:
        fields = dict(line.split(":", 1) for line in status)
    return {key: int(fields[name].split()[0]) / 1024 for key, name in (("now", "VmRSS"), ("peak", "VmHWM"))}


def bench_serve(args) -> dict:
    """A bounded load on ``r2s2r serve``: ``--clients`` processes run ``--episodes`` top-down
    grasps each through one server, beside a client killed mid-episode and a stream of
    malformed requests, against the same episodes in this process.

    The in-process baseline is the faster of the single env and the native vector env of
    ``--clients`` sub-envs over the same seeds; the single env's outcomes are the reference
    that every served episode must equal. Both sides first run client 0's seeds once untimed,
    so that neither pays for loading the scenes in its timed window. The server runs with
    ``--max-worlds`` the load's worlds, so that a fresh client creating as many at the end
    shows that every world was freed. ``failures`` lists each promise broken (the command then
    exits nonzero); past ``--timeout`` s the run stops and reports what it has.
    """
    import multiprocessing
    import queue as queues
    import re
    import signal
    import subprocess
    import sys
    import tempfile

    import gymnasium as gym
    import numpy as np

    from r2s2r.envs import R2S2RGraspVectorEnv

    t0 = time.monotonic()
    deadline = t0 + args.timeout
    n, worlds = args.clients, args.clients + 2  # the clients, the killed one, the malformed stream's
    log = tempfile.TemporaryFile(mode="w+")
    server = subprocess.Popen(
        [sys.executable, "-m", "r2s2r.cli", "serve", "--address", "127.0.0.1:0", "--max-worlds", str(worlds)],
        stdout=subprocess.PIPE,
        stderr=log,
        text=True,
    )
    try:
        found = re.search(r"grpc://(\S+)", server.stdout.readline())
        if found is None:
            server.wait()
            log.seek(0)
            raise RuntimeError(f"r2s2r serve did not start: {log.read()[-2000:]}")
        address = found.group(1)
        rss_start = rss_mib(server.pid)["now"]
        out: dict = {"clients": n, "episodes_per_client": args.episodes, "env": SERVE_ENV, "policy": "top-down"}

        seeds = [client_seeds(args, c) for c in range(n)]
        env = gym.make("R2S2RGrasp", **SERVE_ENV)
        vec = R2S2RGraspVectorEnv(num_envs=n, autoreset_mode="disabled", **SERVE_ENV)

        def vector_episodes(batches, record: dict) -> None:
            for batch in batches:
                if time.monotonic() > deadline:
                    return
                obs, _ = vec.reset(seed=list(batch))
                _, reward, _, _, info = vec.step(top_down_actions(obs, vec))
                record["outcomes"] += zip(batch, reward.tolist(), info["failure_reason"].tolist())

        # The warm-ups, untimed: the server's in a world whose scenes and caches later worlds of
        # the same settings share, this process's in the very envs it times.
        remote = gym.make("R2S2RGrasp", server=address, **SERVE_ENV)
        run_episodes(remote, seeds[0], deadline, new_record())
        remote.close()
        run_episodes(env, seeds[0], deadline, new_record())
        vector_episodes([seeds[0][i : i + n] for i in range(0, len(seeds[0]) - n + 1, n)], new_record())
        in_process, outcomes = {}, {}
        for name, run in (
            ("single", lambda r: run_episodes(env, [s for row in seeds for s in row], deadline, r)),
            ("vector", lambda r: vector_episodes(zip(*seeds), r)),
        ):
            record = new_record()
            t, cpu = time.perf_counter(), time.process_time()
            run(record)
            seconds, cpu = time.perf_counter() - t, time.process_time() - cpu
            episodes = len(record["outcomes"])
            in_process[name] = {"episodes": episodes, "seconds": seconds, "episodes_per_s": episodes / seconds}
            in_process[name]["cpu_s_per_episode"] = cpu / max(episodes, 1)
            outcomes[name] = {s: (r, f) for s, r, f in record["outcomes"]}
        env.close()
        vec.close()
        expected = outcomes["single"]
        in_process["vector"]["num_envs"] = n
        in_process["vector"]["outcomes_match_single"] = all(expected.get(s) == o for s, o in outcomes["vector"].items())
        in_process["baseline"] = max(("single", "vector"), key=lambda k: in_process[k]["episodes_per_s"])
        out["in_process"] = in_process

        # The load: the clock starts once every process is ready.
        ctx = multiprocessing.get_context("spawn")
        queue, start, stop, started = ctx.Queue(), ctx.Event(), ctx.Event(), ctx.Event()
        procs = {
            c: ctx.Process(target=serve_client, args=(address, c, seeds[c], start, deadline, queue), daemon=True)
            for c in range(n)
        }
        victim_seeds = client_seeds(args, n)[: KILL_AFTER + 1]
        procs["killed"] = ctx.Process(
            target=serve_client, args=(address, "killed", victim_seeds, start, deadline, queue, started), daemon=True
        )
        procs["malformed"] = ctx.Process(
            target=malformed_stream, args=(address, start, stop, deadline, queue), daemon=True
        )
        for p in procs.values():
            p.start()
        ready: set = set()
        records: dict = {}

        def take(timeout: float) -> None:
            """The next message, if any; a process gone without a report is reported as such."""
            try:
                message = queue.get(timeout=timeout)
            except queues.Empty:
                # A process puts its last message before it exits: one that is gone sent none.
                for key, p in procs.items():
                    if key not in records and p.exitcode is not None:
                        error = f"exited ({p.exitcode}) without a report"
                        records[key] = {**new_record(), "error": error, "finished": time.monotonic()}
                        ready.add(key)
                return
            ready.add(message[1])
            if message[0] == "done":
                records[message[1]] = message[2]

        while len(ready) < len(procs) and time.monotonic() < deadline and server.poll() is None:
            take(1.0)
        t_load, server_cpu = time.monotonic(), cpu_seconds(server.pid)
        start.set()
        killed = 0
        clients = [*range(n), "killed"]
        while any(c not in records for c in clients) and time.monotonic() < deadline and server.poll() is None:
            if started.is_set() and "killed" not in records:
                os.kill(procs["killed"].pid, signal.SIGKILL)
                procs["killed"].join()
                killed = int(procs["killed"].exitcode == -signal.SIGKILL)
                records["killed"] = None
            take(0.05)
        server_cpu = cpu_seconds(server.pid) - server_cpu if server.poll() is None else None
        stop.set()
        until = time.monotonic() + 30
        while "malformed" not in records and time.monotonic() < until:
            take(1.0)
        timed_out = time.monotonic() > deadline
        for p in procs.values():
            p.join(timeout=5)
            if p.is_alive():
                p.kill()
                p.join()

        done = [records[c] for c in range(n) if c in records]
        served = [o for r in done for o in r["outcomes"]]
        load_seconds = max((r["finished"] for r in done), default=t_load) - t_load
        out["server_episodes_per_s"] = len(served) / load_seconds if served else 0.0
        out["in_process_episodes_per_s"] = in_process[in_process["baseline"]]["episodes_per_s"]
        out["ratio"] = out["server_episodes_per_s"] / max(out["in_process_episodes_per_s"], 1e-9)
        out["load_seconds"] = load_seconds
        # CPU per episode holds on a busy machine, where wall time also measures the wait for a core.
        clients_cpu = sum(r.get("cpu_s", 0.0) for r in done) / max(len(served), 1)
        out["cpu_s_per_episode"] = {
            "in_process": in_process[in_process["baseline"]]["cpu_s_per_episode"],
            "server": None if server_cpu is None else server_cpu / max(len(served), 1),
            "clients": clients_cpu,
        }
        for key in ("step", "reset"):
            values = [v for r in done for v in r[f"{key}_s"]]
            p50, p99 = np.percentile(values, [50, 99]) * 1e3 if values else (None, None)
            out[f"{key}_latency_ms"] = {"p50": p50, "p99": p99}
        out["episodes_expected"] = n * args.episodes
        out["episodes_completed"] = len(served)
        errors = {c: r["error"] for c, r in records.items() if r and r["error"]}
        out["errors"] = errors
        out["killed_clients"] = killed
        malformed = records.get("malformed") or {}
        counts = malformed.get("counts", {})
        out["malformed_sent"] = sum(c[0] for c in counts.values())
        out["malformed_refused"] = sum(c[1] for c in counts.values())
        out["malformed"] = malformed
        mismatches = [(s, r, f, *expected[s]) for s, r, f in served if s in expected and expected[s] != (r, f)]
        checked = sum(s in expected for s, _, _ in served)
        server_alive = server.poll() is None
        if server_alive:
            # After the load a fresh client runs the first episode again and can fill every world.
            env = gym.make("R2S2RGrasp", server=address, **SERVE_ENV)
            record = new_record()
            run_episodes(env, seeds[0][:1], float("inf"), record)
            env.close()
            checked += 1
            mismatches += [(s, r, f, *expected[s]) for s, r, f in record["outcomes"] if expected.get(s) != (r, f)]
            out["worlds_creatable_at_end"] = creatable_worlds(address, worlds)
            rss = rss_mib(server.pid)
            out["server_rss_mib"] = {"start": rss_start, "end": rss["now"], "peak": rss["peak"]}
        out["outcomes_match"] = checked > 0 and not mismatches
        out["outcomes_checked"] = checked
        out["outcome_mismatches"] = mismatches[:10]
        out["server_alive"] = server_alive
        out["timed_out"] = timed_out
        server.send_signal(signal.SIGINT)
        try:
            out["server_exit_code"] = server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            out["server_exit_code"] = f"still running 30 s after SIGINT, killed: {server.wait()}"
        log.seek(0)
        out["server_stderr"] = log.read()[-2000:]
        out["wall_seconds"] = time.monotonic() - t0
        out["load_average"] = os.getloadavg()

        failures = []
        if not server_alive:
            failures.append(f"the server died (exit code {server.returncode})")
        if not out["outcomes_match"]:
            failures.append(f"outcomes differ from the in-process env's ({len(mismatches)} of {checked} episodes)")
        if errors:
            failures.append(f"processes failed (see errors): {sorted(errors, key=str)}")
        missing = [c for c in procs if c not in records]
        if missing:
            failures.append(f"no report from {missing}")
        if not timed_out and len(served) < out["episodes_expected"]:
            failures.append(f"episodes lost: {len(served)} of {out['episodes_expected']} completed")
        if killed != 1:
            failures.append("the client to kill mid-episode was not killed")
        if not out["malformed_sent"]:
            failures.append("no malformed request was sent")
        if out["malformed_refused"] < out["malformed_sent"]:
            failures.append(f"malformed requests not refused: {sorted(malformed['unanswered'])}")
        if malformed.get("stream_broken") or malformed.get("world_alive") is False:
            failures.append(f"malformed requests broke their stream or world: {malformed.get('stream_broken')}")
        if server_alive and out["worlds_creatable_at_end"] != worlds:
            failures.append(f"worlds not freed: a fresh client created {out['worlds_creatable_at_end']} of {worlds}")
        if timed_out:
            failures.append(f"stopped at --timeout {args.timeout:g} s: the report is partial")
        out["failures"] = failures
        return out
    finally:
        if server.poll() is None:  # an error above: the server must not outlive the bench
            server.kill()
            server.wait()
