"""``r2s2r serve``: the env served over dm_env_rpc (gRPC) to other processes and hosts."""

from __future__ import annotations

import signal
import sys

#: The server's limits: keyword of ``r2s2r.serve.start``, type, help (defaults from the core).
LIMITS = (
    ("max_worlds_per_connection", int, "worlds one connection may hold"),
    ("max_worlds", int, "worlds on the server in all"),
    ("max_message_bytes", int, "largest request or response, bytes"),
    ("idle_timeout", float, "seconds of silence after which a connection and its worlds are closed"),
)


def add_parser(sub) -> None:
    from r2s2r.serve import DEFAULTS

    p = sub.add_parser(
        "serve",
        help="serve the env to other processes over dm_env_rpc (gRPC)",
        description="Serves R2S2RGrasp and R2S2RClutterRemoval over DeepMind's dm_env_rpc protocol. A client "
        "creates a world with the env's keyword arguments as settings (id, scenes, obs_mode, gripper, ...), "
        "joins it, resets it (seed, scene_index, scene_id, variant, target) and steps it with the 8-number grasp "
        "action; observations, reward and info arrive as named tensors. Python: gym.make('R2S2RGrasp', "
        "server='HOST:PORT'). Each connection's worlds are its own and are freed when it drops. Ctrl-C stops.",
    )
    p.add_argument("--address", default=DEFAULTS["address"], help="HOST:PORT to listen on (default %(default)s)")
    p.add_argument("--token-file", default=None, help="file with the bearer token every call must carry")
    p.add_argument("--tls-cert", default=None, help="PEM certificate chain: serve over TLS")
    p.add_argument("--tls-key", default=None, help="PEM private key of --tls-cert")
    p.add_argument(
        "--insecure", action="store_true", help="allow binding beyond loopback without --token-file (anyone may call)"
    )
    p.add_argument(
        "--allow-path",
        action="append",
        default=[],
        metavar="DIR",
        help="a folder whose scene sets and grippers clients may name (repeatable; default: shipped data only)",
    )
    for name, kind, text in LIMITS:
        flag = "--" + name.replace("_", "-")
        p.add_argument(flag, type=kind, default=DEFAULTS[name], help=f"{text} (default %(default)s)")
    p.set_defaults(run=run)


def _stop(signum, frame):
    raise KeyboardInterrupt


def run(args) -> int:
    from r2s2r import serve

    # Ctrl-C and SIGTERM (a service manager's stop) both stop the server, even when the shell
    # that started it in the background made the process ignore SIGINT.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _stop)

    server = serve.start(
        args.address,
        token_file=args.token_file,
        tls_cert=args.tls_cert,
        tls_key=args.tls_key,
        insecure=args.insecure,
        allow_paths=args.allow_path,
        **{name: getattr(args, name) for name, _, _ in LIMITS},
    )
    scheme = "grpcs" if args.tls_cert else "grpc"
    auth = "token required" if args.token_file else "no token"
    # Ctrl-C may come at once: the announcement is inside the try, and the server always stops.
    try:
        print(f"r2s2r serve: dm_env_rpc on {scheme}://{server.address} ({auth}); Ctrl-C stops", flush=True)
        server.wait()
    except KeyboardInterrupt:
        print("r2s2r serve: stopped", file=sys.stderr)
    finally:
        server.stop()
    return 0
