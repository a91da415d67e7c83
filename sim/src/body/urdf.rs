//! Reading the body from its URDF: the link tree, the bodies the fixed joints merge links into,
//! the contact sites, and the dimensions the motion planner and the wearer's internal model use.
//!
//! The URDF is the one source of the body's dimensions (segment lengths, the ankle's height
//! above the sole, where the heel and forefoot contacts are). Nothing else hard-codes them.

use anyhow::{Context, Result, anyhow, bail};
use rapier3d::math::{Pose, Rotation, Vector};
use std::collections::HashMap;

/// The URDF shipped with the simulator.
pub const URDF: &str = include_str!("../../models/exo_wearer.urdf");

/// A parsed URDF with the lookups the simulator needs.
#[derive(Debug)]
pub struct Robot {
    /// The parsed file.
    pub urdf: urdf_rs::Robot,
    /// Index of the joint whose child is each link.
    joint_of: HashMap<String, usize>,
    /// The root link's name.
    pub root: String,
}

/// Converts a URDF vector.
pub fn v3(v: &urdf_rs::Vec3) -> Vector {
    Vector::new(v.0[0] as f32, v.0[1] as f32, v.0[2] as f32)
}

/// Converts a URDF pose (xyz, roll-pitch-yaw).
pub fn pose(p: &urdf_rs::Pose) -> Pose {
    let [r, pch, y] = p.rpy.0;
    let rot = Rotation::from_euler(
        rapier3d::glamx::EulerRot::ZYX,
        y as f32,
        pch as f32,
        r as f32,
    );
    Pose::from_parts(v3(&p.xyz), rot)
}

impl Robot {
    /// Parses URDF text. The tree must have exactly one root link.
    pub fn parse(text: &str) -> Result<Self> {
        let urdf = urdf_rs::read_from_string(text).context("parsing the model URDF")?;
        let joint_of: HashMap<String, usize> = urdf
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.child.link.clone(), i))
            .collect();
        let roots: Vec<&urdf_rs::Link> = urdf
            .links
            .iter()
            .filter(|l| !joint_of.contains_key(&l.name))
            .collect();
        if roots.len() != 1 {
            bail!(
                "the URDF must have exactly one root link, found {}",
                roots.len()
            );
        }
        let root = roots[0].name.clone();
        Ok(Self {
            urdf,
            joint_of,
            root,
        })
    }

    /// The link named `name`.
    pub fn link(&self, name: &str) -> Result<&urdf_rs::Link> {
        self.urdf
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| anyhow!("the URDF has no link named {name}"))
    }

    /// The joint named `name`.
    pub fn joint(&self, name: &str) -> Result<&urdf_rs::Joint> {
        self.urdf
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| anyhow!("the URDF has no joint named {name}"))
    }

    /// The joint whose child is `link` (none for the root).
    pub fn parent_joint(&self, link: &str) -> Option<&urdf_rs::Joint> {
        self.joint_of.get(link).map(|&i| &self.urdf.joints[i])
    }

    /// The non-fixed joints from `link` up to the root, nearest first.
    pub fn joints_above(&self, link: &str) -> Vec<&urdf_rs::Joint> {
        let mut out = Vec::new();
        let mut cur = link;
        for _ in 0..64 {
            let Some(j) = self.parent_joint(cur) else {
                break;
            };
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                out.push(j);
            }
            cur = &j.parent.link;
        }
        out
    }

    /// The link a link is merged into (the nearest ancestor reached through fixed joints,
    /// stopping at a joint in `cut`, whose child keeps a body of its own) and the link's pose in
    /// that body's frame.
    pub fn body_of<'a>(&'a self, name: &'a str, cut: &[&str]) -> Result<(&'a str, Pose)> {
        let mut pose_in_body = Pose::IDENTITY;
        let mut cur = name;
        for _ in 0..64 {
            match self.parent_joint(cur) {
                Some(j)
                    if matches!(j.joint_type, urdf_rs::JointType::Fixed)
                        && !cut.contains(&j.name.as_str()) =>
                {
                    pose_in_body = pose(&j.origin) * pose_in_body;
                    cur = j.parent.link.as_str();
                }
                _ => return Ok((cur, pose_in_body)),
            }
        }
        bail!("the URDF's joint tree has a cycle at {name}")
    }

    /// World pose of a link with every joint at zero and the root at `root_pose`.
    pub fn rest_pose(&self, name: &str, root_pose: Pose) -> Pose {
        let mut chain = Pose::IDENTITY;
        let mut cur = name;
        for _ in 0..64 {
            match self.parent_joint(cur) {
                Some(j) => {
                    chain = pose(&j.origin) * chain;
                    cur = j.parent.link.as_str();
                }
                None => break,
            }
        }
        root_pose * chain
    }

    /// Whether a link belongs to the exoskeleton (its name contains `exo`).
    pub fn is_exo(name: &str) -> bool {
        name.contains("exo")
    }
}

/// A contact site: a sphere on a link, in that link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SiteSpec {
    /// The collision element's name (`left_heel`, `seat_pelvis`, …).
    pub name: String,
    /// The link it belongs to.
    pub link: String,
    /// Centre in the link frame.
    pub center: Vector,
    /// Radius, m.
    pub radius: f32,
}

/// Every named sphere collision of the URDF: the compliant contact sites.
pub fn sites(robot: &Robot) -> Result<Vec<SiteSpec>> {
    let mut out = Vec::new();
    for link in &robot.urdf.links {
        for c in &link.collision {
            let Some(name) = &c.name else {
                bail!("link {}: every collision must be named", link.name);
            };
            let urdf_rs::Geometry::Sphere { radius } = c.geometry else {
                bail!(
                    "collision {name}: the exo simulator's contact sites are spheres (compliant \
                     contacts), not {:?}",
                    c.geometry
                );
            };
            out.push(SiteSpec {
                name: name.clone(),
                link: link.name.clone(),
                center: pose(&c.origin).translation,
                radius: radius as f32,
            });
        }
    }
    Ok(out)
}

/// Sagittal-plane dimensions of the body, read from the URDF: everything the motion planner
/// and the wearer's internal model need, so that no other file hard-codes a length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dims {
    /// Hip to knee, m.
    pub thigh: f32,
    /// Knee to ankle, m.
    pub shank: f32,
    /// Ankle above the sole (the heel sphere's lowest point with the foot flat), m.
    pub ankle_height: f32,
    /// Heel sphere centre in the foot frame (x forward, z up), m.
    pub heel: [f32; 2],
    /// Heel sphere radius, m.
    pub heel_radius: f32,
    /// Forefoot sphere centre in the foot frame, m.
    pub toe: [f32; 2],
    /// Forefoot sphere radius, m.
    pub toe_radius: f32,
    /// The seat sphere under the pelvis, in the pelvis frame, and its radius, m.
    pub seat: [f32; 3],
}

impl Dims {
    /// Reads the left leg's dimensions (the legs are mirror images).
    pub fn from_robot(robot: &Robot) -> Result<Self> {
        let len = |joint: &str| -> Result<f32> {
            let j = robot.joint(joint)?;
            let o = v3(&j.origin.xyz);
            Ok((o.x * o.x + o.z * o.z).sqrt())
        };
        let site = |name: &str| -> Result<SiteSpec> {
            sites(robot)?
                .into_iter()
                .find(|s| s.name == name)
                .ok_or_else(|| anyhow!("the URDF has no contact site {name}"))
        };
        let heel = site("left_heel")?;
        let toe = site("left_toe")?;
        let seat = site("seat_pelvis")?;
        Ok(Self {
            thigh: len("left_knee")?,
            shank: len("left_ankle")?,
            ankle_height: -(heel.center.z - heel.radius),
            heel: [heel.center.x, heel.center.z],
            heel_radius: heel.radius,
            toe: [toe.center.x, toe.center.z],
            toe_radius: toe.radius,
            seat: [seat.center.x, seat.center.z, seat.radius],
        })
    }

    /// Hip height when standing straight on flat feet, m.
    pub fn standing_hip_height(&self) -> f32 {
        self.thigh + self.shank + self.ankle_height
    }

    /// The shipped model's dimensions.
    pub fn shipped() -> Result<Self> {
        Self::from_robot(&Robot::parse(URDF)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_urdf_gives_winters_segment_lengths() {
        let d = Dims::shipped().unwrap();
        // Winter 2009 Table 4.1 for H = 1.75 m: thigh 0.245 H, leg 0.246 H, ankle 0.039 H.
        assert!((d.thigh - 0.245 * 1.75).abs() < 1e-3, "{d:?}");
        assert!((d.shank - 0.246 * 1.75).abs() < 1e-3, "{d:?}");
        assert!((d.ankle_height - 0.039 * 1.75).abs() < 1e-3, "{d:?}");
        assert!(d.toe[0] > 0.1 && d.heel[0] < 0.0);
    }

    #[test]
    fn every_link_has_visual_geometry() {
        let r = Robot::parse(URDF).unwrap();
        for l in &r.urdf.links {
            assert!(!l.visual.is_empty(), "link {} has no <visual>", l.name);
        }
    }
}
