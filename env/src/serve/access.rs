//! Which files a server's clients may name: the shipped scenes and grippers by name, and paths
//! only inside the folders the server was started with.

use std::path::{Path, PathBuf};

use super::ServeError;
use crate::env::DEFAULT_SCENES;

/// The data a server serves. A client names the shipped set as `"default"` and a shipped
/// gripper by its folder name; any other path must lie inside one of `allowed` (after
/// resolving links), or the request is refused without saying whether the path exists.
#[derive(Clone, Debug, Default)]
pub struct DataAccess {
    /// The shipped scene set (`scenes="default"`).
    pub default_scenes: PathBuf,
    /// The folder of shipped gripper folders.
    pub grippers: PathBuf,
    /// Folders whose contents clients may name (`--allow-path`).
    pub allowed: Vec<PathBuf>,
}

impl DataAccess {
    /// The access with `allowed` resolved; a folder that does not exist is an error.
    pub fn new(default_scenes: PathBuf, grippers: PathBuf, allowed: &[PathBuf]) -> Result<DataAccess, ServeError> {
        let allowed = allowed
            .iter()
            .map(|p| {
                std::fs::canonicalize(p).map_err(|e| ServeError::Start(format!("--allow-path {}: {e}", p.display())))
            })
            .collect::<Result<_, _>>()?;
        Ok(DataAccess { default_scenes, grippers, allowed })
    }

    /// The scene set a client names.
    pub fn scenes(&self, value: &str) -> Result<PathBuf, ServeError> {
        if value == DEFAULT_SCENES { Ok(self.default_scenes.clone()) } else { self.path("scenes", value) }
    }

    /// The gripper folder or URDF a client names: a shipped gripper's name, else a path.
    pub fn gripper(&self, value: &str) -> Result<PathBuf, ServeError> {
        let plain = !value.is_empty() && !value.starts_with('.') && !value.contains(['/', '\\']);
        let shipped = self.grippers.join(value);
        if plain && shipped.is_dir() { Ok(shipped) } else { self.path("gripper", value) }
    }

    /// A path inside the allowed folders.
    pub fn path(&self, field: &'static str, value: &str) -> Result<PathBuf, ServeError> {
        let denied = || ServeError::Denied { field, value: value.into() };
        let real = std::fs::canonicalize(Path::new(value)).map_err(|_| denied())?;
        if self.allowed.iter().any(|root| real.starts_with(root)) { Ok(real) } else { Err(denied()) }
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn only_allowed_folders_and_shipped_names_are_served() {
        let dir = tempfile::tempdir().unwrap();
        let inside = dir.path().join("set");
        std::fs::create_dir_all(inside.join("g")).unwrap();
        let a = DataAccess::new("/shipped/scenes".into(), inside.clone(), std::slice::from_ref(&inside)).unwrap();
        assert_eq!(a.scenes("default").unwrap(), PathBuf::from("/shipped/scenes"));
        assert_eq!(a.gripper("g").unwrap(), inside.join("g"));
        assert!(a.scenes(inside.to_str().unwrap()).is_ok());
        let e = a.scenes("/etc").unwrap_err();
        assert!(matches!(e, ServeError::Denied { field: "scenes", .. }), "{e}");
        let climb = format!("{}/../..", inside.display());
        assert!(a.scenes(&climb).is_err(), "a path climbing out of the allowed folder");
        assert!(a.gripper("../g").is_err());
        assert!(DataAccess::default().path("scenes", "/tmp").is_err(), "no folder allowed by default");
    }
}
