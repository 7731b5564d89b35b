//! Sensing: posed pinhole cameras and rigs, exact depth and instance masks (pinhole rasterization,
//! the same answers as ray casting every pixel), depth noise
//! (SimKinect, GIGA's Gamma model), point clouds (fusion, per-object extraction, down-sampling,
//! normals, Open3D-exact outlier removal), TSDF fusion, and observations saved as `.npz`.
//!
//! Depth is camera-frame z in metres with 0 for "no measurement"; masks are `u16` with
//! [`BACKGROUND_ID`] = 0, [`TABLE_ID`] = 65535 and object index + 1 for objects.

pub use self::camera::{Camera, Intrinsics};
pub use self::camera_rig::{CameraRig, MAX_CAMERAS, VGN_WORKSPACE};
pub use self::error::SensingError;
pub use self::gamma_noise::GammaParams;
pub use self::image::{RgbImage, write_png};
pub use self::kinect::KinectParams;
pub use self::neighbors::NeighborGrid;
pub use self::noise::{NoiseModel, apply_noise, view_seed};
pub use self::normals::{NORMALS_K, estimate_normals};
pub use self::npz::{NpyArray, npz_bytes, parse_npz};
pub use self::observation::{
    MAX_OBSERVATION_BYTES, OBSERVATION_FORMAT_VERSION, ObjectCloudParams, Observation, ObserveParams, check_camera,
    observe_scene,
};
pub use self::outliers::{mean_neighbor_distances, remove_radius_outliers, remove_statistical_outliers};
pub use self::picture::{
    GraspMark, PICTURE_EDGE_RANGE, PICTURE_FINGER_DEPTH, PICTURE_SIZE, REPLICA_PICTURE_SIZE, grasp_picture,
    replica_picture, scene_picture,
};
pub use self::point_cloud::{PointCloud, back_project, fuse_views, split_by_instance};
pub use self::render::{
    BACKGROUND_ID, DepthView, MAX_DEPTH, MIN_DEPTH, Renderer, TABLE_ID, TABLE_THICKNESS, instance_colour,
};
pub use self::tsdf::{TSDF_FORMAT_VERSION, Tsdf, TsdfParams};

mod camera;
mod camera_rig;
mod error;
mod gamma_noise;
mod image;
mod kinect;
mod neighbors;
mod noise;
mod normals;
mod npz;
mod observation;
mod outliers;
mod picture;
mod point_cloud;
mod raster;
mod render;
mod tsdf;
