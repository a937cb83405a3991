//! LZF (liblzf) compression, as used by PCL's `binary_compressed` PCD encoding.

/// The most one byte of LZF input can expand to (a 2-byte back reference yields 264 bytes).
pub const MAX_RATIO: usize = 132;

/// Decompresses `input` into exactly `out_len` bytes.
///
/// # Errors
/// A back reference before the start of the output, a run past the end of either buffer, or an
/// output of another length than announced: all say the data is corrupt.
pub fn decompress(input: &[u8], out_len: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(out_len);
    let mut i = 0usize;
    while i < input.len() {
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            let n = ctrl + 1;
            if i + n > input.len() {
                return Err("literal run past the end of the compressed data".into());
            }
            if out.len() + n > out_len {
                return Err("decompressed data is longer than announced".into());
            }
            out.extend_from_slice(&input[i..i + n]);
            i += n;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                let b = *input.get(i).ok_or("truncated back reference")?;
                len += b as usize;
                i += 1;
            }
            len += 2;
            let lo = *input.get(i).ok_or("truncated back reference")? as usize;
            i += 1;
            let back = ((ctrl & 0x1f) << 8) + lo + 1;
            if back > out.len() {
                return Err("back reference before the start of the data".into());
            }
            if out.len() + len > out_len {
                return Err("decompressed data is longer than announced".into());
            }
            let start = out.len() - back;
            for k in 0..len {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != out_len {
        return Err(format!(
            "decompressed {} bytes, header announced {out_len}",
            out.len()
        ));
    }
    Ok(out)
}

/// Compresses `input` with LZF (hash of the next three bytes, offsets up to 8191, runs up to 264).
pub fn compress(input: &[u8]) -> Vec<u8> {
    const HLOG: usize = 14;
    const MAX_OFF: usize = 1 << 13;
    const MAX_REF: usize = (1 << 8) + (1 << 3);
    let mut table = vec![usize::MAX; 1 << HLOG];
    let mut out = Vec::with_capacity(input.len() / 2 + 16);
    let mut lit: Vec<u8> = Vec::with_capacity(32);
    let flush = |out: &mut Vec<u8>, lit: &mut Vec<u8>| {
        if !lit.is_empty() {
            out.push((lit.len() - 1) as u8);
            out.extend_from_slice(lit);
            lit.clear();
        }
    };
    let hash = |p: usize| -> usize {
        let v = ((input[p] as u32) << 16) | ((input[p + 1] as u32) << 8) | input[p + 2] as u32;
        ((v.wrapping_mul(2654435761)) >> (32 - HLOG as u32)) as usize
    };
    let mut ip = 0usize;
    while ip < input.len() {
        if ip + 2 < input.len() {
            let h = hash(ip);
            let r = table[h];
            table[h] = ip;
            if r != usize::MAX && ip - r <= MAX_OFF && input[r..r + 3] == input[ip..ip + 3] {
                let max_len = (input.len() - ip).min(MAX_REF);
                let mut len = 3;
                while len < max_len && input[r + len] == input[ip + len] {
                    len += 1;
                }
                flush(&mut out, &mut lit);
                let off = ip - r - 1;
                let l = len - 2;
                if l < 7 {
                    out.push(((l << 5) | (off >> 8)) as u8);
                } else {
                    out.push(((7 << 5) | (off >> 8)) as u8);
                    out.push((l - 7) as u8);
                }
                out.push((off & 0xff) as u8);
                ip += len;
                continue;
            }
        }
        lit.push(input[ip]);
        if lit.len() == 32 {
            flush(&mut out, &mut lit);
        }
        ip += 1;
    }
    flush(&mut out, &mut lit);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_repetitive_and_random() {
        let mut data: Vec<u8> = (0..5000u32).map(|i| (i % 17) as u8).collect();
        let mut x = 12345u32;
        for _ in 0..3000 {
            x = x.wrapping_mul(1664525).wrapping_add(1013904223);
            data.push((x >> 24) as u8);
        }
        let c = compress(&data);
        assert!(c.len() < data.len());
        assert_eq!(decompress(&c, data.len()).unwrap(), data);
    }

    #[test]
    fn corrupt_back_reference_is_an_error() {
        assert!(decompress(&[0xe0, 0x05, 0x10], 20).is_err());
        assert!(decompress(&[0x05, 1, 2], 6).is_err());
    }
}
