//! Reading a recording back (with Rerun's own decoder): its entities, and the poses and scalars
//! logged on the `time` timeline (the recording store only, not the layout written with it). Used by the tests and by `deorbit replay --check`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rerun::TimelineName;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::LogMsg;
use rerun::log::Chunk;

use super::ReplayError;

/// A pose logged at a time: translation and quaternion `x, y, z, w` (f32, as stored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoggedPose {
    /// Time (s).
    pub t: f64,
    /// Translation.
    pub translation: [f32; 3],
    /// Rotation quaternion, `x, y, z, w`.
    pub quaternion: [f32; 4],
}

/// What a recording holds.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Every entity path with data.
    pub entities: BTreeSet<String>,
    /// Per entity, the poses (`Transform3D`) logged on the timeline, in time order.
    pub poses: BTreeMap<String, Vec<LoggedPose>>,
    /// Per entity, the scalars logged on the timeline (every series of the entity), in time
    /// order.
    pub scalars: BTreeMap<String, Vec<(f64, Vec<f64>)>>,
    /// Messages decoded.
    pub messages: usize,
}

impl Recording {
    /// The distinct times of an entity's poses: the frame count of a body.
    pub fn frames(&self, entity: &str) -> usize {
        self.poses.get(entity).map_or(0, Vec::len)
    }
}

fn read_err(path: &Path, e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Decodes the recording at `path`.
pub fn read(path: &Path) -> Result<Recording, ReplayError> {
    let file = std::fs::File::open(path).map_err(|e| read_err(path, e))?;
    let mut out = Recording::default();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.map_err(|e| read_err(path, e))?;
        out.messages += 1;
        // The recording's data, not the layout (the blueprint store) written with it.
        if let LogMsg::ArrowMsg(store, arrow) = msg
            && store.kind() == rerun::StoreKind::Recording
        {
            let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| read_err(path, e))?;
            take_chunk(&chunk, &mut out);
        }
    }
    for v in out.poses.values_mut() {
        v.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
    for v in out.scalars.values_mut() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Ok(out)
}

fn take_chunk(chunk: &Chunk, out: &mut Recording) {
    // Entity paths print with a leading slash; they are logged (and looked up) without.
    let entity = chunk.entity_path().to_string();
    let entity = entity.trim_start_matches('/').to_string();
    out.entities.insert(entity.clone());
    if chunk.is_static() {
        return;
    }
    let timeline = TimelineName::from_static_str("time");
    let secs = |t: rerun::external::re_log_types::TimeInt| t.as_i64() as f64 * 1e-9;
    let tr = rerun::Transform3D::descriptor_translation().component;
    let qu = rerun::Transform3D::descriptor_quaternion().component;
    let times: Vec<f64> = chunk
        .iter_component_indices(timeline, tr)
        .map(|(t, _)| secs(t))
        .collect();
    if !times.is_empty() {
        let translations = chunk.iter_component::<rerun::components::Translation3D>(tr);
        let quaternions = chunk.iter_component::<rerun::components::RotationQuat>(qu);
        let poses = out.poses.entry(entity.clone()).or_default();
        for ((t, p), q) in times.iter().zip(translations).zip(quaternions) {
            if let (Some(p), Some(q)) = (p.first(), q.first()) {
                poses.push(LoggedPose {
                    t: *t,
                    translation: p.0.0,
                    quaternion: q.0.0,
                });
            }
        }
    }
    let sc = rerun::Scalars::descriptor_scalars().component;
    let times: Vec<f64> = chunk
        .iter_component_indices(timeline, sc)
        .map(|(t, _)| secs(t))
        .collect();
    if !times.is_empty() {
        let values = chunk.iter_component::<rerun::components::Scalar>(sc);
        let series = out.scalars.entry(entity).or_default();
        for (t, v) in times.iter().zip(values) {
            series.push((*t, v.iter().map(|x| x.0.0).collect()));
        }
    }
}
