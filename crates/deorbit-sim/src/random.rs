//! The project's one seeded random generator, SplitMix64 (Steele, Lea and Flood 2014): the
//! sweeps' cases, the campaigns' model errors and the sensors' noise all draw from it, each from
//! its own key, so a run or a case depends on its seed (and id) alone.

/// SplitMix64.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

/// The golden-ratio increment of SplitMix64.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

impl SplitMix64 {
    /// A generator starting from `state`.
    pub fn new(state: u64) -> Self {
        Self { state }
    }

    /// The generator of case `id` of `seed` (sweeps and campaigns): its stream depends on
    /// nothing else.
    pub fn keyed(seed: u64, id: u64) -> Self {
        Self::new(
            seed.wrapping_mul(GAMMA)
                ^ id.wrapping_mul(0xD1B5_4A32_D192_ED03)
                ^ 0x2545_F491_4F6C_DD1D,
        )
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) (53 bits).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in (0, 1) (53 bits, centred: never 0, so its logarithm is finite).
    pub fn open_f64(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Log-uniform in [lo, hi).
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.next_f64()).exp()
    }

    /// +1 or -1 with equal probability.
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() >> 63 == 1 {
            1.0
        } else {
            -1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_of_splitmix64() {
        // The published test vector for seed 1234567 (first three outputs).
        let mut g = SplitMix64::new(1234567);
        assert_eq!(g.next_u64(), 6457827717110365317);
        assert_eq!(g.next_u64(), 3203168211198807973);
        assert_eq!(g.next_u64(), 9817491932198370423);
    }

    #[test]
    fn unit_draws_are_in_range_and_uniform() {
        let mut g = SplitMix64::keyed(7, 3);
        let n = 100_000;
        let (mut sum, mut lo, mut hi) = (0.0, 1.0f64, 0.0f64);
        for _ in 0..n {
            let x = g.next_f64();
            sum += x;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.005 && lo >= 0.0 && hi < 1.0);
        let y = g.open_f64();
        assert!(y > 0.0 && y < 1.0);
        let l = g.log_uniform(1.0, 1e6);
        assert!((1.0..1e6).contains(&l));
    }
}
