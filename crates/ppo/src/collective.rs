//! What data-parallel PPO needs from the processes it runs on: all-reduce sums and maxima,
//! a broadcast from rank 0 and an all-gather. [`Single`] is one process (every operation
//! is the identity); the trainer's MPI build implements the trait over an MPI
//! communicator. The update calls it only where the result would differ with more than one
//! rank, so a single process computes exactly what it did before the trait existed.

/// Collective operations over the ranks of one training run. Every rank must make the same
/// calls in the same order (as with MPI collectives).
pub trait Collective {
    /// This process's rank, 0-based.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Element-wise sum over ranks, in place, on every rank.
    fn sum_f32(&self, buf: &mut [f32]);
    /// Element-wise sum over ranks, in place, on every rank.
    fn sum_f64(&self, buf: &mut [f64]);
    /// Element-wise maximum over ranks, in place, on every rank.
    fn max_f64(&self, buf: &mut [f64]);
    /// Rank 0's `buf` on every rank (all ranks pass buffers of the same length).
    fn broadcast_f32(&self, buf: &mut [f32]);
    /// Rank 0's bytes on every rank (any length on ranks other than 0).
    fn broadcast_bytes(&self, buf: &mut Vec<u8>);
    /// Every rank's `value`, indexed by rank, on every rank.
    fn gather_u64(&self, value: u64) -> Vec<u64>;
    /// Ranks on this machine (this one included).
    fn local_ranks(&self) -> usize {
        1
    }
    /// Seconds spent in collectives and the bytes this rank handed to them since the last
    /// call (the payload: what crosses the network depends on MPI's algorithms).
    fn take_traffic(&self) -> (f64, u64) {
        (0.0, 0)
    }
}

impl dyn Collective + '_ {
    /// True when this process is one of several ranks.
    pub fn is_parallel(&self) -> bool {
        self.size() > 1
    }

    /// True on rank 0, the one that writes the run folder.
    pub fn is_root(&self) -> bool {
        self.rank() == 0
    }
}

/// One process: every collective is the identity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Single;

impl Collective for Single {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn sum_f32(&self, _buf: &mut [f32]) {}
    fn sum_f64(&self, _buf: &mut [f64]) {}
    fn max_f64(&self, _buf: &mut [f64]) {}
    fn broadcast_f32(&self, _buf: &mut [f32]) {}
    fn broadcast_bytes(&self, _buf: &mut Vec<u8>) {}
    fn gather_u64(&self, value: u64) -> Vec<u64> {
        vec![value]
    }
}

/// FNV-1a (64 bits), the ranks' fingerprint of their configuration and training state.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xCBF2_9CE4_8422_2325)
    }
}

impl Fnv1a {
    /// Hashes `bytes` into the state.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01B3);
        }
    }

    /// The hash so far.
    pub fn finish(self) -> u64 {
        self.0
    }

    /// The hash of `bytes`.
    pub fn of(bytes: &[u8]) -> u64 {
        let mut h = Self::default();
        h.write(bytes);
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::Fnv1a;

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        // FNV-1a 64 of "" is the offset basis; of "a" 0xaf63dc4c8601ec8c and of "foobar"
        // 0x85944171f73967e8 (the FNV reference's published test vectors).
        assert_eq!(Fnv1a::of(b""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(Fnv1a::of(b"a"), 0xAF63_DC4C_8601_EC8C);
        assert_eq!(Fnv1a::of(b"foobar"), 0x8594_4171_F739_67E8);
    }
}
