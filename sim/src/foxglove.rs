//! The simulator's side of the Foxglove-native channels: the URDF on `/robot_description` once
//! and the pose of every link on `/tf` at the log profile's viewing rate, so a log (or the live
//! view) shows the body moving in Foxglove's 3D panel.
//!
//! Generic over the body: the frame tree is the URDF's own (each link's parent is the parent of
//! the joint it hangs from, the root hangs from `world`), and every pose is read from the
//! rapier bodies the body built from that URDF ([`Body::link_poses`]). A link added to the
//! URDF appears on `/tf` with nothing changed here.

use crate::body::Body;
use crate::run::sink::{TickRecord, TickSink};
use anyhow::{Context, Result};
use exo_log::LogWriter;
use exo_log::foxglove::{FrameTransform, WORLD_FRAME};
use rapier3d::math::Pose;
use std::collections::HashMap;
use std::sync::Arc;

/// Publishes the model's frame tree on `/tf` (and its URDF once on `/robot_description`).
#[derive(Debug)]
pub struct TfPublisher {
    /// `(parent, child)` of every link, in URDF order; the root's parent is `world`.
    edges: Vec<(Arc<str>, Arc<str>)>,
}

impl TfPublisher {
    /// Reads the frame tree from the URDF text and logs that text on `/robot_description`.
    pub fn new(urdf: &str, log: &LogWriter) -> Result<TfPublisher> {
        let robot = urdf_rs::read_from_string(urdf).context("parsing the model URDF")?;
        let parent_of: HashMap<&str, &str> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j.parent.link.as_str()))
            .collect();
        let world: Arc<str> = WORLD_FRAME.into();
        let edges = robot
            .links
            .iter()
            .map(|l| {
                let parent = parent_of
                    .get(l.name.as_str())
                    .map_or_else(|| world.clone(), |p| Arc::from(*p));
                (parent, Arc::from(l.name.as_str()))
            })
            .collect();
        log.robot_description(0, urdf);
        Ok(TfPublisher { edges })
    }

    /// Logs the frame tree at tick `k` if `/tf` is due then (one call per tick; nothing is
    /// computed on the other ticks).
    pub fn tick(&self, k: u64, model: &Body, log: &LogWriter) {
        if log.transforms_due(k) {
            log.transforms(k, self.transforms(model));
        }
    }

    /// Every link's pose in its parent's frame, from the bodies' world poses.
    pub fn transforms(&self, model: &Body) -> Vec<FrameTransform> {
        let world: HashMap<&str, Pose> = model.link_poses().collect();
        self.edges
            .iter()
            .filter_map(|(parent, child)| {
                let pose = *world.get(&**child)?;
                let local = match world.get(&**parent) {
                    Some(p) => p.inverse() * pose,
                    None => pose,
                };
                let (t, q) = (local.translation, local.rotation);
                Some(FrameTransform {
                    parent: parent.clone(),
                    child: child.clone(),
                    translation: [t.x, t.y, t.z].map(f64::from),
                    rotation: [q.x, q.y, q.z, q.w].map(f64::from),
                })
            })
            .collect()
    }
}

/// `/tf` as a per-tick consumer of the run (`run::sink`): the publisher and the log it writes to.
#[derive(Debug)]
pub struct TfSink<'a> {
    /// The frame tree.
    pub tf: TfPublisher,
    /// The log.
    pub log: &'a LogWriter,
}

impl TickSink for TfSink<'_> {
    fn tick(&mut self, r: &TickRecord<'_>) {
        self.tf.tick(r.tick, r.body, self.log);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::URDF;
    use crate::scenario::{Scenario, ScenarioOptions};

    /// The pose of a link composed along the tree from the transforms equals the body's world
    /// pose (a transform tree Foxglove would build the same way).
    #[test]
    fn composed_transforms_give_the_world_poses() {
        let path = std::env::temp_dir().join(format!("exo-tf-{}.mcap", std::process::id()));
        let log = LogWriter::create(&path, &exo_log::RunMetadata::default()).unwrap();
        let scenario = Scenario::named("walk", &ScenarioOptions::default()).unwrap();
        let model = Body::new(URDF, &scenario.body).unwrap();
        let tf = TfPublisher::new(URDF, &log).unwrap();
        let all = tf.transforms(&model);
        let robot = urdf_rs::read_from_string(URDF).unwrap();
        assert_eq!(all.len(), robot.links.len(), "one transform per link");
        let by_child: HashMap<&str, &FrameTransform> = all.iter().map(|t| (&*t.child, t)).collect();
        let world: HashMap<&str, Pose> = model.link_poses().collect();
        for (name, pose) in &world {
            let mut p = glam_pose(by_child[name]);
            let mut cur = &*by_child[name].parent;
            while cur != WORLD_FRAME {
                p = glam_pose(by_child[cur]) * p;
                cur = &by_child[cur].parent;
            }
            let d = (p.translation - pose.translation).length();
            assert!(d < 1e-5, "{name}: {d} m off");
            assert!(p.rotation.dot(pose.rotation).abs() > 1.0 - 1e-6, "{name}");
        }
        drop(log);
        let _ = std::fs::remove_file(&path);
    }

    fn glam_pose(t: &FrameTransform) -> Pose {
        let [x, y, z] = t.translation.map(|v| v as f32);
        let [qx, qy, qz, qw] = t.rotation.map(|v| v as f32);
        Pose::from_parts(
            rapier3d::math::Vector::new(x, y, z),
            rapier3d::math::Rotation::from_xyzw(qx, qy, qz, qw),
        )
    }
}
