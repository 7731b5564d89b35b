//! URDF text to a [`urdf_rs::Robot`]: elements of other namespaces (`drake:`, `gazebo:`, ...)
//! are skipped with a note, and nesting is bounded before any recursive parser sees the text.

use std::path::Path;

use quick_xml::events::Event;

use super::GripperError;

/// Deepest element nesting accepted. A real URDF nests about 6 deep (robot, link, collision,
/// geometry, mesh: the shipped ones 5); the recursive XML parser under urdf-rs overflows the
/// stack near 100,000.
pub const MAX_URDF_DEPTH: usize = 64;

/// Deepest element nesting accepted in a COLLADA (`.dae`) mesh. The shipped finger pad nests 8
/// deep; CAD and Blender exports add one level per node of their scene tree, rarely past 30.
/// mesh-loader's parser recurses per level and crashed (a segfault) on 200,000.
pub const MAX_DAE_DEPTH: usize = 128;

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
    /// Reads the URDF at `path`: a regular UTF-8 file of at most [`MAX_URDF_BYTES`].
    pub fn read(path: &Path) -> Result<UrdfSource, GripperError> {
        let text = crate::io::read_regular_text(path, MAX_URDF_BYTES)
            .map_err(|source| GripperError::Io { path: path.into(), source })?;
        Self::parse(path, &text)
    }

    /// Parses URDF `text`; `path` names it in errors. Nesting deeper than [`MAX_URDF_DEPTH`]
    /// is refused before urdf-rs sees the text.
    pub fn parse(path: &Path, text: &str) -> Result<UrdfSource, GripperError> {
        check_xml_depth(text.as_bytes(), MAX_URDF_DEPTH)
            .map_err(|message| GripperError::Parse { path: path.into(), message })?;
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

/// Refuses XML `text` whose elements nest deeper than `limit`, or that is not well-formed, with
/// the element, its byte offset and its depth. One cheap streaming pass: the recursive parsers
/// that read URDF and COLLADA afterwards overflow the stack on deep nesting.
pub(super) fn check_xml_depth(text: &[u8], limit: usize) -> Result<(), String> {
    let mut reader = quick_xml::Reader::from_reader(text);
    let mut buf = Vec::new();
    let mut depth = 0usize;
    loop {
        let start = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| format!("XML error at byte {}: {e}", reader.error_position()))?;
        match event {
            Event::Start(e) => {
                depth += 1;
                if depth > limit {
                    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                    return Err(format!(
                        "element <{}> at byte {start}: depth {depth}: elements nest deeper than {limit}",
                        crate::io::quote_short(&name).trim_matches('"')
                    ));
                }
            }
            Event::End(_) => depth = depth.saturating_sub(1),
            Event::Eof => return Ok(()),
            _ => {}
        }
        buf.clear();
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

    #[test]
    fn regress_xml_depth_is_checked_once_for_urdf_and_dae() {
        let nest = |n: usize| format!("<robot name=\"r\">{}{}</robot>", "<a>".repeat(n), "</a>".repeat(n));
        assert!(check_xml_depth(nest(MAX_URDF_DEPTH - 1).as_bytes(), MAX_URDF_DEPTH).is_ok());
        let e = check_xml_depth(nest(MAX_URDF_DEPTH).as_bytes(), MAX_URDF_DEPTH).unwrap_err();
        assert!(e.contains("<a> at byte") && e.contains("depth 65"), "{e}");
        let e = check_xml_depth(b"<robot><link></robot>", MAX_URDF_DEPTH).unwrap_err();
        assert!(e.contains("XML error at byte"), "{e}");
        let e = UrdfSource::read(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("character device"), "{e}");
    }
}
