//! The hand in a URDF: the subtree below the lowest link that holds every joint of one group of
//! joints moving together (a drive and its `<mimic>`s), so an arm-plus-hand file yields its hand.

use std::collections::HashMap;
use std::path::Path;

use urdf_rs::{JointType, Robot};

use super::GripperError;
use crate::union_find::find_root;

/// Where the hand of a URDF is.
#[derive(Clone, Debug, PartialEq)]
pub struct Hand {
    /// The hand's root link (the palm): the lowest link above all of its finger joints.
    pub root: String,
    /// The joint the other finger joints mimic.
    pub drive: String,
    /// The finger joints (the drive first).
    pub joints: Vec<String>,
    /// The root links of the other hands found (a two-armed robot has two), for the notes.
    pub others: Vec<String>,
    /// A finger joint the URDF leaves uncoupled, with the multiplier by which it is made to
    /// mimic the drive: two sibling fingers that move alike but have no `<mimic>` between them.
    pub coupled: Option<(String, f64)>,
}

/// Whether a joint of type `t` moves (prismatic, revolute or continuous).
pub(super) fn moves(t: &JointType) -> bool {
    matches!(t, JointType::Prismatic | JointType::Revolute | JointType::Continuous)
}

/// Finds the hand of `robot`; with `root`, the hand at or below that link.
pub fn find_hand(path: &Path, robot: &Robot, root: Option<&str>) -> Result<Hand, GripperError> {
    let bad = |element: String, value: String, reason: String| GripperError::BadElement {
        path: path.into(),
        element,
        value,
        reason,
    };
    let parent_of: HashMap<&str, &str> =
        robot.joints.iter().map(|j| (j.child.link.as_str(), j.parent.link.as_str())).collect();
    let chain = |link: &str| ancestry(&parent_of, link, robot.links.len());
    if let Some(r) = root
        && !robot.links.iter().any(|l| l.name == r)
    {
        return Err(bad("--root".into(), r.into(), "no link of that name in the URDF".into()));
    }

    let mut hands = hands(robot);
    if let Some(r) = root {
        hands.retain(|h| chain(&h.root).iter().any(|l| l == r));
    }
    if hands.is_empty() {
        let fixed_fingers: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.joint_type == JointType::Fixed && j.name.to_lowercase().contains("finger"))
            .map(|j| j.name.as_str())
            .collect();
        let below = root.map(|r| format!(" below link {r}")).unwrap_or_default();
        if !fixed_fingers.is_empty() {
            return Err(GripperError::Unsupported {
                path: path.into(),
                element: format!("joint {}", fixed_fingers.join(", joint ")),
                reason: format!(
                    "declared fixed, so the fingers{below} cannot move; make the finger joints prismatic or \
                     revolute with <limit> (and couple them with <mimic>)"
                ),
            });
        }
        let names: Vec<&str> = robot.joints.iter().filter(|j| moves(&j.joint_type)).map(|j| j.name.as_str()).collect();
        return Err(bad(
            "robot".into(),
            format!("moving joints {names:?}"),
            format!(
                "no two fingers{below} that move together: a gripper needs a drive joint and at least one joint \
                 on another finger that <mimic>s it"
            ),
        ));
    }
    let others: Vec<String> = hands[1..].iter().map(|h| h.root.clone()).collect();
    let mut hand = hands.swap_remove(0);
    hand.others = others;
    Ok(hand)
}

/// Every hand of `robot`, in the order of their drive joints in the file.
pub fn hands(robot: &Robot) -> Vec<Hand> {
    let parent_of: HashMap<&str, &str> =
        robot.joints.iter().map(|j| (j.child.link.as_str(), j.parent.link.as_str())).collect();
    let chain = |link: &str| ancestry(&parent_of, link, robot.links.len());
    let moving: Vec<&urdf_rs::Joint> = robot.joints.iter().filter(|j| moves(&j.joint_type)).collect();
    let index: HashMap<&str, usize> = moving.iter().enumerate().map(|(k, j)| (j.name.as_str(), k)).collect();
    let mut parent: Vec<u32> = (0..moving.len() as u32).collect();
    for (k, j) in moving.iter().enumerate() {
        if let Some(m) = &j.mimic
            && let Some(&t) = index.get(m.joint.as_str())
        {
            let (a, b) = (find_root(&mut parent, k as u32), find_root(&mut parent, t as u32));
            parent[a as usize] = b;
        }
    }
    let group: Vec<u32> = (0..moving.len() as u32).map(|k| find_root(&mut parent, k)).collect();
    let mut hands: Vec<Hand> = Vec::new();
    for (k, j) in moving.iter().enumerate() {
        // One hand per group, named by its first joint without a <mimic>: the drive.
        if j.mimic.is_some() || hands.iter().any(|h| group[index[h.drive.as_str()]] == group[k]) {
            continue;
        }
        let members: Vec<&urdf_rs::Joint> =
            moving.iter().enumerate().filter(|(i, _)| group[*i] == group[k]).map(|(_, m)| *m).collect();
        if members.len() < 2 {
            continue;
        }
        let chains: Vec<Vec<String>> = members.iter().map(|m| chain(&m.parent.link)).collect();
        let lowest = chains[0].iter().find(|l| chains.iter().all(|c| c.contains(l))).cloned();
        let Some(lowest) = lowest else { continue };
        // Two fingers: the group's joints must hang from at least two different children of the root.
        let mut branches: Vec<String> = members
            .iter()
            .map(|m| {
                let c = chain(&m.child.link);
                let at = c.iter().position(|l| *l == lowest).unwrap_or(c.len());
                c[at.saturating_sub(1)].clone()
            })
            .collect();
        branches.sort();
        branches.dedup();
        if branches.len() < 2 {
            continue;
        }
        let mut joints = vec![j.name.clone()];
        joints.extend(members.iter().filter(|m| m.name != j.name).map(|m| m.name.clone()));
        hands.push(Hand { root: lowest, drive: j.name.clone(), joints, others: Vec::new(), coupled: None });
    }
    // Two uncoupled joints of one kind on one link are a pair of fingers without <mimic>; the
    // second follows the first so that they close together (opposite motion along their axes).
    let lone: Vec<usize> =
        (0..moving.len()).filter(|&k| group.iter().filter(|&&g| g == group[k]).count() == 1).collect();
    let mut used = vec![false; moving.len()];
    for (n, &a) in lone.iter().enumerate() {
        for &b in &lone[n + 1..] {
            let (ja, jb) = (moving[a], moving[b]);
            if used[a] || used[b] || ja.parent.link != jb.parent.link || ja.joint_type != jb.joint_type {
                continue;
            }
            let axis = |j: &urdf_rs::Joint| {
                let [r, p, y] = *j.origin.rpy;
                nalgebra::UnitQuaternion::from_euler_angles(r, p, y) * nalgebra::Vector3::from(*j.axis.xyz)
            };
            let multiplier = if axis(ja).dot(&axis(jb)) > 0.0 { -1.0 } else { 1.0 };
            used[a] = true;
            used[b] = true;
            hands.push(Hand {
                root: ja.parent.link.clone(),
                drive: ja.name.clone(),
                joints: vec![ja.name.clone(), jb.name.clone()],
                others: Vec::new(),
                coupled: Some((jb.name.clone(), multiplier)),
            });
        }
    }
    hands
}

/// `robot` cut to `hand`, with the coupling it lacks written as a `<mimic>`.
pub fn hand_robot(robot: &Robot, hand: &Hand) -> Robot {
    let mut out = crop(robot, &hand.root);
    if let Some((name, multiplier)) = &hand.coupled
        && let Some(j) = out.joints.iter_mut().find(|j| j.name == *name)
    {
        j.mimic = Some(urdf_rs::Mimic { joint: hand.drive.clone(), multiplier: Some(*multiplier), offset: None });
    }
    out
}

/// Links from `link` up to the URDF root, `link` first (at most `limit + 1`: a cycle is an
/// error reported elsewhere).
fn ancestry(parent_of: &HashMap<&str, &str>, link: &str, limit: usize) -> Vec<String> {
    let mut out = vec![link.to_string()];
    while let Some(p) = parent_of.get(out[out.len() - 1].as_str()) {
        if out.len() > limit {
            break;
        }
        out.push(p.to_string());
    }
    out
}

/// `robot` cut to `root` and the links below it.
pub fn crop(robot: &Robot, root: &str) -> Robot {
    let mut keep = std::collections::HashSet::from([root.to_string()]);
    let mut grew = true;
    while grew {
        grew = false;
        for j in &robot.joints {
            if keep.contains(&j.parent.link) && keep.insert(j.child.link.clone()) {
                grew = true;
            }
        }
    }
    let mut out = robot.clone();
    out.links.retain(|l| keep.contains(&l.name));
    out.joints.retain(|j| keep.contains(&j.parent.link) && keep.contains(&j.child.link));
    out
}
