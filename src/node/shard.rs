//! Splitting obstacles between instances: with `shard_count` = N and `shard_index` = i, an
//! instance handles obstacle `id` iff `stable_hash(id) % N == i`. Every instance computes the
//! same hash from the id alone, so N instances with the indices 0…N−1 handle every obstacle
//! exactly once, with no coordinator; DDS carries the inputs to all of them.
//!
//! [`stable_hash`] is part of the node's interface (instances of different versions, on
//! different platforms, must agree): FNV-1a (64 bit) of the id's UTF-8 bytes, then the
//! splitmix64 finalizer. Without the finalizer FNV-1a modulo a power of two depends only on the
//! low bits of the bytes (modulo 2 it is the parity of the count of odd bytes), which splits
//! ids such as `o1`…`o20` badly. Test vectors: `stable_hash("") = 0xf52a15e9a9b5e89b`,
//! `stable_hash("uav") = 0xa00e933cf9c7d235`, more in the tests below; changing them is a
//! breaking change.

/// FNV-1a (64 bit: offset basis `0xcbf29ce484222325`, prime `0x100000001b3`) of the UTF-8 bytes
/// of `id`, then the splitmix64 finalizer (`z ^= z >> 30; z *= 0xbf58476d1ce4e5b9;
/// z ^= z >> 27; z *= 0x94d049bb133111eb; z ^= z >> 31`, wrapping).
pub fn stable_hash(id: &str) -> u64 {
    let mut z = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Largest `shard_count`.
pub const MAX_SHARDS: u32 = 1024;

/// This instance's share of the obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Number of instances, 1…[`MAX_SHARDS`].
    pub count: u32,
    /// This instance's index, 0…count−1.
    pub index: u32,
}

impl Default for Shard {
    /// One instance handles everything.
    fn default() -> Self {
        Self { count: 1, index: 0 }
    }
}

impl Shard {
    /// Whether this instance handles obstacle `id`.
    pub fn owns(&self, id: &str) -> bool {
        stable_hash(id) % self.count.max(1) as u64 == self.index as u64
    }

    /// `i/N` for logs and diagnostics.
    pub fn label(&self) -> String {
        format!("{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_test_vectors() {
        // Pinned: instances of every version must agree (see the module docs).
        let vectors = [
            ("", 0xf52a_15e9_a9b5_e89b_u64),
            ("uav", 0xa00e_933c_f9c7_d235),
            ("s00", 0x6ec2_d8be_2433_6d7e),
            ("robot/a", 0xfda5_2967_6ecb_6e82),
            ("é", 0x2334_0361_7480_019e),
        ];
        for (id, want) in vectors {
            assert_eq!(stable_hash(id), want, "{id:?}: {:#018x}", stable_hash(id));
        }
    }

    #[test]
    fn every_id_belongs_to_exactly_one_shard() {
        for count in 1..=9u32 {
            let shards: Vec<Shard> = (0..count).map(|index| Shard { count, index }).collect();
            let mut per = vec![0usize; count as usize];
            for i in 0..5000 {
                let id = if i % 2 == 0 {
                    format!("o{i}")
                } else {
                    format!("robot_{}/pose_{i}", i % 7)
                };
                let owners: Vec<u32> = shards
                    .iter()
                    .filter(|s| s.owns(&id))
                    .map(|s| s.index)
                    .collect();
                assert_eq!(owners.len(), 1, "{id} with {count} shards: {owners:?}");
                per[owners[0] as usize] += 1;
            }
            // Balanced within ±15 % of the mean (a uniform hash gives ±3 % here).
            let mean = 5000.0 / count as f64;
            for &n in &per {
                assert!((n as f64 - mean).abs() < 0.15 * mean, "{count}: {per:?}");
            }
        }
        // Twenty short ids over two instances: neither gets them all.
        let zero = (0..20)
            .filter(|i| Shard { count: 2, index: 0 }.owns(&format!("s{i:02}")))
            .count();
        assert!((5..=15).contains(&zero), "{zero}");
        assert!(Shard::default().owns("anything"));
    }
}
