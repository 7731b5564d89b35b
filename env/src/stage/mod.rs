//! Stage runners: each stage of the loop as one function that loads its inputs from files,
//! computes, writes its outputs atomically and returns a `Serialize` report. The Python
//! bindings and any other front end call these and only convert.

pub use self::error::StageError;
pub use self::gripper::{
    CHECK_CANDIDATES, GripperCheck, GripperFigures, GripperImport, check_gripper, gripper_figures, import_gripper,
    nearest_reference,
};
pub use self::label::{LabelReport, WorkerWorlds, label_file};
pub use self::objects::{CategoryCount, ImportSummary, import_object_file, import_params, write_object_set};
pub use self::observe::{ObserveReport, observe_file};
pub use self::reconstruct::{
    ObjectScore, ReconstructMethod, ReconstructReport, ReplicaJob, RetrievalSource, build_replica, retrieval_database,
    training_samples,
};
pub use self::scenes::{
    MAX_SCENE_COUNT, ObjectSummary, SceneSummary, describe_scene_file, generate_scene_dir, rearrange_scene_dir,
};

mod error;
mod gripper;
mod label;
mod objects;
mod observe;
mod reconstruct;
mod scenes;
