//! The checkpoint of a run: every number a run needs to continue from its last frame, bit
//! for bit, written beside the run file at every frame ([`super::Output`]).
//!
//! A checkpoint is a list of named entries — arrays of `f64` or `u64`, or text — filled by
//! the engine (grains, contact histories, neighbour list, fluid, counters). It is a small
//! binary file rather than NetCDF: it is no result (no units to give), it must hold every bit
//! of every `f64`, and it is replaced whole at every frame:
//!
//! ```text
//! "GRAINLAB-CHECKPOINT 2\n"
//! per entry: name length (u32), name (UTF-8), tag (u8: 0 f64, 1 u64, 2 text),
//!            count (u64: values, or bytes of text), the values (little-endian)
//! CRC-32 (IEEE 802.3) of everything before (u32, little-endian)
//! ```
//!
//! [`Checkpoint::write`] writes `PATH.tmp`, syncs it and renames it over `PATH`, so a run
//! killed at any moment leaves either the previous checkpoint or the new one, never half of
//! one; the checksum refuses a file damaged afterwards. It guards against damage, not
//! tampering, so a CRC does (every burst of up to 32 flipped bits, any other damage but
//! 1 in 2³²); format 1 carried a SHA-256, whose software implementation was 5.6 % of the
//! continuum's default run (a checkpoint at every frame). A format-1 checkpoint is refused
//! by name.
use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"GRAINLAB-CHECKPOINT 2\n";
/// The header of the checkpoints grainlab wrote before format 2.
const MAGIC_1: &[u8] = b"GRAINLAB-CHECKPOINT 1\n";
/// Bytes of the trailing checksum.
const CHECKSUM: usize = 4;

#[derive(Debug, Clone, PartialEq)]
enum Entry {
    F64(Vec<f64>),
    U64(Vec<u64>),
    Text(String),
}

impl Entry {
    fn tag(&self) -> u8 {
        match self {
            Entry::F64(_) => 0,
            Entry::U64(_) => 1,
            Entry::Text(_) => 2,
        }
    }
}

/// Named arrays and texts: the state of a run at one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Checkpoint {
    entries: Vec<(String, Entry)>,
    /// The file it was read from (for messages).
    origin: PathBuf,
}

/// An [`Error::Io`] of kind `InvalidData` about the checkpoint at `path`.
fn invalid(path: &Path, message: impl Into<String>) -> Error {
    Error::Io {
        path: path.display().to_string(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, message.into()),
    }
}

impl Checkpoint {
    /// An empty checkpoint.
    pub fn new() -> Checkpoint {
        Checkpoint::default()
    }

    /// Where the checkpoint of the run file `out` lives: `OUT.checkpoint` beside it.
    pub fn path_for(out: &Path) -> PathBuf {
        let mut name = out.as_os_str().to_owned();
        name.push(".checkpoint");
        PathBuf::from(name)
    }

    fn put(&mut self, name: &str, entry: Entry) {
        match self.entries.iter_mut().find(|(n, _)| n == name) {
            Some((_, e)) => *e = entry,
            None => self.entries.push((name.to_string(), entry)),
        }
    }

    /// Stores `values` as `name` (replacing an entry of that name).
    pub fn put_f64s(&mut self, name: &str, values: Vec<f64>) {
        self.put(name, Entry::F64(values));
    }

    /// Stores `values` as `name`.
    pub fn put_u64s(&mut self, name: &str, values: Vec<u64>) {
        self.put(name, Entry::U64(values));
    }

    /// Stores one `f64`.
    pub fn put_f64(&mut self, name: &str, value: f64) {
        self.put_f64s(name, vec![value]);
    }

    /// Stores one `u64`.
    pub fn put_u64(&mut self, name: &str, value: u64) {
        self.put_u64s(name, vec![value]);
    }

    /// Stores a text.
    pub fn put_text(&mut self, name: &str, text: &str) {
        self.put(name, Entry::Text(text.to_string()));
    }

    fn get(&self, name: &str) -> Result<&Entry> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, e)| e)
            .ok_or_else(|| invalid(&self.origin, format!("the checkpoint has no `{name}`")))
    }

    /// The error of an entry `name` that is not `what` (a type, or a value the reader needs).
    pub fn wrong(&self, name: &str, what: &str) -> Error {
        invalid(
            &self.origin,
            format!("checkpoint entry `{name}` is not {what}"),
        )
    }

    /// Whether the checkpoint holds an entry `name`.
    pub fn has(&self, name: &str) -> bool {
        self.entries.iter().any(|(n, _)| n == name)
    }

    /// The `f64` array `name`.
    pub fn f64s(&self, name: &str) -> Result<&[f64]> {
        match self.get(name)? {
            Entry::F64(v) => Ok(v),
            _ => Err(self.wrong(name, "an f64 array")),
        }
    }

    /// The `f64` array `name`, which must hold `len` values.
    pub fn f64s_of_len(&self, name: &str, len: usize) -> Result<&[f64]> {
        let v = self.f64s(name)?;
        if v.len() != len {
            return Err(self.wrong(name, &format!("{len} values long (it has {})", v.len())));
        }
        Ok(v)
    }

    /// The `u64` array `name`.
    pub fn u64s(&self, name: &str) -> Result<&[u64]> {
        match self.get(name)? {
            Entry::U64(v) => Ok(v),
            _ => Err(self.wrong(name, "a u64 array")),
        }
    }

    /// The one `f64` stored as `name`.
    pub fn f64(&self, name: &str) -> Result<f64> {
        Ok(self.f64s_of_len(name, 1)?[0])
    }

    /// The one `u64` stored as `name`.
    pub fn u64(&self, name: &str) -> Result<u64> {
        match self.u64s(name)? {
            [v] => Ok(*v),
            _ => Err(self.wrong(name, "one u64")),
        }
    }

    /// The text `name`.
    pub fn text(&self, name: &str) -> Result<&str> {
        match self.get(name)? {
            Entry::Text(t) => Ok(t),
            _ => Err(self.wrong(name, "a text")),
        }
    }

    /// The file this checkpoint was read from (empty if built in memory).
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    fn encode(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        for (name, e) in &self.entries {
            out.extend_from_slice(&(name.len() as u32).to_le_bytes());
            out.extend_from_slice(name.as_bytes());
            out.push(e.tag());
            match e {
                Entry::F64(v) => {
                    out.extend_from_slice(&(v.len() as u64).to_le_bytes());
                    v.iter()
                        .for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
                }
                Entry::U64(v) => {
                    out.extend_from_slice(&(v.len() as u64).to_le_bytes());
                    v.iter()
                        .for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
                }
                Entry::Text(t) => {
                    out.extend_from_slice(&(t.len() as u64).to_le_bytes());
                    out.extend_from_slice(t.as_bytes());
                }
            }
        }
        let sum = crc32fast::hash(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// Writes the checkpoint to `path` atomically: `PATH.tmp` written and synced, then
    /// renamed over `PATH`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let io = |p: &Path| {
            let p = p.display().to_string();
            move |source| Error::Io { path: p, source }
        };
        let mut f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        f.write_all(&self.encode()).map_err(io(&tmp))?;
        f.sync_all().map_err(io(&tmp))?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(io(path))
    }

    /// Reads the checkpoint at `path`, refusing a file that is not one or is damaged.
    pub fn read(path: &Path) -> Result<Checkpoint> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        let bad = |m: &str| invalid(path, format!("not a grainlab checkpoint ({m})"));
        if bytes.starts_with(MAGIC_1) {
            return Err(invalid(
                path,
                "a checkpoint of format 1, written by an older grainlab, which this one cannot continue: run the case again without --resume",
            ));
        }
        if bytes.len() < MAGIC.len() + CHECKSUM || !bytes.starts_with(MAGIC) {
            return Err(bad("no header"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - CHECKSUM);
        if crc32fast::hash(body).to_le_bytes() != sum {
            return Err(bad("its CRC-32 does not match: the file is damaged"));
        }
        let mut r = Reader {
            bytes: body,
            at: MAGIC.len(),
        };
        let mut ck = Checkpoint {
            entries: Vec::new(),
            origin: path.to_path_buf(),
        };
        while r.at < body.len() {
            let len = u32::from_le_bytes(
                r.take(4)
                    .ok_or_else(|| bad("cut entry"))?
                    .try_into()
                    .unwrap_or_default(),
            );
            let name = r.take(len as usize).ok_or_else(|| bad("cut name"))?;
            let name = String::from_utf8(name.to_vec()).map_err(|_| bad("a name is not UTF-8"))?;
            let tag = r.take(1).ok_or_else(|| bad("cut entry"))?[0];
            let count = r.u64().ok_or_else(|| bad("cut entry"))? as usize;
            let width = if tag == 2 { 1 } else { 8 };
            let raw = r
                .take(count.checked_mul(width).ok_or_else(|| bad("huge entry"))?)
                .ok_or_else(|| bad("cut values"))?;
            let words = || {
                raw.chunks_exact(8)
                    .map(|c| <[u8; 8]>::try_from(c).unwrap_or_default())
            };
            let entry = match tag {
                0 => Entry::F64(words().map(f64::from_le_bytes).collect()),
                1 => Entry::U64(words().map(u64::from_le_bytes).collect()),
                2 => Entry::Text(
                    String::from_utf8(raw.to_vec()).map_err(|_| bad("a text is not UTF-8"))?,
                ),
                _ => return Err(bad("unknown entry type")),
            };
            ck.entries.push((name, entry));
        }
        Ok(ck)
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(s)
    }

    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        let mut ck = Checkpoint::new();
        ck.put_f64s("x", vec![0.1, -0.0, f64::NAN, f64::MIN_POSITIVE, 1e300]);
        ck.put_u64s("pairs", vec![0, u64::MAX, 7]);
        ck.put_f64s("empty", Vec::new());
        ck.put_text("case_sha256", "abc é");
        ck.put_u64("frames", 3);
        ck
    }

    #[test]
    fn every_bit_survives_the_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = Checkpoint::path_for(&dir.path().join("run.nc"));
        assert!(path.ends_with("run.nc.checkpoint"));
        sample().write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(back.f64s("x").unwrap()),
            bits(sample().f64s("x").unwrap())
        );
        assert_eq!(back.u64s("pairs").unwrap(), [0, u64::MAX, 7]);
        assert!(back.f64s("empty").unwrap().is_empty());
        assert_eq!(back.text("case_sha256").unwrap(), "abc é");
        assert_eq!(back.u64("frames").unwrap(), 3);
        assert!(!path.with_extension("checkpoint.tmp").exists());
    }

    #[test]
    fn missing_wrong_and_damaged_entries_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.checkpoint");
        sample().write(&path).unwrap();
        let ck = Checkpoint::read(&path).unwrap();
        assert!(ck.f64s("nope").unwrap_err().to_string().contains("`nope`"));
        assert!(ck.u64s("x").is_err());
        assert!(ck.f64s_of_len("x", 4).is_err());
        assert!(ck.f64("x").is_err());
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[30] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        let err = Checkpoint::read(&path).unwrap_err().to_string();
        assert!(err.contains("damaged"), "{err}");
        std::fs::write(&path, "[domain]\n").unwrap();
        assert!(Checkpoint::read(&path).is_err());
        // every flipped bit of the body or the checksum is caught
        let good = {
            sample().write(&path).unwrap();
            std::fs::read(&path).unwrap()
        };
        for bit in (0..good.len() * 8).step_by(7) {
            let mut bytes = good.clone();
            bytes[bit / 8] ^= 1 << (bit % 8);
            std::fs::write(&path, &bytes).unwrap();
            assert!(
                Checkpoint::read(&path).is_err(),
                "bit {bit} flipped unnoticed"
            );
        }
        let mut old = MAGIC_1.to_vec();
        old.extend_from_slice(&[0; 40]);
        std::fs::write(&path, &old).unwrap();
        let err = Checkpoint::read(&path).unwrap_err().to_string();
        assert!(err.contains("format 1"), "{err}");
        assert!(Checkpoint::read(&dir.path().join("missing")).is_err());
    }
}
