//! World-frame spatial algebra (Featherstone's 6-D vectors, all expressed in the inertial frame and
//! referred to its origin O).
//!
//! A motion vector is `[omega; v_O]`: the angular velocity and the velocity of the body point that is
//! instantaneously at O. A force vector is `[n_O; f]`: the moment about O and the force. Their dot
//! product is power. Keeping everything in one frame means composite inertias add without transforms,
//! which is what makes the world-frame CRBA and RNEA short.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// A spatial motion vector `[angular; linear]` in world coordinates about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part (rad/s, or rad/s^2 for an acceleration).
    pub angular: Vector3<f64>,
    /// Linear part: velocity of the body point at the world origin.
    pub linear: Vector3<f64>,
}

/// A spatial force vector `[moment about O; force]` in world coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the world origin (N m).
    pub moment: Vector3<f64>,
    /// Force (N).
    pub force: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion {
        angular: Vector3::new(0.0, 0.0, 0.0),
        linear: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A motion from its two parts.
    #[inline]
    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// Rotation about the axis `axis` (unit) through the point `point`.
    #[inline]
    pub fn revolute(axis: Vector3<f64>, point: Vector3<f64>) -> Self {
        Self::new(axis, point.cross(&axis))
    }

    /// Translation along `axis`.
    #[inline]
    pub fn prismatic(axis: Vector3<f64>) -> Self {
        Self::new(Vector3::zeros(), axis)
    }

    /// `self * s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Self {
        Self::new(self.angular * s, self.linear * s)
    }

    /// `self + other * s`.
    #[inline]
    pub fn add_scaled(&self, other: &Motion, s: f64) -> Self {
        Self::new(
            self.angular + other.angular * s,
            self.linear + other.linear * s,
        )
    }

    /// Velocity (or acceleration, linear part) of the body point at world position `p`:
    /// `v_O + omega x p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(p)
    }

    /// Motion cross product `self x m` (the rate of change of a vector `m` fixed in a body moving
    /// with `self`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion::new(
            self.angular.cross(&m.angular),
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        )
    }

    /// Force cross product `self x* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            moment: self.angular.cross(&f.moment) + self.linear.cross(&f.force),
            force: self.angular.cross(&f.force),
        }
    }

    /// Power `self . f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.moment) + self.linear.dot(&f.force)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion::new(self.angular + o.angular, self.linear + o.linear)
    }
}

impl std::ops::AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.angular += o.angular;
        self.linear += o.linear;
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force {
        moment: Vector3::new(0.0, 0.0, 0.0),
        force: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A pure force `f` applied at the world point `p`.
    #[inline]
    pub fn at_point(f: Vector3<f64>, p: Vector3<f64>) -> Self {
        Self {
            moment: p.cross(&f),
            force: f,
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            moment: self.moment + o.moment,
            force: self.force + o.force,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.moment += o.moment;
        self.force += o.force;
    }
}

/// Mass properties of a rigid body in its own frame: mass, centre of mass and the inertia tensor
/// about the centre of mass, both in body coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body axes (kg m^2).
    pub inertia: Matrix3<f64>,
}

impl Default for RigidInertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl RigidInertia {
    /// A massless frame.
    pub const ZERO: RigidInertia = RigidInertia {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Mass properties from their parts.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self { mass, com, inertia }
    }

    /// These mass properties seen from a frame in which this body's frame has pose
    /// (`rotation`, `translation`).
    pub fn transformed(&self, rotation: &Rotation3<f64>, translation: &Vector3<f64>) -> Self {
        let r = rotation.matrix();
        Self {
            mass: self.mass,
            com: r * self.com + translation,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// The combined mass properties of two bodies expressed in the same frame (parallel-axis
    /// theorem). Massless parts contribute nothing but their own rotational inertia.
    pub fn combined(&self, other: &RigidInertia) -> RigidInertia {
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 {
            (self.com * self.mass + other.com * other.mass) / mass
        } else {
            Vector3::zeros()
        };
        let shift = |m: f64, d: Vector3<f64>| {
            m * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        let inertia = self.inertia
            + other.inertia
            + shift(self.mass, self.com - com)
            + shift(other.mass, other.com - com);
        RigidInertia { mass, com, inertia }
    }
}

/// A rigid body's spatial inertia in world coordinates about the world origin, stored compactly as
/// mass `m`, first moment `h = m c` and the rotational inertia about O, `I_O`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorldInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` (kg m), c the world CoM.
    pub h: Vector3<f64>,
    /// Rotational inertia about the world origin (kg m^2).
    pub inertia_o: Matrix3<f64>,
}

impl WorldInertia {
    /// The zero inertia.
    pub const ZERO: WorldInertia = WorldInertia {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        inertia_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// World inertia of a body with mass properties `body` whose frame is at (`rot`, `pos`).
    #[inline]
    pub fn from_body(body: &RigidInertia, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Self {
        let c = rot * body.com + pos;
        let m = body.mass;
        // R I R^T - m (c c^T - |c|^2 1), symmetric: the upper triangle, then mirrored.
        let a = rot * body.inertia;
        let cc = c.norm_squared();
        let mut io = Matrix3::zeros();
        for i in 0..3 {
            for j in i..3 {
                let mut v =
                    a[(i, 0)] * rot[(j, 0)] + a[(i, 1)] * rot[(j, 1)] + a[(i, 2)] * rot[(j, 2)]
                        - m * c[i] * c[j];
                if i == j {
                    v += m * cc;
                }
                io[(i, j)] = v;
                io[(j, i)] = v;
            }
        }
        Self {
            mass: m,
            h: c * m,
            inertia_o: io,
        }
    }

    /// Spatial momentum (or force) `I * v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            moment: self.inertia_o * v.angular + self.h.cross(&v.linear),
            force: v.linear * self.mass - self.h.cross(&v.angular),
        }
    }

    /// `self += other`.
    #[inline]
    pub fn add_assign(&mut self, other: &WorldInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.inertia_o += other.inertia_o;
    }
}

/// Skew-symmetric cross-product matrix `[v]x`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation vector (axis times angle) of `r`, the logarithm map of SO(3).
pub fn rotation_log(r: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(r).scaled_axis()
}
