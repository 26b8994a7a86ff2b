//! Hand-made PNG files for the bad-input corpus: any colour type and bit depth, any declared
//! size (whatever the pixel data), so broken and hostile images can be built exactly.

/// CRC-32 (ISO 3309, as PNG uses it).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// zlib stream of `data` in stored (uncompressed) blocks.
fn zlib_stored(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let chunks: Vec<&[u8]> = if data.is_empty() {
        vec![&[]]
    } else {
        data.chunks(65_535).collect()
    };
    for (i, c) in chunks.iter().enumerate() {
        out.push(u8::from(i + 1 == chunks.len()));
        let len = c.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(c);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in data {
        a = (a + u32::from(x)) % 65_521;
        b = (b + a) % 65_521;
    }
    out.extend_from_slice(&((b << 16) | a).to_be_bytes());
    out
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
}

/// A PNG declaring `width × height` with `color_type` (0 grey, 2 RGB, 3 palette, 4 grey+alpha,
/// 6 RGBA) and `bit_depth`, holding `pixels` (row bytes without filter bytes, for the declared
/// size) and an optional palette (`PLTE`, RGB triples).
#[must_use]
pub fn png(
    width: u32,
    height: u32,
    color_type: u8,
    bit_depth: u8,
    pixels: &[u8],
    palette: Option<&[u8]>,
) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[bit_depth, color_type, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    if let Some(p) = palette {
        chunk(&mut out, b"PLTE", p);
    }
    let channels = match color_type {
        2 => 3,
        4 => 2,
        6 => 4,
        _ => 1,
    };
    let row = (width as usize * channels * bit_depth as usize).div_ceil(8);
    let mut raw = Vec::new();
    if row > 0 {
        for r in pixels.chunks(row) {
            raw.push(0); // filter: none
            raw.extend_from_slice(r);
        }
    }
    chunk(&mut out, b"IDAT", &zlib_stored(&raw));
    chunk(&mut out, b"IEND", &[]);
    out
}

/// A well-formed `w × h` PNG of the colour type and depth, with a gradient.
#[must_use]
pub fn gradient(w: u32, h: u32, color_type: u8, bit_depth: u8) -> Vec<u8> {
    let channels = match color_type {
        2 => 3,
        4 => 2,
        6 => 4,
        _ => 1,
    };
    let bytes_per = usize::from(bit_depth.max(8) / 8);
    let n = w as usize * h as usize * channels * bytes_per;
    let pixels: Vec<u8> = (0..n).map(|i| (i * 37 % 251) as u8).collect();
    let palette: Vec<u8> = (0..256)
        .flat_map(|i| [i as u8, (255 - i) as u8, 128])
        .collect();
    png(
        w,
        h,
        color_type,
        bit_depth,
        &pixels,
        (color_type == 3).then_some(&palette[..]),
    )
}
