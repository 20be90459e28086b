//! The chaser model: a kinematic tree of rigid bodies with a root joint, built and validated from a
//! link/joint description (URDF, a builder, or a spacecraft base plus a mounted arm).

use std::collections::HashMap;

use nalgebra::{Isometry3, SymmetricEigen, Translation3, UnitQuaternion, Vector3};

use crate::KinematicsError;
use crate::spatial::RigidInertia;

/// How the base is attached to the world (`docs/conventions.md`, "State of the chaser").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RootJoint {
    /// The base is fixed in the world: `q = [joints]`.
    Fixed,
    /// The base moves in the world x-y plane and turns about world z: `q = [x_C0, y_C0, theta_0, joints]`.
    Planar,
    /// The base floats freely: `q = [r_C0 (3), quaternion w x y z (4), joints]`.
    Free,
}

impl RootJoint {
    /// Number of base velocity coordinates (0, 3 or 6).
    pub fn base_dofs(self) -> usize {
        match self {
            RootJoint::Fixed => 0,
            RootJoint::Planar => 3,
            RootJoint::Free => 6,
        }
    }

    /// Number of base configuration coordinates (0, 3 or 7).
    pub fn base_coords(self) -> usize {
        match self {
            RootJoint::Fixed => 0,
            RootJoint::Planar => 3,
            RootJoint::Free => 7,
        }
    }

    /// Number of translational base velocity coordinates (0, 2 or 3): the first ones.
    pub fn base_translations(self) -> usize {
        match self {
            RootJoint::Fixed => 0,
            RootJoint::Planar => 2,
            RootJoint::Free => 3,
        }
    }

    /// The base part of a generalized force `[F_s; n_s; tau]` as a force and a torque in world
    /// axes (the planar base's force in x-y and torque about z; none for a fixed base).
    pub fn base_wrench(self, generalized: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let g = generalized;
        match self {
            RootJoint::Free => (
                Vector3::new(g[0], g[1], g[2]),
                Vector3::new(g[3], g[4], g[5]),
            ),
            RootJoint::Planar => (Vector3::new(g[0], g[1], 0.0), Vector3::new(0.0, 0.0, g[2])),
            RootJoint::Fixed => (Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// The lower-case name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            RootJoint::Fixed => "fixed",
            RootJoint::Planar => "planar",
            RootJoint::Free => "free",
        }
    }
}

impl std::str::FromStr for RootJoint {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fixed" => Ok(RootJoint::Fixed),
            "planar" => Ok(RootJoint::Planar),
            "free" => Ok(RootJoint::Free),
            other => Err(format!(
                "unknown root joint '{other}' (expected fixed, planar or free)"
            )),
        }
    }
}

/// The kind of a joint in a link/joint description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (limits ignored).
    Revolute,
    /// Rotation about the axis without limits (URDF `continuous`).
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// A rigid connection; merged into the parent body.
    Fixed,
}

impl JointKind {
    fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }
}

/// A link of the description: a name and mass properties in the link frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Link name.
    pub name: String,
    /// Mass properties in the link frame (zero for a massless frame).
    pub inertia: RigidInertia,
}

/// A joint of the description.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Joint name.
    pub name: String,
    /// Joint kind.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the child link frame in the parent link frame at zero joint position.
    pub origin: Isometry3<f64>,
    /// Joint axis in the child frame (normalised when the model is built; ignored for fixed joints).
    pub axis: Vector3<f64>,
}

/// The movable joint that connects a body to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyJoint {
    /// Joint name.
    pub name: String,
    /// `true` for a prismatic joint, `false` for revolute/continuous.
    pub prismatic: bool,
    /// Pose of this body's frame in the parent body's frame at zero joint position.
    pub placement: Isometry3<f64>,
    /// Unit joint axis in this body's frame.
    pub axis: Vector3<f64>,
}

/// A rigid body after fixed joints are merged.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the link that leads the body.
    pub name: String,
    /// Parent body index (`None` for the base). Always smaller than this body's index.
    pub parent: Option<usize>,
    /// The movable joint to the parent (`None` for the base).
    pub joint: Option<BodyJoint>,
    /// Mass properties of the body and everything rigidly attached to it, in the body frame.
    pub inertia: RigidInertia,
}

/// A named frame: a URDF link (merged or not) located on a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Link name.
    pub name: String,
    /// Index of the body carrying it.
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub placement: Isometry3<f64>,
}

/// An end-effector: a body-fixed frame given by a link and a fixed offset pose (a tool frame). Its
/// x-axis is the contact normal `n` at contact (`docs/conventions.md`, "Contact frame").
#[derive(Clone, Debug, PartialEq)]
pub struct EndEffector {
    /// The link it is attached to.
    pub link: String,
    /// Index of the body carrying it.
    pub body: usize,
    /// Pose of the end-effector frame in the body frame.
    pub placement: Isometry3<f64>,
}

/// A chaser: a tree of rigid bodies in depth-first order with a root joint.
///
/// Body 0 is the base; every other body has exactly one movable joint. The velocity order is the
/// base coordinates (per [`RootJoint`]) followed by the joints of bodies 1, 2, ... in order.
#[derive(Clone, Debug, PartialEq)]
pub struct ChaserModel {
    name: String,
    root: RootJoint,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    links: Vec<String>,
    dof_parent: Vec<Option<usize>>,
    dof_body: Vec<usize>,
    // For each coordinate, itself and every coordinate up the tree (descending), flattened.
    support: Vec<usize>,
    support_start: Vec<usize>,
}

impl ChaserModel {
    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The root joint kind.
    pub fn root(&self) -> RootJoint {
        self.root
    }

    /// Bodies in depth-first order (body 0 is the base).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Every link of the description as a frame on a body.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Link names in document order.
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// Number of movable joints N.
    pub fn num_joints(&self) -> usize {
        self.bodies.len() - 1
    }

    /// Length of the configuration vector `q`.
    pub fn nq(&self) -> usize {
        self.root.base_coords() + self.num_joints()
    }

    /// Length of the velocity vector `u`.
    pub fn nv(&self) -> usize {
        self.root.base_dofs() + self.num_joints()
    }

    /// Movable joint names in velocity order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.bodies[1..]
            .iter()
            .filter_map(|b| b.joint.as_ref().map(|j| j.name.as_str()))
            .collect()
    }

    /// Total mass of the chaser.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// Centre of mass of the base body in the base frame: the base reference point r_C0.
    pub fn base_com(&self) -> Vector3<f64> {
        self.bodies[0].inertia.com
    }

    /// For each velocity coordinate, the next one up the tree (Featherstone's lambda, expanded to
    /// coordinates); `None` at the top.
    pub fn dof_parent(&self) -> &[Option<usize>] {
        &self.dof_parent
    }

    /// For each velocity coordinate, the body it moves.
    pub fn dof_body(&self) -> &[usize] {
        &self.dof_body
    }

    /// Coordinate `k` and every coordinate up the tree from it, in descending order (the
    /// coordinates whose motion moves the body of `k`). Precomputed, so loops over it are not
    /// bound by walking parent links.
    #[inline]
    pub fn dof_support(&self, k: usize) -> &[usize] {
        &self.support[self.support_start[k]..self.support_start[k + 1]]
    }

    /// Velocity index of the joint of body `body` (>= 1).
    pub fn body_dof(&self, body: usize) -> usize {
        self.root.base_dofs() + body - 1
    }

    /// The last velocity coordinate on the path from the root to `body`, if any.
    pub fn body_last_dof(&self, body: usize) -> Option<usize> {
        if body == 0 {
            self.root.base_dofs().checked_sub(1)
        } else {
            Some(self.body_dof(body))
        }
    }

    /// The frame of link `name`.
    pub fn frame(&self, name: &str) -> Result<&Frame, KinematicsError> {
        self.frames
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| KinematicsError::UnknownFrame {
                name: name.to_string(),
            })
    }

    /// An end-effector on link `link` with tool offset `offset` (pose of the end-effector frame in
    /// the link frame).
    pub fn end_effector(
        &self,
        link: &str,
        offset: Isometry3<f64>,
    ) -> Result<EndEffector, KinematicsError> {
        let frame = self.frame(link)?;
        Ok(EndEffector {
            link: link.to_string(),
            body: frame.body,
            placement: frame.placement * offset,
        })
    }

    /// The neutral configuration: base at the origin with identity attitude, joints at zero.
    pub fn neutral_configuration(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq()];
        if self.root == RootJoint::Free {
            q[3] = 1.0;
        }
        q
    }

    /// A copy of this model with every body's mass properties replaced by `f(body index, inertia)`
    /// (used to give a controller an imperfect model). The result is validated again.
    pub fn with_inertias(
        &self,
        mut f: impl FnMut(usize, &RigidInertia) -> RigidInertia,
    ) -> Result<ChaserModel, KinematicsError> {
        let mut out = self.clone();
        for (i, b) in out.bodies.iter_mut().enumerate() {
            let new = f(i, &b.inertia);
            check_inertia(&b.name, &new)?;
            b.inertia = new;
        }
        check_base(&out)?;
        Ok(out)
    }
}

/// A programmatic description of a chaser: links and joints, as in URDF.
///
/// ```
/// use deorbit_kinematics::{ChaserBuilder, RigidInertia, RootJoint};
/// use nalgebra::{Isometry3, Matrix3, Vector3};
/// let rod = RigidInertia::new(1.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::identity() * 0.1);
/// let model = ChaserBuilder::new("two-link")
///     .link("base", RigidInertia::new(10.0, Vector3::zeros(), Matrix3::identity()))
///     .link("arm", rod)
///     .revolute("shoulder", "base", "arm", Isometry3::translation(1.0, 0.0, 0.0), Vector3::z())
///     .build(RootJoint::Planar)
///     .unwrap();
/// assert_eq!(model.nv(), 4);
/// ```
#[derive(Clone, Debug, Default)]
pub struct ChaserBuilder {
    name: String,
    links: Vec<LinkSpec>,
    joints: Vec<JointSpec>,
}

impl ChaserBuilder {
    /// An empty description named `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..Self::default()
        }
    }

    /// A description from explicit link and joint lists.
    pub fn from_parts(
        name: impl Into<String>,
        links: Vec<LinkSpec>,
        joints: Vec<JointSpec>,
    ) -> Self {
        Self {
            name: name.into(),
            links,
            joints,
        }
    }

    /// Adds a link.
    pub fn link(mut self, name: impl Into<String>, inertia: RigidInertia) -> Self {
        self.links.push(LinkSpec {
            name: name.into(),
            inertia,
        });
        self
    }

    /// Adds a joint of any kind.
    pub fn joint(mut self, joint: JointSpec) -> Self {
        self.joints.push(joint);
        self
    }

    fn add_joint(
        self,
        kind: JointKind,
        name: &str,
        parent: &str,
        child: &str,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
    ) -> Self {
        self.joint(JointSpec {
            name: name.into(),
            kind,
            parent: parent.into(),
            child: child.into(),
            origin,
            axis,
        })
    }

    /// Adds a revolute joint.
    pub fn revolute(
        self,
        name: &str,
        parent: &str,
        child: &str,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
    ) -> Self {
        self.add_joint(JointKind::Revolute, name, parent, child, origin, axis)
    }

    /// Adds a prismatic joint.
    pub fn prismatic(
        self,
        name: &str,
        parent: &str,
        child: &str,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
    ) -> Self {
        self.add_joint(JointKind::Prismatic, name, parent, child, origin, axis)
    }

    /// Adds a fixed joint (merged into the parent body when built).
    pub fn fixed(self, name: &str, parent: &str, child: &str, origin: Isometry3<f64>) -> Self {
        self.add_joint(
            JointKind::Fixed,
            name,
            parent,
            child,
            origin,
            Vector3::zeros(),
        )
    }

    /// The links so far.
    pub fn links(&self) -> &[LinkSpec] {
        &self.links
    }

    /// The joints so far.
    pub fn joints(&self) -> &[JointSpec] {
        &self.joints
    }

    /// Validates the description and builds the model with root joint `root`.
    pub fn build(self, root: RootJoint) -> Result<ChaserModel, KinematicsError> {
        build_model(self, root)
    }
}

fn finite_iso(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().all(|v| v.is_finite())
        && iso.rotation.coords.iter().all(|v| v.is_finite())
}

/// Checks one link's mass properties: finite, non-negative mass, PSD inertia obeying the triangle
/// inequality.
pub fn check_inertia(link: &str, inertia: &RigidInertia) -> Result<(), KinematicsError> {
    if !inertia.mass.is_finite()
        || !inertia.com.iter().all(|v| v.is_finite())
        || !inertia.inertia.iter().all(|v| v.is_finite())
    {
        return Err(KinematicsError::NonFinite {
            element: format!("link '{link}' inertial"),
        });
    }
    if inertia.mass < 0.0 {
        return Err(KinematicsError::NegativeMass {
            link: link.to_string(),
            mass: inertia.mass,
        });
    }
    let sym = (inertia.inertia + inertia.inertia.transpose()) * 0.5;
    let mut moments = SymmetricEigen::new(sym).eigenvalues;
    moments.as_mut_slice().sort_by(f64::total_cmp);
    let scale = moments.iter().map(|m| m.abs()).fold(0.0, f64::max);
    let tol = 1e-9 * scale + f64::MIN_POSITIVE;
    let asymmetry = (inertia.inertia - inertia.inertia.transpose()).amax();
    if asymmetry > tol {
        return Err(KinematicsError::InertiaAsymmetric {
            link: link.to_string(),
            asymmetry,
        });
    }
    if moments[0] < -tol {
        return Err(KinematicsError::InertiaNotPositive {
            link: link.to_string(),
            min_moment: moments[0],
        });
    }
    if moments[0] + moments[1] < moments[2] - tol {
        return Err(KinematicsError::InertiaTriangle {
            link: link.to_string(),
            moments: [moments[0], moments[1], moments[2]],
        });
    }
    Ok(())
}

fn check_base(model: &ChaserModel) -> Result<(), KinematicsError> {
    if model.root != RootJoint::Fixed && model.bodies[0].inertia.mass <= 0.0 {
        return Err(KinematicsError::MasslessBase {
            link: model.bodies[0].name.clone(),
            root: model.root.name().to_string(),
        });
    }
    Ok(())
}

fn build_model(spec: ChaserBuilder, root: RootJoint) -> Result<ChaserModel, KinematicsError> {
    let ChaserBuilder {
        name,
        links,
        joints,
    } = spec;
    if links.is_empty() {
        return Err(KinematicsError::NoLinks);
    }
    let link_index = index_links(&links)?;
    let tree = joint_tree(&links, &joints, &link_index)?;
    let root_link = root_link(&links, &tree.parent_joint)?;
    let (bodies, frames) = merge_fixed_joints(&links, &joints, &link_index, &tree, root_link)?;
    let dofs = DofTree::of(root, &bodies);
    let model = ChaserModel {
        name,
        root,
        bodies,
        frames,
        links: links.iter().map(|l| l.name.clone()).collect(),
        dof_parent: dofs.parent,
        dof_body: dofs.body,
        support: dofs.support,
        support_start: dofs.support_start,
    };
    check_base(&model)?;
    if root == RootJoint::Planar {
        check_planar(&model)?;
    }
    Ok(model)
}

/// Link names to indices, each name once, each inertia physical.
fn index_links(links: &[LinkSpec]) -> Result<HashMap<&str, usize>, KinematicsError> {
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(KinematicsError::DuplicateLink {
                name: l.name.clone(),
            });
        }
        check_inertia(&l.name, &l.inertia)?;
    }
    Ok(link_index)
}

/// The joints as a tree over the links: each link's parent joint and each link's child joints
/// (in document order).
struct JointTree {
    parent_joint: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
}

/// Checks each joint (a unique name, a finite origin, a usable axis, links that exist, one parent
/// per link, no self-loop) and links them into a [`JointTree`].
fn joint_tree(
    links: &[LinkSpec],
    joints: &[JointSpec],
    link_index: &HashMap<&str, usize>,
) -> Result<JointTree, KinematicsError> {
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(KinematicsError::DuplicateJoint {
                name: j.name.clone(),
            });
        }
        check_joint_geometry(j)?;
        let missing = |link: &str| KinematicsError::MissingLink {
            joint: j.name.clone(),
            link: link.to_string(),
        };
        let p = *link_index
            .get(j.parent.as_str())
            .ok_or_else(|| missing(&j.parent))?;
        let c = *link_index
            .get(j.child.as_str())
            .ok_or_else(|| missing(&j.child))?;
        if let Some(first) = parent_joint[c] {
            return Err(KinematicsError::MultipleParents {
                link: j.child.clone(),
                first: joints[first].name.clone(),
                second: j.name.clone(),
            });
        }
        if p == c {
            return Err(KinematicsError::Loop {
                link: j.child.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    Ok(JointTree {
        parent_joint,
        children,
    })
}

/// A joint's origin must be finite and a movable joint's axis finite and non-zero.
fn check_joint_geometry(j: &JointSpec) -> Result<(), KinematicsError> {
    if !finite_iso(&j.origin) {
        return Err(KinematicsError::NonFinite {
            element: format!("joint '{}' origin", j.name),
        });
    }
    if j.kind.is_movable() {
        let n = j.axis.norm();
        if !j.axis.iter().all(|v| v.is_finite()) || n < 1e-12 {
            return Err(KinematicsError::ZeroAxis {
                joint: j.name.clone(),
            });
        }
    }
    Ok(())
}

/// The one link without a parent joint.
fn root_link(links: &[LinkSpec], parent_joint: &[Option<usize>]) -> Result<usize, KinematicsError> {
    let roots: Vec<usize> = (0..links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    match roots.as_slice() {
        [] => Err(KinematicsError::Loop {
            link: links[0].name.clone(),
        }),
        [r] => Ok(*r),
        many => Err(KinematicsError::MultipleRoots {
            roots: many.iter().map(|&i| links[i].name.clone()).collect(),
        }),
    }
}

/// The bodies and frames: a depth-first walk from the root, children in document order; a
/// movable joint starts a body, a fixed joint merges its child link into the current one (its
/// inertia combined, its frame placed in the body). A link the walk never reaches is a loop.
fn merge_fixed_joints(
    links: &[LinkSpec],
    joints: &[JointSpec],
    link_index: &HashMap<&str, usize>,
    tree: &JointTree,
    root_link: usize,
) -> Result<(Vec<Body>, Vec<Frame>), KinematicsError> {
    let mut bodies: Vec<Body> = vec![Body {
        name: links[root_link].name.clone(),
        parent: None,
        joint: None,
        inertia: links[root_link].inertia,
    }];
    let mut frames: Vec<Frame> = vec![Frame {
        name: links[root_link].name.clone(),
        body: 0,
        placement: Isometry3::identity(),
    }];
    let mut visited = vec![false; links.len()];
    visited[root_link] = true;
    // Stack of (link, body, placement of link in body, next child position).
    let mut stack: Vec<(usize, usize, Isometry3<f64>, usize)> =
        vec![(root_link, 0, Isometry3::identity(), 0)];
    while let Some(top) = stack.last_mut() {
        let (link, body, placement, next) = *top;
        if next >= tree.children[link].len() {
            stack.pop();
            continue;
        }
        top.3 += 1;
        let j = &joints[tree.children[link][next]];
        let c = link_index[j.child.as_str()];
        visited[c] = true;
        let child_link = &links[c];
        let in_body = placement * j.origin;
        let (body, placement) = if j.kind.is_movable() {
            bodies.push(Body {
                name: child_link.name.clone(),
                parent: Some(body),
                joint: Some(BodyJoint {
                    name: j.name.clone(),
                    prismatic: j.kind == JointKind::Prismatic,
                    placement: in_body,
                    axis: j.axis.normalize(),
                }),
                inertia: child_link.inertia,
            });
            (bodies.len() - 1, Isometry3::identity())
        } else {
            let moved = child_link.inertia.transformed(
                &in_body.rotation.to_rotation_matrix(),
                &in_body.translation.vector,
            );
            bodies[body].inertia = bodies[body].inertia.combined(&moved);
            (body, in_body)
        };
        frames.push(Frame {
            name: child_link.name.clone(),
            body,
            placement,
        });
        stack.push((c, body, placement, 0));
    }
    if let Some(lost) = visited.iter().position(|v| !v) {
        return Err(KinematicsError::Loop {
            link: links[lost].name.clone(),
        });
    }
    Ok((bodies, frames))
}

/// The velocity coordinates as a tree: the base's first (each the parent of the next), then one
/// per joint body; each coordinate's support (itself and its ancestors), flattened.
struct DofTree {
    parent: Vec<Option<usize>>,
    body: Vec<usize>,
    support: Vec<usize>,
    support_start: Vec<usize>,
}

impl DofTree {
    fn of(root: RootJoint, bodies: &[Body]) -> Self {
        let nb = root.base_dofs();
        let mut parent = Vec::with_capacity(nb + bodies.len() - 1);
        let mut body = Vec::with_capacity(nb + bodies.len() - 1);
        for k in 0..nb {
            parent.push(k.checked_sub(1));
            body.push(0);
        }
        for (i, b) in bodies.iter().enumerate().skip(1) {
            let p = b.parent.expect("non-base body has a parent");
            parent.push(if p == 0 {
                nb.checked_sub(1)
            } else {
                Some(nb + p - 1)
            });
            body.push(i);
        }
        let mut support = Vec::new();
        let mut support_start = vec![0];
        for k in 0..parent.len() {
            let mut x = Some(k);
            while let Some(d) = x {
                support.push(d);
                x = parent[d];
            }
            support_start.push(support.len());
        }
        Self {
            parent,
            body,
            support,
            support_start,
        }
    }
}

/// Every joint of a planar chaser must keep the motion in the world x-y plane: revolute axes along
/// the base z axis, prismatic axes perpendicular to it (checked at the zero configuration, which
/// such joints preserve).
fn check_planar(model: &ChaserModel) -> Result<(), KinematicsError> {
    let mut rot_in_base: Vec<UnitQuaternion<f64>> = Vec::with_capacity(model.bodies.len());
    for b in &model.bodies {
        let r = match (&b.joint, b.parent) {
            (Some(j), Some(p)) => rot_in_base[p] * j.placement.rotation,
            _ => UnitQuaternion::identity(),
        };
        if let Some(j) = &b.joint {
            let a = r * j.axis;
            let planar = if j.prismatic {
                a.z.abs() < 1e-9
            } else {
                a.x.abs() < 1e-9 && a.y.abs() < 1e-9
            };
            if !planar {
                return Err(KinematicsError::NonPlanarJoint {
                    joint: j.name.clone(),
                });
            }
        }
        rot_in_base.push(r);
    }
    Ok(())
}

/// A pose from a translation and URDF roll-pitch-yaw angles.
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}
