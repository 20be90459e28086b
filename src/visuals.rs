//! The shapes a 3-D view draws for a run's bodies: each chaser link's URDF `<visual>` elements
//! (boxes, cylinders and spheres as given; meshes when the file is found and in a format a
//! viewer reads: glTF, GLB, OBJ, STL, and COLLADA, which the replay reads with `mesh-loader` into
//! triangle meshes with their materials' colours), or else a simple shape along the link; the
//! spacecraft base and the target as boxes.
//!
//! **Fallbacks (documented, never an error):** a mesh that is not found, not readable, whose
//! bytes fail [`check_mesh`] (a corrupt file, a Git LFS pointer) or in another format (the
//! repository ships the example-robot-data URDFs without their meshes: give `chaser.mesh_path`
//! or `--mesh-path` where they are) becomes a capsule from the link's body origin to its first child's joint
//! (radius from the body's mass, 2 to 8 cm), or a sphere for a body without children; the
//! [`Visual::note`] says why. A link without visuals gets the same. A body of known mass and
//! principal inertia is drawn as the uniform box with those figures
//! (`a^2 = 6 (I_y + I_z - I_x) / m`, ...), or a cube of its mass at 1,000 kg/m^3 when the moments
//! cannot belong to a box.
//!
//! Mesh paths: `file://` is stripped; `package://NAME/REST` is looked for as `REST` and as
//! `NAME/REST` below each folder of the mesh search path (`chaser.mesh_path`, then `--mesh-path`),
//! then below the URDF's folder and every folder above it; a relative path is relative to the
//! URDF's folder, then to each folder of the search path.

use std::path::{Path, PathBuf};

use deorbit_kinematics::ChaserModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::scenario::ScenarioFile;

/// A shape, in its own frame (cylinders and capsules along z, centred).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box of these full sizes.
    Box {
        /// Edge lengths (m).
        size: [f64; 3],
    },
    /// A cylinder.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule (a cylinder with hemispherical ends; `length` between the centres).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length between the end centres (m).
        length: f64,
    },
    /// A mesh file in a format viewers read, scaled.
    Mesh {
        /// The file.
        path: PathBuf,
        /// Scale per axis.
        scale: [f64; 3],
    },
}

/// One shape on one body.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The URDF link it belongs to.
    pub link: String,
    /// The model body carrying it.
    pub body: usize,
    /// Its pose in the body's frame.
    pub placement: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
    /// Why a fallback stands in for what the URDF gave (`None`: as given).
    pub note: Option<String>,
}

/// Mesh formats a viewer reads (COLLADA through `mesh-loader`).
pub const MESH_FORMATS: [&str; 5] = ["dae", "glb", "gltf", "obj", "stl"];

/// The largest mesh file read (bytes): 256 MiB.
pub const MESH_LIMIT: u64 = 256 << 20;

/// The URDF text and folder of a scenario file's chaser (the built-in models' embedded text).
fn urdf_sources(file: &ScenarioFile, base_dir: &Path) -> Vec<(String, PathBuf)> {
    use deorbit_kinematics::catalog::{KINOVA_URDF, PLANAR_TABLE1_URDF, UR5_URDF};
    let c = &file.chaser;
    let embedded = |t: &str| (t.to_string(), PathBuf::from("."));
    let read = |p: &Path| {
        let p = base_dir.join(p);
        crate::scenario::read_text_bounded(&p, deorbit_kinematics::URDF_LIMIT, "a URDF")
            .ok()
            .map(|t| (t, p.parent().map(Path::to_path_buf).unwrap_or_default()))
    };
    match (&c.model, &c.urdf, &c.arm) {
        (Some(m), _, _) => match m.as_str() {
            "planar_table1" => vec![embedded(PLANAR_TABLE1_URDF)],
            "ur5_on_base" => vec![embedded(UR5_URDF)],
            "kinova_on_base" => vec![embedded(KINOVA_URDF)],
            _ => Vec::new(),
        },
        (None, Some(u), _) => read(u).into_iter().collect(),
        (None, None, Some(arm)) => read(&arm.urdf).into_iter().collect(),
        _ => Vec::new(),
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// Where a URDF mesh file name points (module docs), if it exists.
pub fn resolve_mesh(filename: &str, urdf_dir: &Path) -> Option<PathBuf> {
    resolve_mesh_in(filename, urdf_dir, &[])
}

/// The same with a mesh search path, looked in first (module docs).
pub fn resolve_mesh_in(filename: &str, urdf_dir: &Path, search: &[PathBuf]) -> Option<PathBuf> {
    let name = filename.strip_prefix("file://").unwrap_or(filename);
    if let Some(rest) = name.strip_prefix("package://") {
        let (pkg, tail) = rest.split_once('/')?;
        let ancestors = std::iter::successors(Some(urdf_dir), |d| d.parent());
        let dirs = search.iter().map(PathBuf::as_path).chain(ancestors);
        for d in dirs {
            for candidate in [d.join(tail), d.join(pkg).join(tail)] {
                if candidate.is_file() {
                    return Some(candidate);
                }
            }
        }
        return None;
    }
    let p = Path::new(name);
    if p.is_absolute() {
        return p.is_file().then(|| p.to_path_buf());
    }
    std::iter::once(urdf_dir)
        .chain(search.iter().map(PathBuf::as_path))
        .map(|d| d.join(p))
        .find(|c| c.is_file())
}

/// A URDF mesh as a [`Shape::Mesh`], or why it cannot be one.
fn mesh_shape(
    filename: &str,
    scale: Option<&urdf_rs::Vec3>,
    (urdf_dir, search): (&Path, &[PathBuf]),
) -> Result<Shape, String> {
    let ext = Path::new(filename)
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    if !MESH_FORMATS.contains(&ext.as_str()) {
        return Err(format!(
            "mesh {filename}: .{ext} is not a format the viewer reads ({})",
            MESH_FORMATS.join(", ")
        ));
    }
    let path = resolve_mesh_in(filename, urdf_dir, search).ok_or_else(|| {
        format!("mesh {filename}: not found (give chaser.mesh_path or --mesh-path)")
    })?;
    let bytes = deorbit_kinematics::read_bounded(&path, MESH_LIMIT, "a mesh")
        .map_err(|e| format!("mesh {}: unreadable: {e}", path.display()))?;
    check_mesh(&ext, &bytes)
        .map_err(|why| format!("mesh {}: unreadable: {why}", path.display()))?;
    Ok(Shape::Mesh {
        path,
        scale: scale.map_or([1.0; 3], |s| [s[0], s[1], s[2]]),
    })
}

/// Whether `bytes` look like a mesh of format `ext` (one of [`MESH_FORMATS`]): the checks a
/// viewer's loader would fail on first, so that a broken file falls back to a stand-in rather
/// than showing as an error inside the viewer.
///
/// - STL: binary (an 84-byte header whose triangle count gives the file's length exactly,
///   `84 + 50 n`, with `n > 0`) or ASCII (`solid` then at least one `facet`);
/// - OBJ: UTF-8 text with at least one vertex (`v`) and one face (`f`) line;
/// - GLB: the `glTF` magic, version 2 and the header's length equal to the file's;
/// - glTF: a JSON object with an `asset` member;
/// - COLLADA: read whole by `mesh-loader`, with at least one triangle.
pub fn check_mesh(ext: &str, bytes: &[u8]) -> Result<(), String> {
    let text = || std::str::from_utf8(bytes).map_err(|_| "not UTF-8 text".to_string());
    match ext {
        "dae" => {
            let meshes = collada_meshes(bytes)?;
            if meshes.iter().any(|m| !m.triangles.is_empty()) {
                Ok(())
            } else {
                Err("a COLLADA file without a triangle".to_string())
            }
        }
        "stl" => {
            if bytes.len() >= 84 {
                let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
                if n > 0 && n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
                    return Ok(());
                }
            }
            let ascii = std::str::from_utf8(bytes).ok().map(str::trim_start);
            match ascii {
                Some(t) if t.starts_with("solid") && t.contains("facet") => Ok(()),
                _ => Err(format!(
                    "not an STL file ({} bytes: neither binary, 84 + 50 x triangles, nor ASCII \
                     `solid ... facet`)",
                    bytes.len()
                )),
            }
        }
        "obj" => {
            let t = text()?;
            let has = |k: &str| t.lines().any(|l| l.split_whitespace().next() == Some(k));
            if has("v") && has("f") {
                Ok(())
            } else {
                Err("not an OBJ file (no `v` vertex and `f` face lines)".to_string())
            }
        }
        "glb" => {
            let word = |i: usize| {
                bytes
                    .get(i..i + 4)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            };
            if bytes.get(..4) != Some(b"glTF".as_slice()) {
                return Err("not a GLB file (no `glTF` magic)".to_string());
            }
            match (word(4), word(8)) {
                (Some(2), Some(len)) if len == bytes.len() => Ok(()),
                (Some(2), Some(len)) => Err(format!(
                    "GLB header says {len} bytes, the file has {}",
                    bytes.len()
                )),
                (v, _) => Err(format!("GLB version {v:?}, not 2")),
            }
        }
        "gltf" => {
            let v: serde_json::Value =
                serde_json::from_str(text()?).map_err(|e| format!("not glTF JSON: {e}"))?;
            if v.get("asset").is_some() {
                Ok(())
            } else {
                Err("not glTF JSON (no `asset` member)".to_string())
            }
        }
        other => Err(format!("not a mesh format the viewer reads: .{other}")),
    }
}

/// One triangle mesh of a COLLADA file, in the file's frame (its nodes' transforms and up axis
/// applied), with its material's diffuse colour if it gives one.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (empty if the file gives none).
    pub normals: Vec<[f32; 3]>,
    /// Triangles, as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// The material's diffuse colour, RGBA in [0, 1].
    pub colour: Option<[f32; 4]>,
}

/// The triangle meshes of a COLLADA file's bytes (read by `mesh-loader`), each index checked
/// against its vertices and every coordinate finite.
pub fn collada_meshes(bytes: &[u8]) -> Result<Vec<TriangleMesh>, String> {
    let scene = mesh_loader::collada::from_slice(bytes).map_err(|e| format!("not COLLADA: {e}"))?;
    let mut out = Vec::with_capacity(scene.meshes.len());
    for (i, m) in scene.meshes.into_iter().enumerate() {
        let n = m.vertices.len();
        if m.faces.iter().flatten().any(|&k| k as usize >= n) {
            return Err(format!(
                "mesh {i}: a triangle names a vertex it does not have"
            ));
        }
        if m.vertices.iter().flatten().any(|x| !x.is_finite()) {
            return Err(format!("mesh {i}: a vertex is not finite"));
        }
        let colour = scene.materials.get(i).and_then(|mat| mat.color.diffuse);
        out.push(TriangleMesh {
            normals: if m.normals.len() == n {
                m.normals
            } else {
                Vec::new()
            },
            positions: m.vertices,
            triangles: m.faces,
            colour,
        });
    }
    Ok(out)
}

/// The fallback shape of `body`: a capsule to its first child's joint, or a sphere.
fn stand_in(model: &ChaserModel, body: usize) -> (Isometry3<f64>, Shape) {
    let mass = model.bodies()[body].inertia.mass.max(0.0);
    let radius = (0.02 * (mass.max(1e-3)).cbrt()).clamp(0.02, 0.08);
    let child = model
        .bodies()
        .iter()
        .find(|b| b.parent == Some(body))
        .and_then(|b| b.joint.as_ref())
        .map(|j| j.placement.translation.vector);
    match child {
        Some(d) if d.norm() > 1e-6 => {
            let axis = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
            (
                Isometry3::from_parts(Translation3::from(d * 0.5), axis),
                Shape::Capsule {
                    radius,
                    length: d.norm(),
                },
            )
        }
        _ => (Isometry3::identity(), Shape::Sphere { radius }),
    }
}

/// The uniform box with mass `mass` and principal moments `inertia` (module docs).
pub fn inertia_box(mass: f64, inertia: &[f64; 3]) -> [f64; 3] {
    let [ix, iy, iz] = *inertia;
    let side = |a: f64, b: f64, c: f64| 6.0 * (b + c - a) / mass;
    let s = [side(ix, iy, iz), side(iy, iz, ix), side(iz, ix, iy)];
    if mass > 0.0 && s.iter().all(|v| v.is_finite() && *v > 0.0) {
        s.map(f64::sqrt)
    } else {
        [(mass.max(1e-3) / 1000.0).cbrt(); 3]
    }
}

/// Every chaser body's shapes for a scenario file (module docs): the URDF's visuals where they
/// can be drawn, fallbacks elsewhere; the spacecraft base (a body with no URDF link visual) as
/// its inertia box.
pub fn chaser_visuals(file: &ScenarioFile, base_dir: &Path, model: &ChaserModel) -> Vec<Visual> {
    let mut out = Vec::new();
    let mut drawn = vec![false; model.bodies().len()];
    let search: Vec<PathBuf> = file
        .chaser
        .mesh_path
        .iter()
        .flatten()
        .map(|d| base_dir.join(d))
        .collect();
    for (text, dir) in urdf_sources(file, base_dir) {
        let Ok(robot) = urdf_rs::read_from_string(&text) else {
            continue;
        };
        for link in &robot.links {
            let Some(frame) = model.frames().iter().find(|f| f.name == link.name) else {
                continue;
            };
            for v in &link.visual {
                let placement = frame.placement * pose(&v.origin);
                let (placement, shape, note) =
                    geometry_shape(&v.geometry, placement, (model, frame.body), (&dir, &search));
                drawn[frame.body] = true;
                out.push(Visual {
                    link: link.name.clone(),
                    body: frame.body,
                    placement,
                    shape,
                    note,
                });
            }
        }
    }
    // A spacecraft bus with an arm on it: the bus is drawn whatever the arm's root link shows.
    if file.chaser.base.is_some() {
        drawn[0] = false;
    }
    for (i, b) in model.bodies().iter().enumerate() {
        if !drawn[i] {
            out.push(fallback_visual(model, i, b));
        }
    }
    out
}

/// The shape of one URDF visual geometry at `placement` on `body`, with a note when a mesh that
/// cannot be drawn falls back to a stand-in (meshes resolve against the URDF's folder and the
/// mesh search path).
fn geometry_shape(
    geometry: &urdf_rs::Geometry,
    placement: Isometry3<f64>,
    (model, body): (&ChaserModel, usize),
    dirs: (&Path, &[PathBuf]),
) -> (Isometry3<f64>, Shape, Option<String>) {
    let shape = match geometry {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            size: [size[0], size[1], size[2]],
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            match mesh_shape(filename, scale.as_ref(), dirs) {
                Ok(m) => m,
                Err(why) => {
                    let (p, s) = stand_in(model, body);
                    let note = format!("{why}; drawn as a simple shape along the link");
                    return (p, s, Some(note));
                }
            }
        }
    };
    (placement, shape, None)
}

/// The visual of body `i` that has none of its own: the base as the uniform box of its mass and
/// inertia, a link as a simple shape along it.
fn fallback_visual(model: &ChaserModel, i: usize, b: &deorbit_kinematics::Body) -> Visual {
    let (placement, shape, note) = if i == 0 {
        // The diagonal (body axes): exact for the principal inertias scenarios give.
        let m = &b.inertia;
        let d = [m.inertia[(0, 0)], m.inertia[(1, 1)], m.inertia[(2, 2)]];
        (
            Isometry3::from_parts(Translation3::from(m.com), UnitQuaternion::identity()),
            Shape::Box {
                size: inertia_box(m.mass, &d),
            },
            "no visual: the base as the uniform box of its mass and inertia",
        )
    } else {
        let (p, s) = stand_in(model, i);
        (p, s, "no visual: a simple shape along the link")
    };
    Visual {
        link: b.name.clone(),
        body: i,
        placement,
        shape,
        note: Some(note.to_string()),
    }
}

/// The box drawn for the target: `target.size`, or the uniform box of its mass and inertia.
pub fn target_box(file: &ScenarioFile) -> [f64; 3] {
    let t = &file.target;
    t.size
        .unwrap_or_else(|| inertia_box(t.mass, &t.inertia_diag))
}
