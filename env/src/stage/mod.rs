//! Stage runners: each stage of the loop as one function that loads its inputs from files,
//! computes, writes its outputs atomically and returns a `Serialize` report. The Python
//! bindings and any other front end call these and only convert.

pub use self::error::StageError;
pub use self::label::{LabelReport, WorkerWorlds, label_file};
pub use self::observe::{ObserveReport, observe_file};
pub use self::reconstruct::{
    ObjectScore, ReconstructMethod, ReconstructReport, ReplicaJob, RetrievalSource, StageTimes, build_replica,
    retrieval_database, training_samples,
};

mod error;
mod label;
mod observe;
mod reconstruct;
