//! MCAP files as `replay` and `convert` read them: `bag::read_mcap_bytes` (record framing, chunk
//! decompression with its caps, the `mcap` crate's record parsers), then `bag::extract_poses`
//! (channel schemas, CDR decoding of every pose message).
//!
//! Properties: no panic; every message names a channel that exists; the messages kept are no
//! larger in total than the caps allow; every extracted pose is finite; notes and warnings stay
//! few and short.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obstacle_forecaster::bag::{extract_poses, read_mcap_bytes, Bag, PoseFilter};

fuzz_target!(|data: &[u8]| {
    let c = read_mcap_bytes(data);
    for m in &c.messages {
        assert!(m.channel < c.channels.len(), "channel {}", m.channel);
    }
    let kept: usize = c.messages.iter().map(|m| m.data.len()).sum();
    assert!(
        kept <= 256 * data.len().max(1 << 12),
        "{kept} bytes from {}",
        data.len()
    );
    for w in &c.warnings {
        assert!(w.len() < 4096, "warning of {} bytes", w.len());
    }
    let bag = Bag {
        profile: c.profile,
        library: c.library,
        channels: c.channels,
        messages: c.messages,
        metadata_records: c.metadata_records,
        warnings: c.warnings,
        truncated: c.truncated,
        ..Default::default()
    };
    let ex = extract_poses(&bag, &PoseFilter::default());
    for r in &ex.records {
        assert!(
            r.sample.t.is_finite() && r.sample.p.iter().all(|v| v.is_finite()),
            "{r:?}"
        );
    }
    for n in &ex.notes {
        assert!(n.len() < 4096, "note of {} bytes", n.len());
    }
});
