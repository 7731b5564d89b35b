"""Type stubs of the native module ``r2s2r._r2s2r`` (the Rust core's bindings). Checked against
the built extension with ``mypy.stubtest`` in the tests."""

import os
from collections.abc import Sequence
from typing import Any, ClassVar, final

import numpy as np
from numpy.typing import NDArray

_Path = str | os.PathLike[str]

__version__: str
__all__ = [
    "ALLOW_PATHS_VAR",
    "BACKGROUND_ID",
    "CAMERA_RIGS",
    "CLOUD_COLLISION_POINTS",
    "CameraRig",
    "GraspConfig",
    "GRIPPER_PICTURE_SIZE",
    "GraspEnvs",
    "Gripper",
    "GripperCheck",
    "GripperImport",
    "ImportSummary",
    "LABEL_THRESHOLD",
    "LABEL_TRIALS",
    "LabelConfig",
    "LabelPlan",
    "LabelReport",
    "MAX_CAMERAS",
    "MAX_DEPTH",
    "MAX_NAME_LEN",
    "MAX_OBJECTS",
    "MAX_SCENE_COUNT",
    "MIN_OBJECTS",
    "NOISE_MODELS",
    "NORMALS_K",
    "NoiseModel",
    "OUTLIER_NEIGHBORS",
    "OUTLIER_STD_RATIO",
    "ObserveParams",
    "ObserveReport",
    "PICTURE_FINGER_DEPTH",
    "PICTURE_SIZE",
    "R2S2RError",
    "REASON_NAMES",
    "RECONSTRUCT_METHODS",
    "REPLICA_PICTURE_SIZE",
    "ReconstructReport",
    "RetrievalSource",
    "Scene",
    "SceneSummary",
    "Server",
    "TABLE_ID",
    "__version__",
    "bench_can_grasp",
    "bench_objects",
    "bench_sensing",
    "check_gripper",
    "closing_extents",
    "describe_scene",
    "env_defaults",
    "estimate_normals",
    "fused_cloud",
    "generate_objects",
    "generate_scenes",
    "gripper_files",
    "gripper_picture",
    "grasp_to_action",
    "import_gripper",
    "import_object",
    "label_scene",
    "label_trials",
    "load_observation",
    "mesh_contains",
    "nearest_points",
    "nearest_rotations",
    "object_clouds",
    "observe",
    "quaternions_to_rotations",
    "radius_outliers",
    "rearrange_scenes",
    "reconstruct",
    "refuse_inputs",
    "rotations_to_quaternions",
    "show_grasps",
    "show_replica",
    "serve_defaults",
    "show_scene",
    "statistical_outliers",
    "training_samples",
    "tsdf_fuse",
    "voxel_down_sample",
    "write_atomic",
]

class R2S2RError(Exception):
    """An r2s2r operation failed; the message names the file, the field and the value."""

BACKGROUND_ID: int
TABLE_ID: int
MAX_DEPTH: float
LABEL_THRESHOLD: float
LABEL_TRIALS: int
REASON_NAMES: list[str]
RECONSTRUCT_METHODS: list[str]
NOISE_MODELS: list[str]
CAMERA_RIGS: list[str]
MIN_OBJECTS: int
MAX_OBJECTS: int
MAX_SCENE_COUNT: int
MAX_CAMERAS: int
MAX_NAME_LEN: int
ALLOW_PATHS_VAR: str
OUTLIER_NEIGHBORS: int
OUTLIER_STD_RATIO: float
NORMALS_K: int
PICTURE_SIZE: tuple[int, int]
REPLICA_PICTURE_SIZE: tuple[int, int]
PICTURE_FINGER_DEPTH: float
CLOUD_COLLISION_POINTS: int
GRIPPER_PICTURE_SIZE: int

class _Value:
    """Common methods of the core's value classes (not a runtime class)."""

    @classmethod
    def from_json(cls, text: str) -> Any: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __getattr__(self, name: str) -> Any: ...
    def __getitem__(self, name: str) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class CameraRig(_Value):
    kind: str
    count: int
    radius: float
    def __new__(cls, kind: str | None = None, **fields: Any) -> CameraRig: ...
    @staticmethod
    def from_settings(kind: str, count: int, radius: float, height: float) -> CameraRig: ...
    def replace(self, **fields: Any) -> CameraRig: ...

@final
class NoiseModel(_Value):
    kind: str
    def __new__(cls, kind: str | None = None, **fields: Any) -> NoiseModel: ...
    def replace(self, **fields: Any) -> NoiseModel: ...

@final
class ObserveParams(_Value):
    rig: dict[str, Any]
    intrinsics: dict[str, Any]
    cameras: list[dict[str, Any]]
    noise: dict[str, Any]
    level: float
    seed: int
    def __new__(
        cls,
        *,
        rig: CameraRig | dict[str, Any] = ...,
        intrinsics: dict[str, Any] = ...,
        cameras: list[dict[str, Any]] = ...,
        noise: NoiseModel | dict[str, Any] = ...,
        level: float = ...,
        seed: int = ...,
    ) -> ObserveParams: ...
    def replace(self, **fields: Any) -> ObserveParams: ...

@final
class ObserveReport(_Value):
    out: str
    scene: str
    views: int
    width: int
    height: int
    valid_pixels: list[int]
    def replace(self, **fields: Any) -> ObserveReport: ...

@final
class GraspConfig(_Value):
    allow_contact: bool
    lift_height: float
    planner: dict[str, Any]
    def __new__(cls, **fields: Any) -> GraspConfig: ...
    def replace(self, **fields: Any) -> GraspConfig: ...

@final
class LabelConfig(_Value):
    candidates: int
    sampling: dict[str, Any]
    labels: dict[str, Any]
    trial: dict[str, Any]
    observe: dict[str, Any]
    tsdf: dict[str, Any]
    object_tsdf_size: float
    object_tsdf_resolution: int
    cloud_points: int
    chunk: int
    def __new__(
        cls,
        *,
        candidates: int = ...,
        sampling: dict[str, Any] = ...,
        labels: dict[str, Any] = ...,
        trial: GraspConfig | dict[str, Any] = ...,
        observe: ObserveParams | dict[str, Any] = ...,
        tsdf: dict[str, Any] = ...,
        object_tsdf_size: float = ...,
        object_tsdf_resolution: int = ...,
        cloud_points: int = ...,
        chunk: int = ...,
    ) -> LabelConfig: ...
    def replace(self, **fields: Any) -> LabelConfig: ...

@final
class LabelReport(_Value):
    out: str
    scene: str
    method: str
    gripper: str
    candidates: int
    requested: int
    trials: int
    threshold: float
    positives: int
    reasons: dict[str, int]
    seconds: float
    ms_per_labelled_grasp: float
    threads: int
    def replace(self, **fields: Any) -> LabelReport: ...

@final
class RetrievalSource(_Value):
    train_scenes: str | None
    per_category: int
    def __new__(cls, *, train_scenes: _Path | None = ..., per_category: int = ...) -> RetrievalSource: ...
    def replace(self, **fields: Any) -> RetrievalSource: ...

@final
class ReconstructReport(_Value):
    replica: str
    scene: str
    method: str
    notes: list[str]
    evaluated: int
    seconds: float
    stage_seconds: dict[str, float]
    objects: list[dict[str, Any]]
    def replace(self, **fields: Any) -> ReconstructReport: ...

@final
class Gripper:
    """A gripper: URDF, manifest and package root, loaded and checked once."""

    def __new__(cls, urdf: _Path, manifest: _Path, package_root: _Path | None = None) -> Gripper: ...
    @property
    def name(self) -> str: ...
    @property
    def max_width(self) -> float: ...
    @property
    def urdf(self) -> str: ...
    @property
    def manifest(self) -> str: ...
    @property
    def package_root(self) -> str | None: ...
    @property
    def grip_force(self) -> float: ...
    @property
    def finger_depth(self) -> float: ...
    @property
    def notes(self) -> list[str]: ...
    def __reduce__(self) -> tuple[Any, tuple[str, str, str | None]]: ...
    def simulate_grasp(
        self,
        scene_path: _Path,
        pose: Sequence[float],
        width: float,
        target: int,
        seed: int,
        config: GraspConfig | None = None,
    ) -> dict[str, Any]: ...
    def cloud_collisions(
        self,
        poses: Sequence[Sequence[float]],
        widths: Sequence[float],
        points: NDArray[np.float64],
        min_points: int,
        config: GraspConfig | None = None,
    ) -> list[bool]: ...

@final
class LabelPlan:
    """A labelling run whose chunks are computed elsewhere (Ray workers)."""

    def __new__(cls, scene_path: _Path, gripper: Gripper, config: LabelConfig, seed: int, out: _Path) -> LabelPlan: ...
    def missing(self) -> list[tuple[int, int, int]]: ...
    def progress(self) -> tuple[int, int]: ...
    def candidates(self, start: int, end: int) -> bytes: ...
    def accept(self, index: int, codes: bytes | Sequence[int]) -> None: ...
    def finish(self) -> LabelReport: ...

@final
class ImportSummary(_Value):
    file: str
    id: str
    category: str
    triangles_in: int
    triangles: int
    extent_m: list[float]
    volume_m3: float
    mass_kg: float
    hulls: int
    cached_decomposition: bool
    repair: str
    def replace(self, **fields: Any) -> ImportSummary: ...

@final
class GripperImport(_Value):
    out: str
    urdf: str
    manifest: str
    name: str
    hand_root: str
    drive_joint: str
    max_width: float
    force: float
    finger_depth: float
    tcp_xyz: list[float]
    meshes: int
    derivation: dict[str, str]
    notes: list[str]
    def replace(self, **fields: Any) -> GripperImport: ...

@final
class GripperCheck(_Value):
    gripper: dict[str, Any]
    reference: dict[str, Any]
    scene: str
    def replace(self, **fields: Any) -> GripperCheck: ...

@final
class SceneSummary(_Value):
    id: str
    source: dict[str, Any]
    seed: int
    table: dict[str, Any]
    objects: list[dict[str, Any]]
    def replace(self, **fields: Any) -> SceneSummary: ...

@final
class Scene:
    """A scene loaded from its file (and its meshes), validated. Pickles as its path."""

    @staticmethod
    def load(path: _Path) -> Scene: ...
    @property
    def id(self) -> str: ...
    @property
    def path(self) -> str: ...
    def summary(self) -> SceneSummary: ...
    def save(self, dir: _Path) -> str: ...
    def __len__(self) -> int: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...

# objects
def generate_objects(seed: int, out: _Path) -> dict[str, dict[str, float]]: ...
def bench_objects(repeats: int = 5, seed: int = 0) -> dict[str, Any]: ...
def import_object(
    path: _Path,
    category: str,
    out: _Path,
    scale: float | None = None,
    up: str | None = None,
    id: str | None = None,
    density: float | None = None,
    friction: float | None = None,
    cache_dir: _Path | None = None,
) -> ImportSummary: ...

# grippers

def import_gripper(
    urdf: _Path,
    out: _Path,
    root: str | None = None,
    packages: dict[str, _Path] | None = None,
    overwrite: bool = False,
    name: str | None = None,
    tcp_xyz: Sequence[float] | None = None,
    approach_axis: Sequence[float] | None = None,
    closing_axis: Sequence[float] | None = None,
    open_value: float | None = None,
    closed_value: float | None = None,
    max_width: float | None = None,
    force: float | None = None,
    finger_links: Sequence[str] | None = None,
) -> GripperImport: ...
def gripper_picture(gripper: Gripper, out: _Path, size: int = ...) -> None: ...
def check_gripper(gripper: Gripper, references: Sequence[Gripper], scene: _Path, seed: int = 0) -> GripperCheck: ...
def gripper_files(path: _Path) -> tuple[str, str]: ...

# scenes
def generate_scenes(
    split: str,
    count: int,
    seed: int,
    out: _Path,
    object_seed: int = 0,
    min_objects: int | None = None,
    max_objects: int | None = None,
    overwrite: bool = False,
) -> list[SceneSummary]: ...
def rearrange_scenes(src: _Path, seed: int, out: _Path, overwrite: bool = False) -> list[SceneSummary]: ...
def describe_scene(path: _Path) -> SceneSummary: ...

# sensing
def observe(scene: _Path, out: _Path, params: ObserveParams) -> ObserveReport: ...
def load_observation(path: _Path) -> dict[str, NDArray[Any]]: ...
def show_scene(scene: _Path, out: _Path, width: int, height: int) -> None: ...
def show_grasps(
    scene: _Path,
    out: _Path,
    poses: NDArray[np.float64],
    widths: Sequence[float],
    scores: Sequence[float],
    finger_depth: float,
    width: int,
    height: int,
) -> None: ...
def tsdf_fuse(
    depth: NDArray[np.float32],
    intrinsics: NDArray[np.float64],
    extrinsics: NDArray[np.float64],
    origin: tuple[float, float, float],
    size: float,
    resolution: int,
    truncation_voxels: float,
    depth_trunc: float,
) -> dict[str, Any]: ...
def fused_cloud(
    depth: NDArray[np.float32],
    intrinsics: NDArray[np.float64],
    extrinsics: NDArray[np.float64],
    masks: NDArray[np.uint16] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.uint16]]: ...
def object_clouds(
    depth: NDArray[np.float32],
    masks: NDArray[np.uint16],
    intrinsics: NDArray[np.float64],
    extrinsics: NDArray[np.float64],
    objects: int,
    voxel: float,
    nb_neighbors: int,
    std_ratio: float,
) -> list[NDArray[np.float64]]: ...
def voxel_down_sample(
    points: NDArray[np.float64], voxel: float, normals: NDArray[np.float64] | None = None
) -> dict[str, NDArray[np.float64]]: ...
def estimate_normals(
    points: NDArray[np.float64], k: int, viewpoint: tuple[float, float, float] | None = None
) -> NDArray[np.float64]: ...
def statistical_outliers(points: NDArray[np.float64], nb_neighbors: int, std_ratio: float) -> NDArray[np.int64]: ...
def radius_outliers(points: NDArray[np.float64], nb_points: int, radius: float) -> NDArray[np.int64]: ...
def bench_sensing(
    input: _Path,
    reps: int = 20,
    warmup: int = 3,
    threads: int = 1,
    tasks: Sequence[str] = ...,
    save_depth: _Path | None = None,
    save_seg: _Path | None = None,
) -> list[str]: ...

# reconstruct
def reconstruct(
    scene: _Path,
    observation: _Path | None,
    method: str,
    out_dir: _Path,
    model: Any = None,
    retrieval: RetrievalSource | None = None,
    upsampling_steps: int | None = None,
    threshold: float | None = None,
    cache_dir: _Path | None = None,
    metrics_points: int = 0,
    observe: ObserveParams | None = None,
    allow_fallback: bool = False,
) -> ReconstructReport: ...
def training_samples(
    scenes: _Path, observe: ObserveParams, cloud_points: int | None = None, query_points: int | None = None
) -> dict[str, Any]: ...
def mesh_contains(mesh: _Path, points: NDArray[np.float64]) -> NDArray[np.bool_]: ...
def show_replica(scene: _Path, replica: _Path, out: _Path, width: int, height: int) -> None: ...

# sim and labels
def bench_can_grasp(variant: str = "both", trials: int = 20, warmup: int = 3, label: str = "default") -> list[str]: ...
def label_scene(
    scene_path: _Path, gripper: Gripper, config: LabelConfig, seed: int, out: _Path, show_progress: bool = True
) -> LabelReport: ...
def label_trials(
    scene_path: _Path, gripper: Gripper, config: LabelConfig, seed: int, candidates: bytes, first: int
) -> bytes: ...

# geometry
def nearest_points(
    points: NDArray[np.float64], queries: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.float64]]: ...
def rotations_to_quaternions(rotations: NDArray[np.float64]) -> NDArray[np.float64]: ...
def quaternions_to_rotations(quaternions: NDArray[np.float64]) -> NDArray[np.float64]: ...
def nearest_rotations(matrices: NDArray[np.float64]) -> NDArray[np.float64]: ...
def closing_extents(
    poses: NDArray[np.float64],
    half_widths: Sequence[float],
    points: NDArray[np.float64],
    half_thickness: float,
    depth: float,
    front: float,
) -> NDArray[np.float64]: ...
def refuse_inputs(out: _Path, inputs: Sequence[_Path]) -> None: ...
def write_atomic(path: _Path, data: bytes) -> None: ...

# env
def env_defaults() -> dict[str, Any]: ...
def grasp_to_action(
    pose: Sequence[float],
    width: float,
    workspace_min: Sequence[float],
    workspace_max: Sequence[float],
    max_width: float,
) -> list[float]: ...

# serve
def serve_defaults() -> dict[str, Any]: ...

@final
class Server:
    """A running env server (dm_env_rpc over gRPC); ``r2s2r.serve.start`` builds one."""

    def __new__(
        cls,
        address: str,
        *,
        default_scenes: _Path,
        grippers: _Path,
        allow_paths: Sequence[_Path],
        token_file: _Path | None,
        tls_cert: _Path | None,
        tls_key: _Path | None,
        insecure: bool,
        max_worlds_per_connection: int,
        max_worlds: int,
        max_message_bytes: int,
        idle_timeout: float,
    ) -> Server: ...
    @property
    def address(self) -> str: ...
    @property
    def worlds(self) -> int: ...
    def wait(self) -> None: ...
    def stop(self) -> None: ...
    def __enter__(self) -> Server: ...
    def __exit__(self, _a: object, _b: object, _c: object) -> None: ...

@final
class GraspEnvs:
    """A batch of grasp envs over one scene set (the Gymnasium envs' core); ``r2s2r.envs`` wraps it."""

    def __new__(
        cls,
        scenes: _Path,
        split: str,
        gripper: Gripper,
        *,
        num_envs: int,
        replica: _Path | None,
        variant: str,
        target: str,
        obs_mode: str,
        rig: str,
        cameras: int,
        camera_radius: float,
        camera_height: float,
        image_width: int,
        image_height: int,
        noise: str,
        noise_level: float,
        planner_noise: float,
        points: int,
        tsdf_resolution: int,
        clutter: bool,
        max_attempts: int,
        max_failures: int,
        workspace: Sequence[float] | None,
        grasp_config: GraspConfig,
    ) -> GraspEnvs: ...
    def spec(self) -> dict[str, Any]: ...
    def reset(
        self,
        indices: Sequence[int],
        seeds: Sequence[int],
        *,
        scene_index: int | None = None,
        scene_id: str | None = None,
        variant: str | None = None,
        target: str | None = None,
    ) -> tuple[dict[str, NDArray[Any]], list[dict[str, Any]]]: ...
    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[
        dict[str, NDArray[Any]], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], list[dict[str, Any]]
    ]: ...
    def render_rgb(self, index: int, width: int, height: int) -> NDArray[np.uint8]: ...
    def render_depth(self, index: int) -> NDArray[np.float32]: ...
    def grasp_to_action(self, pose: Sequence[float], width: float) -> list[float]: ...
    def episodes(self) -> list[Any]: ...
    def replay(self, episodes: list[Any]) -> None: ...
