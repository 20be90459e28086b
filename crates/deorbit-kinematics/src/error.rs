//! The kinematics layer's error type.

/// Everything that can go wrong building a chaser model or evaluating its kinematics.
///
/// Each variant names the element (link, joint, frame) or quantity at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF text could not be parsed (malformed or truncated XML, a missing required attribute).
    #[error("URDF could not be parsed: {message}")]
    UrdfParse {
        /// The parser's description of the problem.
        message: String,
    },
    /// A URDF file could not be read.
    #[error("cannot read URDF file '{path}': {message}")]
    Io {
        /// The path that was given.
        path: String,
        /// The operating system's description.
        message: String,
    },
    /// The model has no links at all.
    #[error("the model has no links")]
    NoLinks,
    /// Two links share a name.
    #[error("duplicate link name '{name}'")]
    DuplicateLink {
        /// The repeated name.
        name: String,
    },
    /// Two joints share a name.
    #[error("duplicate joint name '{name}'")]
    DuplicateJoint {
        /// The repeated name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint '{joint}' names missing link '{link}'")]
    MissingLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
    },
    /// A link is the child of more than one joint.
    #[error("link '{link}' has two parents (joints '{first}' and '{second}')")]
    MultipleParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// The joints form a loop (no root, or links unreachable from the root).
    #[error("the kinematic graph has a loop through link '{link}'")]
    Loop {
        /// A link on (or cut off by) the loop.
        link: String,
    },
    /// More than one link has no parent.
    #[error("the model has more than one root link: {roots:?}")]
    MultipleRoots {
        /// The parentless links.
        roots: Vec<String>,
    },
    /// A link has negative mass.
    #[error("link '{link}' has negative mass {mass}")]
    NegativeMass {
        /// The link.
        link: String,
        /// Its mass.
        mass: f64,
    },
    /// A link's inertia tensor is not positive semi-definite.
    #[error(
        "link '{link}' inertia is not positive semi-definite (smallest principal moment {min_moment})"
    )]
    InertiaNotPositive {
        /// The link.
        link: String,
        /// Smallest eigenvalue of the tensor.
        min_moment: f64,
    },
    /// A link's principal moments break the triangle inequality `I1 + I2 >= I3`.
    #[error("link '{link}' inertia breaks the triangle inequality (principal moments {moments:?})")]
    InertiaTriangle {
        /// The link.
        link: String,
        /// Its principal moments.
        moments: [f64; 3],
    },
    /// A full inertia tensor that is not symmetric (a typing error: the loader would otherwise
    /// keep only its symmetric part).
    #[error("link '{link}' inertia is not symmetric (largest |I - I^T| entry {asymmetry:e})")]
    InertiaAsymmetric {
        /// The link.
        link: String,
        /// The largest entry of `I - I^T`.
        asymmetry: f64,
    },
    /// A movable joint's axis is zero or not finite.
    #[error("joint '{joint}' has a zero or non-finite axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {element}")]
    NonFinite {
        /// Where it was found, e.g. "link 'arm' inertia".
        element: String,
    },
    /// A joint type deorbit does not model inside the tree.
    #[error(
        "joint '{joint}' has unsupported type '{kind}' (revolute, continuous, prismatic and fixed are supported)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A planar root on a model with a joint that does not move in the world x-y plane.
    #[error(
        "planar root, but joint '{joint}' does not move in the x-y plane (revolute axes must be along z, prismatic axes in the plane)"
    )]
    NonPlanarJoint {
        /// The joint.
        joint: String,
    },
    /// A free or planar root whose base body has no mass.
    #[error("a {root} root needs a base with mass, but base link '{link}' has none")]
    MasslessBase {
        /// The base link.
        link: String,
        /// The root kind.
        root: String,
    },
    /// A named frame (end-effector link) does not exist.
    #[error("no link named '{name}' in the model")]
    UnknownFrame {
        /// The name asked for.
        name: String,
    },
    /// A state vector has the wrong length.
    #[error("{what} has {got} entries, the model needs {expected}")]
    Dimension {
        /// Which vector.
        what: String,
        /// The required length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A state holds NaN or infinity, or a zero quaternion.
    #[error("invalid state: {what}")]
    InvalidState {
        /// What is wrong.
        what: String,
    },
    /// The Euler-rate map `E(delta)` is singular (pitch at +-90 deg).
    #[error("Euler-angle singularity: pitch {pitch} rad is at +-pi/2")]
    EulerSingularity {
        /// The pitch angle reached.
        pitch: f64,
    },
    /// Inverse kinematics did not reach the pose.
    #[error(
        "pose unreachable: inverse kinematics stopped after {iterations} iterations with residual {position_residual:.3e} m, {orientation_residual:.3e} rad"
    )]
    Unreachable {
        /// Remaining position error.
        position_residual: f64,
        /// Remaining orientation error.
        orientation_residual: f64,
        /// Iterations run.
        iterations: usize,
    },
}
