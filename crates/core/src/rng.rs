//! The random streams of the sensors and the atmosphere: `rand_chacha`'s `ChaCha8Rng` seeded from
//! the mission seed and a stream id, with its keystream generated here.
//!
//! Why: the dev profile (where tests and `vskye-viz bench` run) optimises
//! this crate but not `rand_chacha`, whose block function then costs
//! ≈ 0.9 µs per `u64` — four times the whole flight's physics per control
//! period. Raising `rand_chacha`'s opt-level would rebuild `rand` and the
//! `rerun` crates that use it. The ChaCha block function is a few lines;
//! written here it compiles with this crate, and a test checks that the
//! stream is `ChaCha8Rng`'s, word for word (seeding, stream, buffering
//! of 4 blocks, `next_u32`/`next_u64` across block boundaries).

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Words per ChaCha block and blocks per refill (as `rand_chacha`).
const BLOCK: usize = 16;
const BUF: usize = 4 * BLOCK;
/// "expand 32-byte k".
const SIGMA: [u32; 4] = [0x6170_7865, 0x3320_646e, 0x7962_2d32, 0x6b20_6574];

/// `ChaCha8Rng::seed_from_u64(seed)` with `set_stream(stream)`.
#[derive(Debug, Clone)]
pub struct StreamRng {
    key: [u32; 8],
    /// Block counter of the next refill.
    counter: u64,
    nonce: u64,
    buf: [u32; BUF],
    index: usize,
}

#[inline(always)]
fn quarter(x: &mut [u32; 16], a: usize, b: usize, c: usize, d: usize) {
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(16);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(12);
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(8);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(7);
}

impl StreamRng {
    /// Stream `stream` of the generator seeded with `seed`: streams of one
    /// seed are independent, so a consumer's draws never shift another's.
    pub fn new(seed: u64, stream: u64) -> Self {
        let seed = ChaCha8Rng::seed_from_u64(seed).get_seed();
        let mut key = [0u32; 8];
        for (k, w) in key.iter_mut().zip(seed.chunks_exact(4)) {
            *k = u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
        }
        Self {
            key,
            counter: 0,
            nonce: stream,
            buf: [0; BUF],
            index: BUF,
        }
    }

    /// Four blocks, counters `counter .. counter + 3`.
    fn refill(&mut self) {
        for blk in 0..4 {
            let ctr = self.counter.wrapping_add(blk as u64);
            let s: [u32; 16] = [
                SIGMA[0],
                SIGMA[1],
                SIGMA[2],
                SIGMA[3],
                self.key[0],
                self.key[1],
                self.key[2],
                self.key[3],
                self.key[4],
                self.key[5],
                self.key[6],
                self.key[7],
                ctr as u32,
                (ctr >> 32) as u32,
                self.nonce as u32,
                (self.nonce >> 32) as u32,
            ];
            let mut x = s;
            for _ in 0..4 {
                quarter(&mut x, 0, 4, 8, 12);
                quarter(&mut x, 1, 5, 9, 13);
                quarter(&mut x, 2, 6, 10, 14);
                quarter(&mut x, 3, 7, 11, 15);
                quarter(&mut x, 0, 5, 10, 15);
                quarter(&mut x, 1, 6, 11, 12);
                quarter(&mut x, 2, 7, 8, 13);
                quarter(&mut x, 3, 4, 9, 14);
            }
            let out = &mut self.buf[blk * BLOCK..(blk + 1) * BLOCK];
            for ((o, xi), si) in out.iter_mut().zip(x).zip(s) {
                *o = xi.wrapping_add(si);
            }
        }
        self.counter = self.counter.wrapping_add(4);
    }
}

impl RngCore for StreamRng {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        if self.index >= BUF {
            self.refill();
            self.index = 0;
        }
        let v = self.buf[self.index];
        self.index += 1;
        v
    }

    /// As `rand_core::block::BlockRng::next_u64`: low word first, a word
    /// left at the end of the buffer is the low half.
    #[inline]
    fn next_u64(&mut self) -> u64 {
        let i = self.index;
        if i < BUF - 1 {
            self.index += 2;
            (u64::from(self.buf[i + 1]) << 32) | u64::from(self.buf[i])
        } else if i >= BUF {
            self.refill();
            self.index = 2;
            (u64::from(self.buf[1]) << 32) | u64::from(self.buf[0])
        } else {
            let lo = u64::from(self.buf[BUF - 1]);
            self.refill();
            self.index = 1;
            (u64::from(self.buf[0]) << 32) | lo
        }
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(4) {
            let w = self.next_u32().to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_chacha8rngs() {
        for (seed, stream) in [(0u64, 0u64), (1, 0x5345_4E53_0001), (u64::MAX, 77)] {
            let mut ours = StreamRng::new(seed, stream);
            let mut theirs = ChaCha8Rng::seed_from_u64(seed);
            theirs.set_stream(stream);
            // Mixed widths, so that u64 reads straddle refills both ways.
            for i in 0..2000 {
                if i % 7 == 3 {
                    assert_eq!(ours.next_u32(), theirs.next_u32(), "seed {seed}, draw {i}");
                } else {
                    assert_eq!(ours.next_u64(), theirs.next_u64(), "seed {seed}, draw {i}");
                }
            }
        }
    }
}
