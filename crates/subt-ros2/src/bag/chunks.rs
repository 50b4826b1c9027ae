//! A structural check of an MCAP file's uncompressed chunks before the `mcap` crate reads them.
//!
//! `mcap` 0.26's `LinearReader` subtracts each inner record's length from what is left of an
//! uncompressed chunk without checking that it fits (`sans_io/linear_reader.rs`, the
//! `ChunkRecord` state): a record that overruns its chunk underflows the counter (a panic with
//! overflow checks, a reader lost in the rest of the file without them). Found by the `mcap`
//! fuzz target. Compressed chunks are checked by the crate itself (their inner records are
//! read from the decompressed bytes, with bounds).
//!
//! Record layout (mcap.dev/spec): `opcode: u8, length: u64 LE, body`; a Chunk (opcode 0x06) body
//! is `message_start_time: u64, message_end_time: u64, uncompressed_size: u64,
//! uncompressed_crc: u32, compression: string (u32 length + bytes), records: u64 length +
//! bytes`. Anything this walk cannot parse is left to the crate, which reports it.

const MAGIC_LEN: usize = 8;
const OPCODE_LEN: usize = 9;
const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

/// Walks the inner records of the chunk at byte `at` whose body (as far as the file holds it)
/// is `chunk`: every record must end within the chunk's claimed records length. A body cut
/// short by the end of the file is walked as far as it goes (the crate reads that far before
/// it finds the end). Compressed or unparsable chunks are left to the crate.
fn check_chunk(chunk: &[u8], at: usize) -> anyhow::Result<()> {
    let Some(compression_len) = u32_at(chunk, 28) else {
        return Ok(());
    };
    if compression_len != 0 {
        return Ok(());
    }
    let Some(records_len) = u64_at(chunk, 32) else {
        return Ok(());
    };
    let records = chunk.get(40..).unwrap_or(&[]);
    let mut inner = 0u64;
    while inner < records_len {
        let rest = records_len - inner;
        anyhow::ensure!(
            rest >= OPCODE_LEN as u64,
            "the chunk at byte {at} ends {rest} byte(s) into a record header (an inner record \
             needs {OPCODE_LEN})"
        );
        let Some(i) = usize::try_from(inner).ok().filter(|&i| i < records.len()) else {
            return Ok(()); // past the end of the file: the crate's error
        };
        let Some(inner_len) = u64_at(records, i + 1) else {
            return Ok(());
        };
        let need = inner_len.saturating_add(OPCODE_LEN as u64);
        anyhow::ensure!(
            need <= rest,
            "the chunk at byte {at}: its record of opcode {:#04x} at byte {inner} of the \
             chunk's records is {need} bytes long, only {rest} are left",
            records[i]
        );
        inner += need;
    }
    Ok(())
}

/// Every inner record of every uncompressed chunk of `bytes` fits in its chunk; the error
/// names the chunk's offset and the record that overruns it.
pub(crate) fn check_uncompressed_chunks(bytes: &[u8]) -> anyhow::Result<()> {
    let mut at = MAGIC_LEN;
    while let (Some(&opcode), Some(len)) = (bytes.get(at), u64_at(bytes, at + 1)) {
        let body_at = at + OPCODE_LEN;
        let body_end = usize::try_from(len)
            .ok()
            .and_then(|len| body_at.checked_add(len))
            .filter(|&end| end <= bytes.len());
        let body = &bytes[body_at.min(bytes.len())..body_end.unwrap_or(bytes.len())];
        if opcode == OP_CHUNK {
            check_chunk(body, at)?;
        }
        match body_end {
            Some(end) if opcode != OP_FOOTER => at = end,
            _ => break, // the footer, or a record cut by the end of the file
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::io::Cursor;

    /// A one-message MCAP with an uncompressed chunk, and the byte offset of that chunk.
    fn uncompressed_bag() -> (Vec<u8>, usize) {
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(Cursor::new(Vec::new()))
            .unwrap();
        let schema = w.add_schema("std_msgs/msg/Empty", "ros2msg", b"").unwrap();
        let channel = w.add_channel(schema, "/scan", "cdr", &BTreeMap::new()).unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        };
        w.write_to_known_channel(&header, &[0, 1, 0, 0, 7, 7, 7, 7])
            .unwrap();
        w.finish().unwrap();
        let bytes = w.into_inner().into_inner();
        let mut at = MAGIC_LEN;
        while bytes[at] != OP_CHUNK {
            at += OPCODE_LEN + u64_at(&bytes, at + 1).unwrap() as usize;
        }
        (bytes, at)
    }

    /// Offset of the records' length field of the chunk at `chunk_at` (its records follow).
    fn records_len_at(bytes: &[u8], chunk_at: usize) -> usize {
        let body = chunk_at + OPCODE_LEN;
        body + 32 + u32_at(bytes, body + 28).unwrap() as usize
    }

    /// Offset of the first inner record's length field of the chunk at `chunk_at`.
    fn first_inner_len_at(bytes: &[u8], chunk_at: usize) -> usize {
        records_len_at(bytes, chunk_at) + 8 + 1
    }

    /// Offset of the last inner record's length field of the chunk at `chunk_at`.
    fn last_inner_len_at(bytes: &[u8], chunk_at: usize) -> usize {
        let len_at = records_len_at(bytes, chunk_at);
        let records_end = len_at + 8 + u64_at(bytes, len_at).unwrap() as usize;
        let mut at = len_at + 8;
        loop {
            let next = at + OPCODE_LEN + u64_at(bytes, at + 1).unwrap() as usize;
            if next >= records_end {
                return at + 1;
            }
            at = next;
        }
    }

    #[test]
    fn a_written_bag_passes() {
        let (bytes, _) = uncompressed_bag();
        check_uncompressed_chunks(&bytes).unwrap();
        assert!(mcap::MessageStream::new(&bytes).unwrap().all(|m| m.is_ok()));
    }

    #[test]
    fn an_inner_record_overrunning_its_chunk_is_an_error() {
        let (mut bytes, chunk_at) = uncompressed_bag();
        let len_at = first_inner_len_at(&bytes, chunk_at);
        let len = u64_at(&bytes, len_at).unwrap();
        bytes[len_at..len_at + 8].copy_from_slice(&(len + 5000).to_le_bytes());
        let err = check_uncompressed_chunks(&bytes).unwrap_err().to_string();
        assert!(err.contains(&format!("the chunk at byte {chunk_at}")), "{err}");
        assert!(err.contains("only"), "{err}");
    }

    /// The `mcap` fuzz target's crash (an inner record overrunning an uncompressed chunk
    /// underflowed the crate's counter) is an error of `read_scans` naming the chunk.
    #[test]
    fn read_scans_reports_the_overrun_instead_of_panicking() {
        let (mut bytes, chunk_at) = uncompressed_bag();
        let len_at = last_inner_len_at(&bytes, chunk_at);
        let len = u64_at(&bytes, len_at).unwrap();
        bytes[len_at..len_at + 8].copy_from_slice(&(len + 4).to_le_bytes());
        let path = std::env::temp_dir().join(format!("subt-chunk-overrun-{}.mcap", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let result = crate::bag::read_scans(&path, &crate::bag::ScanTopics::default());
        std::fs::remove_file(&path).ok();
        let err = format!("{:#}", result.unwrap_err());
        assert!(err.contains("is not a readable MCAP file"), "{err}");
        assert!(err.contains(&format!("the chunk at byte {chunk_at}")), "{err}");
    }

    /// The fuzz target's two crash inputs (kept as its seeds) are errors of this check.
    #[test]
    fn the_fuzzers_crash_inputs_are_errors() {
        let seeds = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/mcap");
        for (name, chunk_at) in [
            ("uncompressed_chunk_overrun.mcap", None),
            ("truncated_chunk_partial_header.mcap", Some(41)),
        ] {
            let bytes = std::fs::read(seeds.join(name)).unwrap();
            let err = check_uncompressed_chunks(&bytes).unwrap_err().to_string();
            if let Some(at) = chunk_at {
                assert!(
                    err.contains(&format!("the chunk at byte {at} ends 8 byte(s) into")),
                    "{name}: {err}"
                );
            }
        }
    }

    #[test]
    fn a_chunk_cut_inside_a_record_header_is_an_error() {
        let (mut bytes, chunk_at) = uncompressed_bag();
        // The records' length itself: 3 bytes more than the records hold, so the walk meets
        // 3 bytes of the next field (the chunk ends), not a whole header.
        let records_len_at = records_len_at(&bytes, chunk_at);
        let records_len = u64_at(&bytes, records_len_at).unwrap();
        let chunk_len = u64_at(&bytes, chunk_at + 1).unwrap();
        bytes[records_len_at..records_len_at + 8].copy_from_slice(&(records_len + 3).to_le_bytes());
        bytes[chunk_at + 1..chunk_at + 9].copy_from_slice(&(chunk_len + 3).to_le_bytes());
        let tail = chunk_at + OPCODE_LEN + chunk_len as usize;
        bytes.splice(tail..tail, [0u8; 3]);
        let err = check_uncompressed_chunks(&bytes).unwrap_err().to_string();
        assert!(err.contains("into a record header"), "{err}");
    }
}
