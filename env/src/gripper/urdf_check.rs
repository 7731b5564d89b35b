//! The numbers of a parsed URDF held to physical meaning before any model is built from them:
//! finite, bounded origins and positive-definite inertia.

use std::path::Path;

use urdf_rs::{Pose, Robot};

use super::GripperError;

/// Farthest an origin may place a frame from its parent, m. A hand spans under 0.3 m and the
/// longest arm-plus-hand URDF we read spans under 2 m; a joint at `xyz="0 0 inf"` reached the
/// width table as NaN and panicked (`min > max, or either was NaN`).
pub const MAX_ORIGIN_OFFSET: f64 = 10.0;

/// Heaviest link accepted, kg: an arm's heaviest link is about 5 kg, a hand's under 1 kg.
pub const MAX_LINK_MASS: f64 = 100.0;

/// Checks every origin, axis, mass and inertia of `robot` (read from `path`).
pub(super) fn check_robot(path: &Path, robot: &Robot) -> Result<(), GripperError> {
    let bad = |element: String, value: String, reason: &str| GripperError::BadElement {
        path: path.into(),
        element,
        value,
        reason: reason.into(),
    };
    let origin = |element: String, p: &Pose| {
        let (xyz, rpy) = (*p.xyz, *p.rpy);
        if !(xyz.iter().chain(&rpy).all(|v| v.is_finite()) && xyz.iter().all(|v| v.abs() <= MAX_ORIGIN_OFFSET)) {
            return Err(bad(
                element,
                format!("xyz {xyz:?} rpy {rpy:?}"),
                &format!("must be finite, each xyz within {MAX_ORIGIN_OFFSET} m"),
            ));
        }
        Ok(())
    };
    for l in &robot.links {
        let at = |what: &str| format!("link {} <{what}>", l.name);
        for c in &l.collision {
            origin(at("collision><origin"), &c.origin)?;
        }
        for v in &l.visual {
            origin(at("visual><origin"), &v.origin)?;
        }
        let inertial = &l.inertial;
        origin(at("inertial><origin"), &inertial.origin)?;
        let m = inertial.mass.value;
        if !(0.0..=MAX_LINK_MASS).contains(&m) {
            return Err(bad(at("inertial><mass value"), m.to_string(), &format!("must be in 0-{MAX_LINK_MASS} kg")));
        }
        let i = &inertial.inertia;
        let tensor = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
        // Without a mass the inertial is unused (the geometry's is computed), but not NaN.
        let pd = positive_definite(i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz);
        if !tensor.iter().all(|v| v.is_finite()) || (m > 0.0 && !pd) {
            return Err(bad(
                at("inertial><inertia"),
                format!("ixx {} ixy {} ixz {} iyy {} iyz {} izz {}", i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz),
                "must be finite and positive definite",
            ));
        }
    }
    for j in &robot.joints {
        origin(format!("joint {} <origin>", j.name), &j.origin)?;
        let axis = *j.axis.xyz;
        if !axis.iter().all(|v| v.is_finite()) {
            return Err(bad(format!("joint {} <axis xyz>", j.name), format!("{axis:?}"), "must be finite"));
        }
        if let Some(m) = &j.mimic {
            let (k, o) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            if !(k.is_finite() && o.is_finite()) {
                return Err(bad(
                    format!("joint {} <mimic multiplier offset>", j.name),
                    format!("[{k}, {o}]"),
                    "must be finite",
                ));
            }
        }
    }
    Ok(())
}

/// Whether the symmetric matrix of these entries is positive definite (Sylvester's criterion:
/// its leading principal minors are positive).
fn positive_definite(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> bool {
    let m2 = ixx * iyy - ixy * ixy;
    let m3 = ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz) + ixz * (ixy * iyz - iyy * ixz);
    ixx > 0.0 && m2 > 0.0 && m3 > 0.0
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::gripper::UrdfSource;

    fn urdf(joint_origin: &str, inertia: &str) -> String {
        format!(
            r#"<robot name="r">
  <link name="palm"><inertial><mass value="0.5"/><inertia {inertia}/></inertial></link>
  <link name="finger"/>
  <joint name="j" type="prismatic"><parent link="palm"/><child link="finger"/>
    <origin {joint_origin}/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
</robot>"#
        )
    }

    const GOOD_INERTIA: &str = r#"ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3""#;

    fn parse(text: &str) -> Result<(), String> {
        UrdfSource::parse(Path::new("g.urdf"), text).map(|_| ()).map_err(|e| e.to_string())
    }

    #[test]
    fn regress_non_finite_joint_origin_is_refused() {
        // `xyz="0 0 inf"` panicked in the width table (`min > max, or either was NaN`).
        parse(&urdf(r#"xyz="0 0 0.05""#, GOOD_INERTIA)).unwrap();
        for o in [r#"xyz="0 0 inf""#, r#"xyz="nan 0 0""#, r#"rpy="0 inf 0""#, r#"xyz="0 0 1e300""#] {
            let e = parse(&urdf(o, GOOD_INERTIA)).unwrap_err();
            assert!(e.contains("g.urdf") && e.contains("joint j <origin>") && e.contains("must be finite"), "{o}: {e}");
        }
    }

    #[test]
    fn regress_bad_inertia_is_refused() {
        for i in [
            r#"ixx="nan" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3""#,
            r#"ixx="-1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3""#,
            r#"ixx="1e-3" ixy="1" ixz="0" iyy="1e-3" iyz="0" izz="1e-3""#,
            r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#,
        ] {
            let e = parse(&urdf(r#"xyz="0 0 0.05""#, i)).unwrap_err();
            assert!(e.contains("link palm <inertial><inertia>") && e.contains("positive definite"), "{i}: {e}");
        }
    }
}

#[cfg(test)]
mod opening_test {
    use std::path::PathBuf;

    use crate::gripper::GripperModel;

    #[test]
    fn regress_opening_outside_the_joint_limits_is_refused() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/grippers/panda");
        let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let manifest = tmp.path().join("manifest.json");
        for (from, to) in
            [("\"open_value\": 0.04", "\"open_value\": 0.06"), ("\"closed_value\": 0.0", "\"closed_value\": -0.01")]
        {
            std::fs::write(&manifest, text.replace(from, to)).unwrap();
            let e = GripperModel::load(&dir.join("panda_hand.urdf"), &manifest, None).unwrap_err().to_string();
            assert!(e.contains("manifest.json") && e.contains("outside its limits [0, 0.04]"), "{e}");
        }
        std::fs::write(&manifest, text).unwrap();
        GripperModel::load(&dir.join("panda_hand.urdf"), &manifest, None).unwrap();
    }
}
