//! The ROS 2 messages an agent publishes and reads, in the encoding ROS 2
//! puts on the wire: CDR, little-endian (the encapsulation header
//! `00 01 00 00`), each primitive aligned to its size from the end of that
//! header, a string as its length (with the terminating NUL) then its
//! bytes and a NUL, a sequence as its length then its elements. No IO.

/// Bytes being written.
#[derive(Default)]
pub struct Writer {
    bytes: Vec<u8>,
}

impl Writer {
    /// A message: the encapsulation header (CDR, little-endian).
    pub fn new() -> Writer {
        Writer {
            bytes: vec![0x00, 0x01, 0x00, 0x00],
        }
    }

    fn align(&mut self, n: usize) {
        while !(self.bytes.len() - 4).is_multiple_of(n) {
            self.bytes.push(0);
        }
    }

    /// A 32-bit unsigned integer.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A 32-bit signed integer.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A 64-bit float.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A string.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
    }

    /// The message.
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}

/// Bytes being read: every read checks what is left, so a short or
/// malformed message is an error, never a panic or a large allocation.
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// A message: its encapsulation header must be CDR, little-endian.
    pub fn new(bytes: &'a [u8]) -> Result<Reader<'a>, String> {
        match bytes.get(..4) {
            Some([0x00, 0x01, _, _]) => Ok(Reader { bytes, at: 4 }),
            Some(_) => Err("not little-endian CDR (its encapsulation header)".to_string()),
            None => Err("shorter than the encapsulation header".to_string()),
        }
    }

    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], String> {
        while !(self.at - 4).is_multiple_of(align) {
            self.at += 1;
        }
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err("the message ends early".to_string());
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    /// A 32-bit unsigned integer.
    pub fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A 32-bit float.
    pub fn f32(&mut self) -> Result<f32, String> {
        let b = self.take(4, 4)?;
        Ok(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A 64-bit float.
    pub fn f64(&mut self) -> Result<f64, String> {
        let b = self.take(8, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }

    /// A string, skipped (its length checked against what is left).
    pub fn skip_string(&mut self) -> Result<(), String> {
        let n = self.u32()? as usize;
        self.take(n, 1).map(|_| ())
    }

    /// A sequence's length, checked against what is left (each element
    /// `size` bytes at least), so that no read allocates for elements the
    /// message does not hold.
    pub fn length(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        let left = self.bytes.len().saturating_sub(self.at);
        if n.saturating_mul(size) > left {
            return Err(format!("a sequence of {n} elements in {left} bytes"));
        }
        Ok(n)
    }
}

/// A time (`builtin_interfaces/msg/Time`) of `seconds` since the epoch.
fn time(w: &mut Writer, seconds: f64) {
    let s = seconds.max(0.0);
    let whole = s.floor();
    w.i32(whole.min(i32::MAX as f64) as i32);
    w.u32(((s - whole) * 1e9).round().min(999_999_999.0) as u32);
}

/// `std_msgs/msg/Header`.
fn header(w: &mut Writer, seconds: f64, frame: &str) {
    time(w, seconds);
    w.string(frame);
}

/// `geometry_msgs/msg/Pose` at (x, y), facing along x.
fn pose(w: &mut Writer, (x, y): (f64, f64)) {
    for v in [x, y, 0.0, 0.0, 0.0, 0.0, 1.0] {
        w.f64(v);
    }
}

/// `geometry_msgs/msg/PoseStamped`: the agent at (x, y) at `seconds`.
pub fn pose_stamped(seconds: f64, frame: &str, at: (f64, f64)) -> Vec<u8> {
    let mut w = Writer::new();
    header(&mut w, seconds, frame);
    pose(&mut w, at);
    w.finish()
}

/// `nav_msgs/msg/Path`: the points of a plan, stamped `seconds`.
pub fn path(seconds: f64, frame: &str, points: &[(f64, f64)]) -> Vec<u8> {
    let mut w = Writer::new();
    header(&mut w, seconds, frame);
    w.u32(points.len() as u32);
    for &p in points {
        header(&mut w, seconds, frame);
        pose(&mut w, p);
    }
    w.finish()
}

/// `std_msgs/msg/String`.
pub fn string(text: &str) -> Vec<u8> {
    let mut w = Writer::new();
    w.string(text);
    w.finish()
}

/// The linear velocity of a `geometry_msgs/msg/Twist` (its angular part is
/// read past, not used).
pub fn twist_linear(bytes: &[u8]) -> Result<[f64; 3], String> {
    let mut r = Reader::new(bytes)?;
    let linear = [r.f64()?, r.f64()?, r.f64()?];
    for _ in 0..3 {
        r.f64()?;
    }
    Ok(linear)
}

/// The axes of a `sensor_msgs/msg/Joy` (its buttons are not used).
pub fn joy_axes(bytes: &[u8]) -> Result<Vec<f32>, String> {
    let mut r = Reader::new(bytes)?;
    r.u32()?; // stamp, seconds
    r.u32()?; // stamp, nanoseconds
    r.skip_string()?; // frame id
    let n = r.length(4)?;
    (0..n).map(|_| r.f32()).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_is_laid_out_as_ros_lays_it_out() {
        let b = pose_stamped(1.5, "map", (2.0, -1.0));
        // The encapsulation 4, sec 4, nanosec 4, the length of "map\0" 4
        // and its bytes 4: 16 bytes after the encapsulation, a multiple of
        // 8, so the first f64 follows at once; then 7 × 8.
        assert_eq!(b.len(), 4 + 16 + 56);
        assert_eq!(&b[4..8], &1i32.to_le_bytes());
        assert_eq!(&b[8..12], &500_000_000u32.to_le_bytes());
        assert_eq!(&b[12..16], &4u32.to_le_bytes());
        assert_eq!(&b[16..20], b"map\0");
        assert_eq!(&b[20..28], &2.0f64.to_le_bytes());
        assert_eq!(&b[28..36], &(-1.0f64).to_le_bytes());
        // A frame id of 2 bytes ("m\0"): 14 bytes, padded to 16.
        let b = pose_stamped(0.0, "m", (2.0, 0.0));
        assert_eq!(&b[18..20], &[0, 0]);
        assert_eq!(&b[20..28], &2.0f64.to_le_bytes());
    }

    #[test]
    fn a_short_or_lying_message_is_an_error() {
        assert!(twist_linear(&[0, 1, 0, 0, 1, 2]).is_err());
        assert!(twist_linear(&[1, 0, 0, 0]).is_err());
        // A Joy claiming four billion axes in a few bytes.
        let mut w = Writer::new();
        w.u32(0);
        w.u32(0);
        w.string("");
        w.u32(u32::MAX);
        assert!(joy_axes(&w.finish()).is_err());
    }

    #[test]
    fn a_twist_and_joy_read_back() {
        let mut w = Writer::new();
        for v in [0.5, -0.25, 0.0, 0.0, 0.0, 1.0] {
            w.f64(v);
        }
        assert_eq!(twist_linear(&w.finish()).unwrap(), [0.5, -0.25, 0.0]);
        let mut w = Writer::new();
        w.i32(3);
        w.u32(7);
        w.string("joy");
        w.u32(2);
        for v in [0.5f32, -1.0] {
            w.u32(v.to_bits());
        }
        w.u32(0);
        assert_eq!(joy_axes(&w.finish()).unwrap(), vec![0.5, -1.0]);
    }
}
