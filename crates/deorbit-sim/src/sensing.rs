//! Sensing for sampled control: what the sensors read at a sample instant ([`Sample`]), the
//! measurement delay line (a ring buffer allocated once), the noise models behind
//! [`NoiseModel`], and the zero-order-hold schedule ([`SampleClock`]).
//!
//! Force rate: the sampled sensors report no contact-force rate (`f_ext_rate = 0`); only
//! continuous control sees the contact law's rate (module `simulation`).

use deorbit_contact::TargetState;
use deorbit_control::Measurement;
use deorbit_kinematics::TaskSpace;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::plant::ContactState;
use crate::random::SplitMix64;
use crate::scenario::NoiseOptions;

/// What the sensors read at one sample instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Chaser configuration.
    pub q: Vec<f64>,
    /// Chaser velocity.
    pub u: Vec<f64>,
    /// Contact quantities (measured end-effector pose and twist, force and normal).
    pub contact: ContactState,
    /// Measured end-effector rotation (world).
    pub ee_rotation: Matrix3<f64>,
    /// The target's measured state.
    pub target: TargetState,
}

impl Sample {
    /// The sample with the world origin moved to the point at `p` moving at `v`
    /// ([`crate::PlantState::shift_origin`]).
    pub fn shift_origin(
        &mut self,
        root: deorbit_kinematics::RootJoint,
        p: &nalgebra::Vector3<f64>,
        v: &nalgebra::Vector3<f64>,
    ) {
        let mut st = crate::PlantState {
            q: std::mem::take(&mut self.q),
            u: std::mem::take(&mut self.u),
            target: self.target,
            impulse: [0.0; 6],
            friction: Default::default(),
        };
        let before = st.target;
        st.shift_origin(root, p, v);
        let (dp, dv) = (
            st.target.position - before.position,
            st.target.velocity - before.velocity,
        );
        self.q = st.q;
        self.u = st.u;
        self.target = st.target;
        let c = &mut self.contact;
        c.ee_position += dp;
        c.target_point += dp;
        for k in 0..3 {
            c.ee_twist[k] += dv[k];
        }
        c.target_point_velocity += dv;
    }

    /// Buffers for a chaser with `nq` configuration and `nv` velocity coordinates.
    pub fn new(nq: usize, nv: usize) -> Self {
        Self {
            q: vec![0.0; nq],
            u: vec![0.0; nv],
            contact: ContactState::default(),
            ee_rotation: Matrix3::identity(),
            target: TargetState::at_rest(Vector3::zeros()),
        }
    }

    /// The measurement the controller sees at time `t`.
    pub fn measurement(&self, t: f64) -> Measurement<'_> {
        Measurement {
            t,
            q: &self.q,
            u: &self.u,
            ee_pose: Some((self.contact.ee_position, self.ee_rotation)),
            ee_twist: Some(self.contact.ee_twist),
            f_ext: self.contact.force_vector(),
            f_ext_rate: Vector3::zeros(),
            target: self.target,
        }
    }
}

/// A sensor error model: perturbs a sample in place.
pub trait NoiseModel: Send {
    /// Perturbs the measured quantities of `sample` (taken in task space `space`).
    fn perturb(&mut self, sample: &mut Sample, space: TaskSpace);
}

/// No noise.
#[derive(Clone, Copy, Debug, Default)]
pub struct Noiseless;

impl NoiseModel for Noiseless {
    fn perturb(&mut self, _sample: &mut Sample, _space: TaskSpace) {}
}

/// Box-Muller on the project's [`SplitMix64`]: seeded Gaussian numbers.
#[derive(Clone, Debug)]
pub struct GaussianSource {
    source: SplitMix64,
    spare: Option<f64>,
}

impl GaussianSource {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            source: SplitMix64::new(seed ^ 0x5DEE_CE66_D1CE_4E5B),
            spare: None,
        }
    }

    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.source.open_f64()
    }

    /// Standard normal.
    pub fn gauss(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (a, b) = (self.uniform(), self.uniform());
        let r = (-2.0 * a.ln()).sqrt();
        let th = 2.0 * std::f64::consts::PI * b;
        self.spare = Some(r * th.sin());
        r * th.cos()
    }

    fn vec3(&mut self, s: f64) -> Vector3<f64> {
        if s > 0.0 {
            Vector3::new(self.gauss(), self.gauss(), self.gauss()) * s
        } else {
            Vector3::zeros()
        }
    }
}

/// White Gaussian noise on the force, end-effector position, attitude and twist, with the
/// standard deviations of [`NoiseOptions`].
#[derive(Clone, Debug)]
pub struct WhiteNoise {
    options: NoiseOptions,
    source: GaussianSource,
}

impl WhiteNoise {
    /// The model of `options` (seeded by `options.seed`).
    pub fn new(options: NoiseOptions) -> Self {
        Self {
            options,
            source: GaussianSource::new(options.seed),
        }
    }
}

impl NoiseModel for WhiteNoise {
    fn perturb(&mut self, s: &mut Sample, space: TaskSpace) {
        let nz = &self.options;
        if !nz.any() {
            return;
        }
        let g = &mut self.source;
        let true_contact = s.contact;
        // The measured force, friction and all, as one vector along the measured "normal".
        let fvec = s.contact.force_vector() + g.vec3(nz.force);
        if let Some(f) = s.contact.friction.as_mut() {
            f.world = Vector3::zeros();
        }
        let fmag = fvec.norm();
        if fmag > 0.0 {
            s.contact.normal = fvec / fmag;
        }
        s.contact.force = fmag;
        s.contact.ee_position += g.vec3(nz.position);
        let dv = g.vec3(nz.velocity);
        let dw = g.vec3(nz.angular_velocity);
        s.contact.ee_twist += Vector6::new(dv.x, dv.y, dv.z, dw.x, dw.y, dw.z);
        let da = g.vec3(nz.attitude);
        s.ee_rotation = UnitQuaternion::from_scaled_axis(da)
            .to_rotation_matrix()
            .matrix()
            * s.ee_rotation;
        if space == TaskSpace::Planar {
            s.contact.ee_position.z = true_contact.ee_position.z;
            s.contact.normal.z = 0.0;
        }
    }
}

/// The measurement delay: the controller sees the sample taken `delay` periods ago (the first
/// one until that many have been taken). A ring buffer of `delay + 1` samples, allocated once.
#[derive(Clone, Debug)]
pub struct DelayLine {
    buffer: Vec<Sample>,
    head: usize,
    len: usize,
}

impl DelayLine {
    /// Every held sample with the world origin moved ([`Sample::shift_origin`]).
    pub fn shift_origin(
        &mut self,
        root: deorbit_kinematics::RootJoint,
        p: &nalgebra::Vector3<f64>,
        v: &nalgebra::Vector3<f64>,
    ) {
        for s in &mut self.buffer {
            s.shift_origin(root, p, v);
        }
    }

    /// A line of `delay` periods for a chaser with `nq`, `nv` coordinates.
    pub fn new(delay: usize, nq: usize, nv: usize) -> Self {
        Self {
            buffer: (0..=delay).map(|_| Sample::new(nq, nv)).collect(),
            head: 0,
            len: 0,
        }
    }

    /// The slot the next sample is written into (then call [`DelayLine::commit`]).
    pub fn slot(&mut self) -> &mut Sample {
        let cap = self.buffer.len();
        if self.len == cap {
            // Full: the oldest sample is overwritten.
            &mut self.buffer[self.head]
        } else {
            &mut self.buffer[(self.head + self.len) % cap]
        }
    }

    /// Records the sample written into [`DelayLine::slot`].
    pub fn commit(&mut self) {
        let cap = self.buffer.len();
        if self.len == cap {
            self.head = (self.head + 1) % cap;
        } else {
            self.len += 1;
        }
    }

    /// The sample the controller sees now.
    pub fn delayed(&self) -> &Sample {
        &self.buffer[self.head]
    }
}

/// The zero-order-hold schedule: samples at `k * period`.
#[derive(Clone, Copy, Debug)]
pub struct SampleClock {
    period: f64,
    index: usize,
    next: f64,
}

impl SampleClock {
    /// Samples every `period` seconds from t = 0.
    pub fn new(period: f64) -> Self {
        Self {
            period,
            index: 0,
            next: 0.0,
        }
    }

    /// Whether a sample is due at `t`.
    pub fn due(&self, t: f64) -> bool {
        t >= self.next - 1e-9 * self.period
    }

    /// Marks the due sample taken.
    pub fn advance(&mut self) {
        self.index += 1;
        self.next = self.index as f64 * self.period;
    }

    /// The next sample instant.
    pub fn next(&self) -> f64 {
        self.next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_line_returns_the_sample_of_delay_periods_ago() {
        let mut line = DelayLine::new(2, 1, 1);
        let mut seen = Vec::new();
        for k in 0..6 {
            line.slot().q[0] = k as f64;
            line.commit();
            seen.push(line.delayed().q[0]);
        }
        // The first sample until two more have been taken, then k - 2.
        assert_eq!(seen, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        let mut none = DelayLine::new(0, 1, 1);
        none.slot().q[0] = 7.0;
        none.commit();
        assert_eq!(none.delayed().q[0], 7.0);
    }

    #[test]
    fn gaussian_source_has_unit_variance() {
        let mut g = GaussianSource::new(3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| g.gauss()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.03,
            "{mean} {var}"
        );
    }

    #[test]
    fn clock_is_due_at_multiples_of_the_period() {
        let mut c = SampleClock::new(0.1);
        assert!(c.due(0.0));
        c.advance();
        assert!(!c.due(0.05) && c.due(0.1 - 1e-12) && c.next() == 0.1);
    }
}
