//! Counter-based deterministic random numbers: the same (seed, stream, counters) give the same value
//! on every machine and in any evaluation order.

/// SplitMix64 finaliser: a strong 64-bit mixing function.
#[inline]
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of several 64-bit words.
#[inline]
pub fn hash(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(0x1234_5678_9ABC_DEF0u64, |h, &w| mix(h ^ w))
}

/// A random stream keyed by (seed, stream, a, b); `next` counts on from there.
#[derive(Clone, Copy, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A stream for the given key words.
    pub fn new(words: &[u64]) -> Self {
        Rng { state: hash(words) }
    }

    /// A stream for element `idx` of stream `stream` under a precomputed `key` (one hash).
    #[inline]
    pub fn keyed(key: u64, idx: u64, stream: u64) -> Self {
        Rng {
            state: mix(key
                ^ idx.wrapping_mul(0xD1B5_4A32_D192_ED03)
                ^ stream.wrapping_mul(0xABC9_8388_FB8F_AC03)),
        }
    }

    /// Two independent standard normal samples (Marsaglia's polar method: no trigonometry).
    #[inline]
    pub fn normal_pair(&mut self) -> (f64, f64) {
        loop {
            let x = 2.0 * self.uniform() - 1.0;
            let y = 2.0 * self.uniform() - 1.0;
            let s = x * x + y * y;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                return (x * f, y * f);
            }
        }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.state)
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal sample.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        self.normal_pair().0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_has_unit_variance_and_zero_mean() {
        let mut r = Rng::new(&[7, 1]);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn same_key_same_stream() {
        let a: Vec<u64> = {
            let mut r = Rng::new(&[1, 2, 3]);
            (0..5).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = Rng::new(&[1, 2, 3]);
            (0..5).map(|_| r.next_u64()).collect()
        };
        let c: Vec<u64> = {
            let mut r = Rng::new(&[1, 2, 4]);
            (0..5).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
