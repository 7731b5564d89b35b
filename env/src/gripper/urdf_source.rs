//! URDF text to a [`urdf_rs::Robot`]: elements of other namespaces (`drake:`, `gazebo:`, ...)
//! are skipped with a note, and nesting is bounded before any recursive parser sees the text.

use std::path::Path;

use quick_xml::events::Event;

use super::GripperError;

/// Deepest element nesting accepted. A real URDF nests about 6 deep (robot, link, collision,
/// geometry, mesh); the recursive XML parser under urdf-rs overflows the stack near 100,000.
pub const MAX_URDF_DEPTH: usize = 64;

/// Largest URDF file read, bytes. The largest arm-plus-hand URDFs we know are about 200 kB.
pub const MAX_URDF_BYTES: u64 = 32 << 20;

/// A parsed URDF and what was left out of it on the way.
#[derive(Clone, Debug)]
pub struct UrdfSource {
    /// The robot as urdf-rs reads it.
    pub robot: urdf_rs::Robot,
    /// One line per kind of element skipped, e.g. `skipped 4 drake: elements (drake:joint, ...)`.
    pub notes: Vec<String>,
}

impl UrdfSource {
    /// Reads the URDF at `path`.
    pub fn read(path: &Path) -> Result<UrdfSource, GripperError> {
        let io = |source| GripperError::Io { path: path.into(), source };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_URDF_BYTES {
            return Err(GripperError::BadElement {
                path: path.into(),
                element: "file".into(),
                value: format!("{size} bytes"),
                reason: format!("a URDF larger than {MAX_URDF_BYTES} bytes is not read"),
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Self::parse(path, &text)
    }

    /// Parses URDF `text`; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<UrdfSource, GripperError> {
        let (kept, skipped) = strip_foreign(path, text)?;
        let robot = urdf_rs::read_from_string(&kept)
            .map_err(|e| GripperError::Parse { path: path.into(), message: e.to_string() })?;
        super::urdf_check::check_robot(path, &robot)?;
        let mut notes = Vec::new();
        for (prefix, names) in skipped {
            let mut shown: Vec<&str> = names.iter().map(String::as_str).collect();
            shown.dedup();
            let more = if shown.len() > 3 { ", ..." } else { "" };
            shown.truncate(3);
            notes.push(format!(
                "skipped {} {prefix}: element(s) ({}{more}): their namespace is not URDF's",
                names.len(),
                shown.join(", ")
            ));
        }
        Ok(UrdfSource { robot, notes })
    }
}

/// Skipped elements' qualified names by namespace prefix, in order of first appearance.
type Skipped = Vec<(String, Vec<String>)>;

const LIMIT: &str = "<limit";
/// Given to a `<limit>` without `velocity`, which urdf-rs requires and a grasp never reads
/// (pybullet-grasper's Robotiq omits it on the joints above the hand).
const VELOCITY: &str = " velocity=\"0\"";

fn lacks_velocity(e: &quick_xml::events::BytesStart) -> bool {
    e.name().as_ref() == b"limit" && matches!(e.try_get_attribute("velocity"), Ok(None))
}

/// `text` without the elements whose names carry a namespace prefix (and with a `velocity` on
/// every `<limit>`), and the skipped elements' qualified names grouped by prefix.
fn strip_foreign(path: &Path, text: &str) -> Result<(String, Skipped), GripperError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut kept = String::with_capacity(text.len());
    let mut skipped: Skipped = Vec::new();
    let (mut depth, mut copied_to) = (0usize, 0usize);
    // While inside a foreign element: the depth at which it started and where its text began.
    let mut foreign: Option<(usize, usize)> = None;
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| GripperError::Parse {
            path: path.into(),
            message: format!("XML error at byte {}: {e}", reader.error_position()),
        })?;
        let end = reader.buffer_position() as usize;
        let mut note = |name: &[u8]| {
            let name = String::from_utf8_lossy(name).into_owned();
            let prefix = name.split(':').next().unwrap_or_default().to_string();
            match skipped.iter_mut().find(|(p, _)| *p == prefix) {
                Some((_, names)) => names.push(name),
                None => skipped.push((prefix, vec![name])),
            }
        };
        match event {
            Event::Start(e) => {
                depth += 1;
                if depth > MAX_URDF_DEPTH {
                    return Err(GripperError::BadElement {
                        path: path.into(),
                        element: format!("<{}> at byte {start}", String::from_utf8_lossy(e.name().as_ref())),
                        value: format!("depth {depth}"),
                        reason: format!("elements nest deeper than {MAX_URDF_DEPTH}: not a URDF"),
                    });
                }
                if foreign.is_none() && e.name().prefix().is_some() {
                    note(e.name().as_ref());
                    foreign = Some((depth, start));
                } else if foreign.is_none() && lacks_velocity(&e) {
                    kept.push_str(&text[copied_to..start + LIMIT.len()]);
                    kept.push_str(VELOCITY);
                    copied_to = start + LIMIT.len();
                }
            }
            Event::Empty(e) if foreign.is_none() && lacks_velocity(&e) => {
                kept.push_str(&text[copied_to..start + LIMIT.len()]);
                kept.push_str(VELOCITY);
                copied_to = start + LIMIT.len();
            }
            Event::Empty(e) if foreign.is_none() && e.name().prefix().is_some() => {
                note(e.name().as_ref());
                kept.push_str(&text[copied_to..start]);
                copied_to = end;
            }
            Event::End(_) => {
                if let Some((d, from)) = foreign
                    && d == depth
                {
                    kept.push_str(&text[copied_to..from]);
                    copied_to = end;
                    foreign = None;
                }
                depth = depth.saturating_sub(1);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    kept.push_str(&text[copied_to..]);
    Ok((kept, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<?xml version="1.0"?>
<robot name="r" xmlns:drake="http://drake.mit.edu">
  <link name="a"><collision><geometry><box size="1 1 1"/></geometry>
    <drake:proximity_properties><drake:mu_dynamic value="0.5"/></drake:proximity_properties>
  </collision></link>
  <link name="b"/>
  <drake:joint name="j" type="planar"><parent link="a"/><child link="b"/></drake:joint>
  <joint name="k" type="fixed"><parent link="a"/><child link="b"/></joint>
  <drake:collision_filter_group name="g"/>
</robot>"#;

    #[test]
    fn foreign_elements_are_skipped_with_a_note() {
        let s = UrdfSource::parse(Path::new("t.urdf"), URDF).unwrap();
        assert_eq!(s.robot.joints.len(), 1);
        assert_eq!(s.robot.joints[0].name, "k");
        assert_eq!(s.robot.links.len(), 2);
        assert_eq!(s.notes.len(), 1, "{:?}", s.notes);
        assert!(s.notes[0].contains("skipped 3 drake:"), "{}", s.notes[0]);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let deep = format!("<robot name=\"r\">{}{}</robot>", "<a>".repeat(200_000), "</a>".repeat(200_000));
        let e = UrdfSource::parse(Path::new("deep.urdf"), &deep).unwrap_err().to_string();
        assert!(e.contains("deep.urdf") && e.contains("nest deeper"), "{e}");
    }
}
