//! Minimal `.npz` writing and reading: an uncompressed ("stored") zip of `.npy` version 1.0
//! arrays. Timestamps are fixed (1980-01-01 00:00) and entries keep their insertion order, so
//! the same arrays always give the same bytes.

use super::SensingError;

/// One array: numpy dtype string (`<f4`, `<u2`, ...), shape, and little-endian C-order bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// numpy `descr`, for example `<f4`.
    pub descr: String,
    /// Dimensions; empty for a scalar.
    pub shape: Vec<usize>,
    /// Raw element bytes, little-endian, C order.
    pub data: Vec<u8>,
}

macro_rules! typed_array {
    ($from:ident, $to:ident, $t:ty, $descr:literal) => {
        /// An array of this element type from values and shape.
        pub fn $from(shape: &[usize], values: &[$t]) -> NpyArray {
            NpyArray {
                descr: $descr.into(),
                shape: shape.to_vec(),
                data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            }
        }

        /// The values, if the dtype matches.
        // One-byte types make the length check `% 1`; it is the same macro for every width.
        #[allow(clippy::modulo_one)]
        pub fn $to(&self) -> Option<Vec<$t>> {
            const N: usize = std::mem::size_of::<$t>();
            (self.descr == $descr && self.data.len() % N == 0)
                .then(|| self.data.chunks_exact(N).map(|c| <$t>::from_le_bytes(c.try_into().unwrap())).collect())
        }
    };
}

impl NpyArray {
    typed_array!(from_f32, to_f32, f32, "<f4");
    typed_array!(from_f64, to_f64, f64, "<f8");
    typed_array!(from_u16, to_u16, u16, "<u2");
    typed_array!(from_i16, to_i16, i16, "<i2");
    typed_array!(from_i64, to_i64, i64, "<i8");
    typed_array!(from_u8, to_u8, u8, "|u1");
    typed_array!(from_u64, to_u64, u64, "<u8");

    /// A numpy unicode scalar (`<U{n}`, UTF-32): strings load with `allow_pickle=False`.
    // Infallible and returning an array, so not `FromStr`.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> NpyArray {
        Self::from_strs(&[], &[text])
    }

    /// A numpy unicode array of `shape`, padded to its longest string.
    pub fn from_strs(shape: &[usize], texts: &[&str]) -> NpyArray {
        let n = texts.iter().map(|t| t.chars().count()).max().unwrap_or(0).max(1);
        let mut data = Vec::with_capacity(texts.len() * n * 4);
        for t in texts {
            let len = t.chars().count();
            data.extend(t.chars().chain(std::iter::repeat_n('\0', n - len)).flat_map(|c| (c as u32).to_le_bytes()));
        }
        NpyArray { descr: format!("<U{n}"), shape: shape.to_vec(), data }
    }

    /// The text of a numpy unicode scalar (`<U{n}`), trailing padding removed; `None` for any
    /// other array or for code points that are not characters.
    pub fn to_str(&self) -> Option<String> {
        if !(self.descr.starts_with("<U") && self.shape.is_empty() && self.data.len().is_multiple_of(4)) {
            return None;
        }
        let chars: Option<String> =
            self.data.chunks_exact(4).map(|c| char::from_u32(u32::from_le_bytes(c.try_into().unwrap()))).collect();
        chars.map(|t| t.trim_end_matches('\0').to_string())
    }

    /// The `.npy` file bytes (format 1.0, header padded to 64 bytes like numpy's).
    pub fn to_npy(&self) -> Vec<u8> {
        let shape = match self.shape.len() {
            0 => "()".to_string(),
            1 => format!("({},)", self.shape[0]),
            _ => format!("({})", self.shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
        };
        let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", self.descr, shape);
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((header.len() as u16).to_le_bytes());
        out.extend(header.as_bytes());
        out.extend(&self.data);
        out
    }

    /// Parses `.npy` bytes (format 1.x or 2.x, C order, little-endian or single-byte dtypes).
    ///
    /// The shape must describe exactly the data that follows the header (its product times the
    /// dtype's item size, without overflow), so no caller sizes anything by a shape it was not
    /// given the bytes for; object arrays (`|O`, pickled Python objects) are refused.
    pub fn from_npy(bytes: &[u8]) -> Result<NpyArray, String> {
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return Err("not an npy array (bad magic)".into());
        }
        let (len, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, 12),
            v => return Err(format!("npy version {v} not supported")),
        };
        let header = std::str::from_utf8(bytes.get(start..start + len).ok_or("truncated npy header")?)
            .map_err(|_| "npy header is not text")?;
        let field = |key: &str| -> Result<&str, String> {
            let at = header.find(&format!("'{key}':")).ok_or(format!("npy header lacks '{key}'"))? + key.len() + 3;
            Ok(header[at..].trim_start())
        };
        let descr = field("descr")?.trim_start_matches('\'').split('\'').next().unwrap_or_default().to_string();
        if field("fortran_order")?.starts_with("True") {
            return Err("Fortran-order arrays are not supported".into());
        }
        let shape_text = field("shape")?;
        let inner = shape_text.trim_start_matches('(').split(')').next().unwrap_or_default();
        let shape = inner
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<usize>().map_err(|_| format!("bad npy shape entry {s:?}")))
            .collect::<Result<Vec<_>, _>>()?;
        let data = &bytes[start + len..];
        let item = item_size(&descr)?;
        let need = shape.iter().try_fold(item, |n, &d| n.checked_mul(d));
        if need != Some(data.len()) {
            let need = need.map_or("more than 2^64".to_string(), |n| n.to_string());
            return Err(format!("shape {shape:?} of {descr} needs {need} bytes of data, the array has {}", data.len()));
        }
        Ok(NpyArray { descr, shape, data: data.to_vec() })
    }
}

/// Bytes per element of a numpy `descr` such as `<f4`, `|u1` or `<U7` (UTF-32: 4 per character).
fn item_size(descr: &str) -> Result<usize, String> {
    let shown = crate::io::quote_short(descr);
    let mut chars = descr.chars();
    if !matches!(chars.next(), Some('<' | '>' | '|' | '=')) {
        return Err(format!("dtype {shown} is not a numpy scalar type"));
    }
    let kind = chars.next();
    if kind == Some('O') {
        return Err(format!("dtype {shown} holds pickled Python objects, which are never read"));
    }
    let n: usize = chars.as_str().parse().map_err(|_| format!("dtype {shown} is not a numpy scalar type"))?;
    match kind {
        Some('U') => n.checked_mul(4).ok_or_else(|| format!("dtype {shown} is too wide")),
        Some('b' | 'i' | 'u' | 'f' | 'c' | 'S') if n > 0 => Ok(n),
        _ => Err(format!("dtype {shown} is not a numpy scalar type")),
    }
}

/// CRC-32 (IEEE, as zip uses).
fn crc32(bytes: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        std::array::from_fn(|i| (0..8).fold(i as u32, |c, _| if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 }))
    });
    !bytes.iter().fold(!0u32, |c, &b| table[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8))
}

/// 1980-01-01 in MS-DOS date format: the earliest zip date, used for every entry.
const DOS_DATE: u16 = (1 << 5) | 1;

/// The `.npz` bytes of named arrays (each stored as `name.npy`), in the given order.
pub fn npz_bytes(arrays: &[(&str, NpyArray)]) -> Result<Vec<u8>, SensingError> {
    let too_big = |what: &str| SensingError::Npz {
        path: "<memory>".into(),
        reason: format!("{what} exceeds 4 GiB (zip64 is not written)"),
    };
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, array) in arrays {
        let file = format!("{name}.npy");
        let data = array.to_npy();
        let size = u32::try_from(data.len()).map_err(|_| too_big(&file))?;
        let offset = u32::try_from(out.len()).map_err(|_| too_big("archive"))?;
        let crc = crc32(&data);
        let common = |v: &mut Vec<u8>| {
            v.extend(20u16.to_le_bytes()); // version needed: 2.0
            v.extend(0u16.to_le_bytes()); // flags
            v.extend(0u16.to_le_bytes()); // method: stored
            v.extend(0u16.to_le_bytes()); // time 00:00
            v.extend(DOS_DATE.to_le_bytes());
            v.extend(crc.to_le_bytes());
            v.extend(size.to_le_bytes());
            v.extend(size.to_le_bytes());
            v.extend((file.len() as u16).to_le_bytes());
            v.extend(0u16.to_le_bytes()); // extra length
        };
        out.extend(0x0403_4b50u32.to_le_bytes());
        common(&mut out);
        out.extend(file.as_bytes());
        out.extend(&data);
        central.extend(0x0201_4b50u32.to_le_bytes());
        central.extend(20u16.to_le_bytes()); // made by: 2.0, MS-DOS
        common(&mut central);
        central.extend([0u8; 10]); // comment length, disk, internal and external attributes
        central.extend(offset.to_le_bytes());
        central.extend(file.as_bytes());
    }
    let cd_offset = u32::try_from(out.len()).map_err(|_| too_big("archive"))?;
    let n = arrays.len() as u16;
    out.extend(&central);
    out.extend(0x0605_4b50u32.to_le_bytes());
    out.extend([0u8; 4]);
    out.extend(n.to_le_bytes());
    out.extend(n.to_le_bytes());
    out.extend((central.len() as u32).to_le_bytes());
    out.extend(cd_offset.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    Ok(out)
}

/// The arrays of `.npz` bytes (stored entries only, as numpy's `savez` writes), by name without
/// `.npy`, in archive order.
///
/// The entries together hold at most the archive's size: entries that overlap (a zip bomb of
/// 65,535 entries pointing at the same bytes) cannot make the arrays outgrow the file.
pub fn parse_npz(bytes: &[u8]) -> Result<Vec<(String, NpyArray)>, String> {
    let u16_at = |i: usize| bytes.get(i..i + 2).map(|b| u16::from_le_bytes([b[0], b[1]])).ok_or("truncated zip");
    let u32_at =
        |i: usize| bytes.get(i..i + 4).map(|b| u32::from_le_bytes(b.try_into().unwrap())).ok_or("truncated zip");
    let eocd = (0..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| bytes[i..].starts_with(&0x0605_4b50u32.to_le_bytes()))
        .ok_or("no zip end record")?;
    let count = u16_at(eocd + 10)? as usize;
    let mut at = u32_at(eocd + 16)? as usize;
    let mut arrays = Vec::with_capacity(count);
    let mut total = 0usize;
    for _ in 0..count {
        if u32_at(at)? != 0x0201_4b50 {
            return Err("bad zip central directory".into());
        }
        let method = u16_at(at + 10)?;
        let size = u32_at(at + 20)? as usize;
        let (name_len, extra_len, comment_len) =
            (u16_at(at + 28)? as usize, u16_at(at + 30)? as usize, u16_at(at + 32)? as usize);
        let local = u32_at(at + 42)? as usize;
        let name = String::from_utf8_lossy(bytes.get(at + 46..at + 46 + name_len).ok_or("truncated zip")?).into_owned();
        if method != 0 {
            let shown = crate::io::quote_short(&name);
            return Err(format!("entry {shown} is compressed (method {method}); only stored entries are read"));
        }
        if size == u32::MAX as usize {
            let shown = crate::io::quote_short(&name);
            return Err(format!("entry {shown} uses zip64 sizes, which are not read"));
        }
        let shown = crate::io::quote_short(&name);
        total += size;
        if total > bytes.len() {
            return Err(format!(
                "entry {shown} makes the entries' sizes add up to more than the file's {} bytes",
                bytes.len()
            ));
        }
        if u32_at(local)? != 0x0403_4b50 {
            return Err(format!("entry {shown} has no local zip header at byte {local}"));
        }
        let data_at = local + 30 + u16_at(local + 26)? as usize + u16_at(local + 28)? as usize;
        let data = bytes.get(data_at..data_at + size).ok_or_else(|| format!("entry {shown} is truncated"))?;
        let array = NpyArray::from_npy(data).map_err(|e| format!("entry {shown}: {e}"))?;
        arrays.push((name.trim_end_matches(".npy").to_string(), array));
        at += 46 + name_len + extra_len + comment_len;
    }
    Ok(arrays)
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn crc_and_npy_header_match_the_formats() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        let a = NpyArray::from_f32(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let npy = a.to_npy();
        assert_eq!((npy.len() - 24) % 64, 0, "header must pad to 64 bytes");
        assert!(
            std::str::from_utf8(&npy[10..74])
                .unwrap()
                .starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }")
        );
        assert_eq!(NpyArray::from_npy(&npy).unwrap(), a);
        let s = NpyArray::from_i64(&[], &[7]);
        assert_eq!(NpyArray::from_npy(&s.to_npy()).unwrap().shape, Vec::<usize>::new());
    }

    fn one(name: &str, a: &NpyArray) -> Vec<u8> {
        npz_bytes(&[(name, a.clone())]).unwrap()
    }

    #[test]
    fn regress_npy_shape_must_match_the_data() {
        let mut a = NpyArray::from_f32(&[2], &[1.0, 2.0]);
        a.shape = vec![1 << 40, 1 << 40];
        let e = parse_npz(&one("depth", &a)).unwrap_err();
        assert!(
            e.contains("depth") && e.contains("[1099511627776, 1099511627776]") && e.contains("more than 2^64"),
            "{e}"
        );
        a.shape = vec![3];
        let e = parse_npz(&one("depth", &a)).unwrap_err();
        assert!(e.contains("needs 12 bytes") && e.contains("has 8"), "{e}");
        let obj = NpyArray { descr: "|O".into(), shape: vec![1], data: vec![0; 8] };
        let e = parse_npz(&one("x", &obj)).unwrap_err();
        assert!(e.contains("\"x.npy\"") && e.contains("pickled"), "{e}");
        let odd = NpyArray { descr: "<V0".into(), shape: vec![], data: vec![] };
        assert!(parse_npz(&one("x", &odd)).unwrap_err().contains("not a numpy scalar type"));
        let s = NpyArray::from_strs(&[2], &["ab", "c"]);
        assert_eq!(parse_npz(&one("s", &s)).unwrap()[0].1, s);
    }

    #[test]
    fn regress_npz_entries_cannot_outgrow_the_file() {
        let b = one("a", &NpyArray::from_u8(&[1000], &[7; 1000]));
        // The same central record three times: three entries over the one stored array.
        let cd = b.windows(4).position(|w| w == 0x0201_4b50u32.to_le_bytes()).unwrap();
        let eocd = b.len() - 22;
        let record = &b[cd..eocd];
        let mut bomb = b[..cd].to_vec();
        (0..3).for_each(|_| bomb.extend(record));
        let mut end = b[eocd..].to_vec();
        end[8..10].copy_from_slice(&3u16.to_le_bytes());
        end[10..12].copy_from_slice(&3u16.to_le_bytes());
        end[12..16].copy_from_slice(&(3 * record.len() as u32).to_le_bytes());
        bomb.extend(end);
        let e = parse_npz(&bomb).unwrap_err();
        assert!(e.contains("\"a.npy\"") && e.contains("more than the file's"), "{e}");
        for cut in [10, b.len() / 2, b.len() - 5] {
            assert!(parse_npz(&b[..cut]).is_err(), "truncated at {cut}");
        }
        assert!(parse_npz(b"not a zip at all").unwrap_err().contains("no zip end record"));
    }
}
