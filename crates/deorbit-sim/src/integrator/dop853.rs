//! Dormand-Prince 8(5,3): the eighth-order pair of Hairer, Norsett & Wanner's DOP853 (Solving
//! Ordinary Differential Equations I, sec. II.10), with its error estimate blended from a fifth-
//! and a third-order embedded solution and its seventh-order dense output.
//!
//! A step takes twelve stages; the rate at its end (a thirteenth evaluation, the next step's
//! first stage) is taken once the step is accepted, so that the last evaluation the engine sees
//! is at the step's end, as it is for Dormand-Prince 5(4). The dense output takes three more
//! stages, then the end rate again for the same reason: sixteen evaluations a step, since the
//! engine prepares the dense output of every accepted step (its observers read it).
//!
//! Measured on deorbit's runs: in contact the steps resolve the designed oscillation at
//! `h omega_nc` of 0.3 to 0.5, where the eighth order takes 10-35% more evaluations than
//! DOPRI5 at the same tolerances, for first-undershoot errors four times and free-space
//! tracking and momentum-bookkeeping errors 100 to 1000 times smaller: a method for accuracy,
//! not for speed at the default tolerances.

// The coefficients as Hairer's DOP853 prints them (30 digits): rounded to a double on reading.
#![allow(clippy::excessive_precision)]

use super::{Integrator, RateFn, Trial};
use crate::SimError;

/// Stages of a step (the end rate is the thirteenth, index 12).
const STAGES: usize = 12;

/// Nodes of the twelve stages, then of the three dense-output stages (indices 13-15).
const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-1,
    0.789002279381515978178381316732e-1,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    1.0 / 3.0,
    0.25,
    4.0 / 13.0,
    127.0 / 195.0,
    0.6,
    6.0 / 7.0,
    1.0,
    1.0,
    0.1,
    0.2,
    7.0 / 9.0,
];

/// Stage coefficients: row `s` holds `(j, a_sj)` for the stages `j < s` it uses.
const A: [&[(usize, f64)]; 16] = [
    &[],
    &[(0, 5.26001519587677318785587544488e-2)],
    &[
        (0, 1.97250569845378994544595329183e-2),
        (1, 5.91751709536136983633785987549e-2),
    ],
    &[
        (0, 2.95875854768068491816892993775e-2),
        (2, 8.87627564304205475450678981324e-2),
    ],
    &[
        (0, 2.41365134159266685502369798665e-1),
        (2, -8.84549479328286085344864962717e-1),
        (3, 9.24834003261792003115737966543e-1),
    ],
    &[
        (0, 3.7037037037037037037037037037e-2),
        (3, 1.70828608729473871279604482173e-1),
        (4, 1.25467687566822425016691814123e-1),
    ],
    &[
        (0, 3.7109375e-2),
        (3, 1.70252211019544039314978060272e-1),
        (4, 6.02165389804559606850219397283e-2),
        (5, -1.7578125e-2),
    ],
    &[
        (0, 3.70920001185047927108779319836e-2),
        (3, 1.70383925712239993810214054705e-1),
        (4, 1.07262030446373284651809199168e-1),
        (5, -1.53194377486244017527936158236e-2),
        (6, 8.27378916381402288758473766002e-3),
    ],
    &[
        (0, 6.24110958716075717114429577812e-1),
        (3, -3.36089262944694129406857109825),
        (4, -8.68219346841726006818189891453e-1),
        (5, 2.75920996994467083049415600797e1),
        (6, 2.01540675504778934086186788979e1),
        (7, -4.34898841810699588477366255144e1),
    ],
    &[
        (0, 4.77662536438264365890433908527e-1),
        (3, -2.48811461997166764192642586468),
        (4, -5.90290826836842996371446475743e-1),
        (5, 2.12300514481811942347288949897e1),
        (6, 1.52792336328824235832596922938e1),
        (7, -3.32882109689848629194453265587e1),
        (8, -2.03312017085086261358222928593e-2),
    ],
    &[
        (0, -9.3714243008598732571704021658e-1),
        (3, 5.18637242884406370830023853209),
        (4, 1.09143734899672957818500254654),
        (5, -8.14978701074692612513997267357),
        (6, -1.85200656599969598641566180701e1),
        (7, 2.27394870993505042818970056734e1),
        (8, 2.49360555267965238987089396762),
        (9, -3.0467644718982195003823669022),
    ],
    &[
        (0, 2.27331014751653820792359768449),
        (3, -1.05344954667372501984066689879e1),
        (4, -2.00087205822486249909675718444),
        (5, -1.79589318631187989172765950534e1),
        (6, 2.79488845294199600508499808837e1),
        (7, -2.85899827713502369474065508674),
        (8, -8.87285693353062954433549289258),
        (9, 1.23605671757943030647266201528e1),
        (10, 6.43392746015763530355970484046e-1),
    ],
    // Index 12, the end rate, is taken at the solution (`B`), not from this table.
    &[],
    &[
        (0, 5.61675022830479523392909219681e-2),
        (6, 2.53500210216624811088794765333e-1),
        (7, -2.46239037470802489917441475441e-1),
        (8, -1.24191423263816360469010140626e-1),
        (9, 1.5329179827876569731206322685e-1),
        (10, 8.20105229563468988491666602057e-3),
        (11, 7.56789766054569976138603589584e-3),
        (12, -8.298e-3),
    ],
    &[
        (0, 3.18346481635021405060768473261e-2),
        (5, 2.83009096723667755288322961402e-2),
        (6, 5.35419883074385676223797384372e-2),
        (7, -5.49237485713909884646569340306e-2),
        (10, -1.08347328697249322858509316994e-4),
        (11, 3.82571090835658412954920192323e-4),
        (12, -3.40465008687404560802977114492e-4),
        (13, 1.41312443674632500278074618366e-1),
    ],
    &[
        (0, -4.28896301583791923408573538692e-1),
        (5, -4.69762141536116384314449447206),
        (6, 7.68342119606259904184240953878),
        (7, 4.06898981839711007970213554331),
        (8, 3.56727187455281109270669543021e-1),
        (12, -1.39902416515901462129418009734e-3),
        (13, 2.9475147891527723389556272149),
        (14, -9.15095847217987001081870187138),
    ],
];

/// Weights of the eighth-order solution (stages 0, 5-11).
const B: [(usize, f64); 8] = [
    (0, 5.42937341165687622380535766363e-2),
    (5, 4.45031289275240888144113950566),
    (6, 1.89151789931450038304281599044),
    (7, -5.8012039600105847814672114227),
    (8, 3.1116436695781989440891606237e-1),
    (9, -1.52160949662516078556178806805e-1),
    (10, 2.01365400804030348374776537501e-1),
    (11, 4.47106157277725905176885569043e-2),
];

/// The third-order estimate is `B - BHH` on stages 0, 8 and 11.
const BHH: [(usize, f64); 3] = [
    (0, 0.244094488188976377952755905512),
    (8, 0.733846688281611857341361741547),
    (11, 0.220588235294117647058823529412e-1),
];

/// The fifth-order error estimate's weights (stages 0, 5-11).
const ER: [(usize, f64); 8] = [
    (0, 0.1312004499419488073250102996e-1),
    (5, -0.1225156446376204440720569753e1),
    (6, -0.4957589496572501915214079952),
    (7, 0.1664377182454986536961530415e1),
    (8, -0.3503288487499736816886487290),
    (9, 0.3341791187130174790297318841),
    (10, 0.8192320648511571246570742613e-1),
    (11, -0.2235530786388629525884427845e-1),
];

/// Dense-output coefficients of the four highest terms, on stages 0, 5-15.
const D: [[f64; 16]; 4] = [
    [
        -0.84289382761090128651353491142e1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.56671495351937776962531783590,
        -0.30689499459498916912797304727e1,
        0.23846676565120698287728149680e1,
        0.21170345824450282767155149946e1,
        -0.87139158377797299206789907490,
        0.22404374302607882758541771650e1,
        0.63157877876946881815570249290,
        -0.88990336451333310820698117400e-1,
        0.18148505520854727256656404962e2,
        -0.91946323924783554000451984436e1,
        -0.44360363875948939664310572000e1,
    ],
    [
        0.10427508642579134603413151009e2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.24228349177525818288430175319e3,
        0.16520045171727028198505394887e3,
        -0.37454675472269020279518312152e3,
        -0.22113666853125306036270938578e2,
        0.77334326684722638389603898808e1,
        -0.30674084731089398182061213626e2,
        -0.93321305264302278729567221706e1,
        0.15697238121770843886131091075e2,
        -0.31139403219565177677282850411e2,
        -0.93529243588444783865713862664e1,
        0.35816841486394083752465898540e2,
    ],
    [
        0.19985053242002433820987653617e2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.38703730874935176555105901742e3,
        -0.18917813819516756882830838328e3,
        0.52780815920542364900561016686e3,
        -0.11573902539959630126141871134e2,
        0.68812326946963000169666922661e1,
        -0.10006050966910838403183860980e1,
        0.77771377980534432092869265740,
        -0.27782057523535084065932004339e1,
        -0.60196695231264120758267380846e2,
        0.84320405506677161018159903784e2,
        0.11992291136182789328035130030e2,
    ],
    [
        -0.25693933462703749003312586129e2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.15418974869023643374053993627e3,
        -0.23152937917604549567536039109e3,
        0.35763911791061412378285349910e3,
        0.93405324183624310003907691704e2,
        -0.37458323136451633156875139351e2,
        0.10409964950896230045147246184e3,
        0.29840293426660503123344363579e2,
        -0.43533456590011143754432175058e2,
        0.96324553959188282948394950600e2,
        -0.39177261675615439165231486172e2,
        -0.14972683625798562581422125276e3,
    ],
];

/// Largest and smallest factor a step grows or shrinks by, and the safety factor.
const GROW: f64 = 6.0;
const SHRINK: f64 = 0.333;
const SAFETY: f64 = 0.9;

/// Dormand-Prince 8(5,3) with its step-size control.
pub struct Dop853 {
    n: usize,
    max_step: f64,
    /// Stage rates: 0-11 the step's, 12 the rate at its end, 13-15 the dense output's.
    k: [Vec<f64>; 16],
    xi: Vec<f64>,
    end: Vec<f64>,
    dense: [Vec<f64>; 8],
    have_fsal: bool,
    /// The last attempt was rejected: the next accepted step does not grow.
    rejected: bool,
    h: f64,
    last_error: f64,
}

impl Dop853 {
    /// Buffers for tangent dimension `n`; steps no longer than `max_step`. The tolerances enter
    /// through the error scales the run supplies (`atol + rtol |y|`).
    pub fn new(n: usize, max_step: f64) -> Self {
        let v = || vec![0.0; n];
        Self {
            n,
            max_step,
            k: std::array::from_fn(|_| v()),
            xi: v(),
            end: v(),
            dense: std::array::from_fn(|_| v()),
            have_fsal: false,
            rejected: false,
            h: 1e-3f64.min(max_step),
            last_error: 0.0,
        }
    }

    /// Evaluates stage `s` (its offset from the stages before it) at `t + C[s] h`.
    fn stage(&mut self, s: usize, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        for i in 0..self.n {
            let mut acc = 0.0;
            for &(j, a) in A[s] {
                acc += a * self.k[j][i];
            }
            self.xi[i] = h * acc;
        }
        let (xi, k) = (&self.xi, &mut self.k[s]);
        f(t + C[s] * h, xi, k)
    }

    /// Stages 1-11 and the end offset, given the first stage in `k[0]`; returns the scaled
    /// error norm when `scale` is given (Hairer's blend of the fifth- and third-order
    /// estimates, `err5^2 / sqrt(err5^2 + 0.01 err3^2)`).
    fn stages(
        &mut self,
        t: f64,
        h: f64,
        scale: Option<&[f64]>,
        f: &mut RateFn<'_>,
    ) -> Result<f64, SimError> {
        for s in 1..STAGES {
            self.stage(s, t, h, f)?;
        }
        let (mut err5, mut err3, mut counted) = (0.0, 0.0, 0usize);
        for i in 0..self.n {
            let y: f64 = B.iter().map(|&(j, b)| b * self.k[j][i]).sum();
            self.end[i] = h * y;
            // Components with an infinite scale (bookkeeping) do not enter the norm.
            if let Some(scale) = scale
                && scale[i].is_finite()
            {
                let e3 = y - BHH.iter().map(|&(j, b)| b * self.k[j][i]).sum::<f64>();
                let e5: f64 = ER.iter().map(|&(j, e)| e * self.k[j][i]).sum();
                err3 += (e3 / scale[i]).powi(2);
                err5 += (e5 / scale[i]).powi(2);
                counted += 1;
            }
        }
        let deno = err5 + 0.01 * err3;
        if deno <= 0.0 || counted == 0 {
            return Ok(0.0);
        }
        Ok(h.abs() * err5 / (counted as f64 * deno).sqrt())
    }

    /// The rate at the step's end, into `k[12]`: the next step's first stage, and the last
    /// evaluation the engine reads the end's command and contact from.
    fn end_rate(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        let (end, k) = (&self.end, &mut self.k[12]);
        f(t + h, end, k)
    }
}

impl Integrator for Dop853 {
    fn next_step(&self) -> f64 {
        self.h.min(self.max_step)
    }

    fn attempt(
        &mut self,
        t: f64,
        h: f64,
        scale: &[f64],
        f: &mut RateFn<'_>,
    ) -> Result<Trial, SimError> {
        if !self.have_fsal {
            self.xi.fill(0.0);
            let (xi, k) = (&self.xi, &mut self.k[0]);
            f(t, xi, k)?;
            self.have_fsal = true;
        }
        let err = self.stages(t, h, Some(scale), f)?;
        // A step far too long for a stiff spring overflows its high stages: rejected like any
        // other, at the largest cut; a run whose state is not finite still ends (below).
        if err.is_nan() || err > 1.0 {
            self.rejected = true;
            self.h = h * if err.is_finite() {
                (SAFETY * err.powf(-1.0 / 8.0)).max(SHRINK)
            } else {
                SHRINK
            };
            if self.h < 1e-12 * (1.0 + t) {
                return Err(if err.is_finite() {
                    SimError::StepSizeUnderflow {
                        time: t,
                        step: self.h,
                    }
                } else {
                    SimError::NonFinite {
                        time: t,
                        what: "the integrator's error estimate",
                    }
                });
            }
            return Ok(Trial::Rejected);
        }
        self.last_error = err;
        self.end_rate(t, h, f)?;
        Ok(Trial::Accepted)
    }

    fn shorten(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        self.stages(t, h, None, f)?;
        self.end_rate(t, h, f)
    }

    fn end_offset(&self) -> &[f64] {
        &self.end
    }

    fn first_rate(&self) -> &[f64] {
        &self.k[0]
    }

    fn prepare_dense(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        for s in 13..16 {
            self.stage(s, t, h, f)?;
        }
        for i in 0..self.n {
            let ydiff = self.end[i];
            let bspl = h * self.k[0][i] - ydiff;
            self.dense[0][i] = 0.0;
            self.dense[1][i] = ydiff;
            self.dense[2][i] = bspl;
            self.dense[3][i] = ydiff - h * self.k[12][i] - bspl;
            for (r, d) in D.iter().enumerate() {
                let mut acc = 0.0;
                for (s, &ds) in d.iter().enumerate() {
                    if ds != 0.0 {
                        acc += ds * self.k[s][i];
                    }
                }
                self.dense[4 + r][i] = h * acc;
            }
        }
        // The engine reads the end's command and contact from the last evaluation.
        let (end, k) = (&self.end, &mut self.k[12]);
        f(t + h, end, k)
    }

    fn dense_offset(&self, theta: f64, out: &mut [f64]) {
        let s1 = 1.0 - theta;
        let d = &self.dense;
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            *o = d[0][i]
                + theta
                    * (d[1][i]
                        + s1 * (d[2][i]
                            + theta
                                * (d[3][i]
                                    + s1 * (d[4][i]
                                        + theta * (d[5][i] + s1 * (d[6][i] + theta * d[7][i]))))));
        }
    }

    fn accept(&mut self, h: f64, restart: bool, end_rate: &[f64]) {
        let grow = if self.last_error == 0.0 {
            GROW
        } else {
            (SAFETY * self.last_error.powf(-1.0 / 8.0)).clamp(SHRINK, GROW)
        };
        let grow = if self.rejected { grow.min(1.0) } else { grow };
        self.rejected = false;
        self.h = h * grow;
        if restart {
            self.h = self.h.max(1e-6);
            self.have_fsal = false;
        } else {
            self.k[0].copy_from_slice(end_rate);
            self.have_fsal = true;
        }
    }

    fn restart(&mut self) {
        self.have_fsal = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eighth_order_and_dense_output_seventh() {
        let run = |h: f64| super::super::tests::errors(&mut Dop853::new(2, 1.0), h, 10.0);
        let (g1, d1) = run(0.5);
        let (g2, d2) = run(0.25);
        // Global order 8: the error falls by 2^8 = 256 under halving.
        assert!(
            g1 < 1e-8 && (180.0..360.0).contains(&(g1 / g2)),
            "global order: {g1:e} -> {g2:e}, ratio {}",
            g1 / g2
        );
        // The continuous extension is seventh order: its local error falls by 2^8 under halving.
        assert!(
            d1 < 1e-8 && d1 / d2 > 150.0,
            "dense order: {d1:e} -> {d2:e}, ratio {}",
            d1 / d2
        );
    }

    #[test]
    fn rejects_a_step_too_large_and_shrinks_it() {
        let mut m = Dop853::new(2, 100.0);
        let mut f = super::super::tests::oscillator([0.0, 1.0]);
        let tight = [1e-12, 1e-12];
        assert_eq!(
            m.attempt(0.0, 5.0, &tight, &mut f).unwrap(),
            Trial::Rejected
        );
        assert!(m.next_step() < 5.0 && m.next_step() >= SHRINK * 5.0);
        // Accepted at a small enough step; after a rejection the next step does not grow.
        let h = 1e-2;
        assert_eq!(m.attempt(0.0, h, &tight, &mut f).unwrap(), Trial::Accepted);
        m.accept(h, false, &[1.0, 0.0]);
        assert!(m.next_step() <= h);
        assert_eq!(m.attempt(h, h, &tight, &mut f).unwrap(), Trial::Accepted);
        m.accept(h, false, &[1.0, 0.0]);
        assert!(m.next_step() <= GROW * h && m.next_step() > h);
    }
}
