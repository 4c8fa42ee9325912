//! Versioned, position-independent little-endian byte streams for saved
//! simulator and FMU states.

/// What can go wrong when reading saved bytes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BytesError {
    #[error("the saved state ends early")]
    Truncated,
    #[error("not a saved maglev state (bad magic)")]
    BadMagic,
    #[error("saved state version {0} is not supported (this build reads version {1})")]
    Version(u32, u32),
    #[error("the saved state belongs to another model (guid {0})")]
    OtherModel(String),
    #[error("malformed saved state: {0}")]
    Malformed(&'static str),
    /// A field that reads but breaks a rule (named, with the value and the rule).
    #[error("invalid saved state: {0}")]
    Invalid(String),
    #[error("the saved state is corrupt: its checksum does not match its bytes")]
    Checksum,
}

/// FNV-1a (64 bit) of `bytes`: the checksum a saved FMU state ends with.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// `value` is finite, else an invalid-state error naming `field`.
pub fn finite(field: &str, value: f64) -> Result<f64, BytesError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(BytesError::Invalid(format!("{field} = {value} is not finite")))
    }
}

/// Every value finite, else an invalid-state error naming `field` and the index.
pub fn all_finite(field: &str, values: &[f64]) -> Result<(), BytesError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(BytesError::Invalid(format!("{field}[{i}] = {} is not finite", values[i]))),
        None => Ok(()),
    }
}

#[derive(Default)]
pub struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        for &x in v {
            self.f64(x);
        }
    }
    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    pub fn str(&mut self, s: &str) {
        self.usize(s.len());
        self.buf.extend_from_slice(s.as_bytes());
    }
}

pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], BytesError> {
        // no `pos + n`: a length field of 2^64 - 1 must not overflow
        if n > self.buf.len() - self.pos {
            return Err(BytesError::Truncated);
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u32(&mut self) -> Result<u32, BytesError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    pub fn u64(&mut self) -> Result<u64, BytesError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    pub fn usize(&mut self) -> Result<usize, BytesError> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| BytesError::Malformed("length out of range"))
    }
    pub fn f64(&mut self) -> Result<f64, BytesError> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, BytesError> {
        let n = self.usize()?;
        if n > (self.buf.len() - self.pos) / 8 {
            return Err(BytesError::Truncated);
        }
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn bool(&mut self) -> Result<bool, BytesError> {
        Ok(self.take(1)?[0] != 0)
    }
    pub fn str(&mut self) -> Result<String, BytesError> {
        let n = self.usize()?;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| BytesError::Malformed("string is not UTF-8"))
    }
    pub fn done(&self) -> bool {
        self.pos == self.buf.len()
    }
}
