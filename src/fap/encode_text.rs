//! Writer for ASCII `.fap` streams that [`super::FapDecoder`] reads back exactly.

use std::io::{self, Write};

use super::frame::{FapFrame, FapHeader};

/// Writes `2.1 <name> <fps> <frames.len()>`, then a mask line and a value line per frame,
/// LF line ends, single spaces.
///
/// Values use Rust's shortest round-trip formatting, so every finite `f32` reads back
/// bit-exactly (`10` stays `10`, as in Xface files). The version is always written as 2.1 and
/// the count as the number of frames written, whatever `header` says, so the output never
/// contradicts itself. Line breaks and other control characters in the name become spaces
/// (a name cannot span lines); leading and trailing spaces are trimmed as the decoder would.
/// For FAP 1/2 a missing `viseme`/`expression` is written as zeros. Fails with
/// `InvalidInput` on a non-finite value or fps, which no reader could decode.
pub fn write_fap(w: &mut impl Write, header: &FapHeader, frames: &[FapFrame]) -> io::Result<()> {
    write_header(w, header, frames.len() as u64)?;
    frames.iter().try_for_each(|f| write_frame(w, f))
}

/// Writes the header line `2.1 <name> <fps> <count>` alone (a socket sender streams frames
/// after it one by one).
pub fn write_header(w: &mut impl Write, header: &FapHeader, count: u64) -> io::Result<()> {
    if !(header.fps.is_finite() && header.fps > 0.0) {
        return Err(invalid(format!(
            "fps {} is not positive and finite",
            header.fps
        )));
    }
    let name: String = header
        .name
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    writeln!(w, "2.1 {} {} {count}", name.trim(), header.fps)
}

/// Writes one frame: its mask line and its value line.
pub fn write_frame(w: &mut impl Write, frame: &FapFrame) -> io::Result<()> {
    let mut line = String::with_capacity(160);
    for fap in 1..=68u8 {
        if fap > 1 {
            line.push(' ');
        }
        line.push(if frame.mask.is_set(fap) { '1' } else { '0' });
    }
    writeln!(w, "{line}")?;
    let mut values = Vec::with_capacity(frame.mask.value_count());
    for fap in frame.mask.iter() {
        match fap {
            1 => values.extend(frame.viseme.unwrap_or_default().to_array()),
            2 => values.extend(frame.expression.unwrap_or_default().to_array()),
            _ => values.push(frame.values[fap as usize - 1]),
        }
    }
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "frame {}: value {bad} is not finite",
            frame.number
        )));
    }
    line.clear();
    line.push_str(&frame.number.to_string());
    for v in values {
        line.push(' ');
        line.push_str(&v.to_string());
    }
    writeln!(w, "{line}")
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fap::{Expression, FapMask, Viseme, decode_all};

    fn header(name: &str, count: u64) -> FapHeader {
        FapHeader {
            version: "2.1".into(),
            name: name.into(),
            fps: 25.0,
            frame_count: count,
        }
    }

    #[test]
    fn writes_the_shipped_layout() {
        let mut f = FapFrame::new(0);
        f.set_value(3, 10.0);
        f.set_value(68, -154.8);
        let mut out = Vec::new();
        write_fap(&mut out, &header("Xface::FapFile", 1), &[f]).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "2.1 Xface::FapFile 25 1");
        assert_eq!(lines[1].split(' ').count(), 68);
        assert!(lines[1].starts_with("0 0 1 0 ") && lines[1].ends_with(" 0 1"));
        assert_eq!(lines[2], "0 10 -154.8");
        assert!(!text.contains('\r'));
    }

    #[test]
    fn round_trips_high_level_faps_and_awkward_floats() {
        let mut f = FapFrame::new(-5);
        f.mask.set(1, true);
        f.mask.set(2, true);
        f.viseme = Some(Viseme {
            select1: 1.0,
            select2: 14.0,
            blend: 31.5,
            def: 0.0,
        });
        f.expression = Some(Expression {
            select1: 3.0,
            intensity1: 63.0,
            ..Default::default()
        });
        for (fap, v) in [
            (3, f32::MIN_POSITIVE / 8.0),
            (4, f32::MAX),
            (5, -0.0),
            (6, 0.1),
        ] {
            f.set_value(fap, v);
        }
        let mut out = Vec::new();
        write_fap(&mut out, &header("a b", 1), std::slice::from_ref(&f)).unwrap();
        let s = decode_all(&out[..], "rt").unwrap();
        assert_eq!(s.header, Some(header("a b", 1)));
        assert_eq!(s.frames.len(), 1);
        let g = &s.frames[0];
        assert_eq!(g.mask, f.mask);
        assert_eq!((g.viseme, g.expression), (f.viseme, f.expression));
        let bits = |v: &[f32; 68]| v.map(f32::to_bits);
        assert_eq!(bits(&g.values), bits(&f.values));
        assert!(s.warnings.is_empty());
    }

    #[test]
    fn count_is_the_frames_written_and_name_stays_one_line() {
        let mut out = Vec::new();
        write_fap(&mut out, &header(" multi\nline ", 99), &[FapFrame::new(0)]).unwrap();
        let s = decode_all(&out[..], "rt").unwrap();
        assert_eq!(s.header, Some(header("multi line", 1)));
        assert_eq!(s.frames[0].mask, FapMask::EMPTY);
    }

    #[test]
    fn refuses_non_finite_values() {
        let mut f = FapFrame::new(0);
        f.set_value(3, f32::NAN);
        let err = write_fap(&mut Vec::new(), &header("x", 1), &[f]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
    }
}
