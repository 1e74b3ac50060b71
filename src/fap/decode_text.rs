//! Incremental decoder for ASCII `.fap` streams.
//!
//! Reads one line at a time so the same decoder can sit on a TCP socket: it never reads past
//! the value line of the frame it returns. Accepts `#` comment lines and blank lines anywhere,
//! space/tab separators, LF or CRLF, and an optional header.

use std::{
    fs::File,
    io::{self, BufRead, BufReader},
    path::Path,
};

use super::{
    error::{FapError, FapErrorKind},
    frame::{Expression, FapFrame, FapHeader, FapMask, FapStream, Viseme},
};
use crate::mpeg4::NUM_FAPS;

/// Longest accepted line. Real value lines are a few hundred bytes; the cap keeps a garbage
/// stream from growing the line buffer without bound.
pub const MAX_LINE_LEN: usize = 64 * 1024;

const VISEME_SLOTS: [&str; 4] = [
    "viseme_select1",
    "viseme_select2",
    "viseme_blend",
    "viseme_def",
];
const EXPRESSION_SLOTS: [&str; 6] = [
    "expression_select1",
    "expression_intensity1",
    "expression_select2",
    "expression_intensity2",
    "init_face",
    "expression_def",
];

enum HeaderState {
    NotYetRead,
    Absent,
    Present(FapHeader),
}

/// Streaming `.fap` decoder. After the first error or the end of input it yields nothing
/// more, unless [`FapDecoder::resume_after`] says to go on.
pub struct FapDecoder<R: BufRead> {
    reader: R,
    source: String,
    line: usize,
    buf: Vec<u8>,
    header: HeaderState,
    /// A headerless stream's first mask line, read while looking for a header.
    pending_mask: Option<(FapMask, usize)>,
    frames_read: u64,
    done: bool,
    warnings: Vec<String>,
}

impl<R: BufRead> FapDecoder<R> {
    /// `source_name` prefixes every error and warning (a path, or e.g. `tcp:127.0.0.1:5000`).
    pub fn new(reader: R, source_name: impl Into<String>) -> Self {
        FapDecoder {
            reader,
            source: source_name.into(),
            line: 0,
            buf: Vec::new(),
            header: HeaderState::NotYetRead,
            pending_mask: None,
            frames_read: 0,
            done: false,
            warnings: Vec::new(),
        }
    }

    /// The header, reading up to the first non-comment line if not done yet. `None` when the
    /// stream starts directly with a mask line (or is empty).
    pub fn header(&mut self) -> Result<Option<&FapHeader>, FapError> {
        if matches!(self.header, HeaderState::NotYetRead) {
            if self.done {
                return Ok(None);
            }
            if let Err(e) = self.read_header() {
                self.done = true;
                return Err(e);
            }
        }
        Ok(match &self.header {
            HeaderState::Present(h) => Some(h),
            _ => None,
        })
    }

    /// The next frame, `Ok(None)` at end of input.
    pub fn next_frame(&mut self) -> Result<Option<FapFrame>, FapError> {
        if self.done {
            return Ok(None);
        }
        let result = self.read_frame();
        if !matches!(result, Ok(Some(_))) {
            self.done = true;
        }
        result
    }

    /// Non-fatal findings so far (header frame count disagreeing, unknown version).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of lines read so far (the line of the last returned item).
    pub fn line(&self) -> usize {
        self.line
    }

    pub fn source_name(&self) -> &str {
        &self.source
    }

    fn err(&self, line: usize, kind: FapErrorKind) -> FapError {
        FapError {
            source: self.source.clone(),
            line,
            kind,
        }
    }

    /// Reads the next line into `buf` without its line end; `false` at end of input.
    fn read_line(&mut self) -> Result<bool, FapError> {
        self.buf.clear();
        let mut seen_any = false;
        loop {
            let chunk = match self.reader.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(self.err(self.line + 1, e.into())),
            };
            if chunk.is_empty() {
                if !seen_any {
                    return Ok(false);
                }
                break;
            }
            seen_any = true;
            let (take, newline) = match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => (i, true),
                None => (chunk.len(), false),
            };
            if self.buf.len() + take > MAX_LINE_LEN {
                // Discard the rest of the line so a resumed decoder starts at the next one.
                self.reader.consume(take + newline as usize);
                if !newline {
                    self.skip_to_line_end()?;
                }
                self.line += 1;
                return Err(self.err(
                    self.line,
                    FapErrorKind::LineTooLong {
                        limit: MAX_LINE_LEN,
                    },
                ));
            }
            self.buf.extend_from_slice(&chunk[..take]);
            self.reader.consume(take + newline as usize);
            if newline {
                break;
            }
        }
        self.line += 1;
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(true)
    }

    /// Consumes input up to and including the next `\n`, keeping nothing (bounded memory).
    fn skip_to_line_end(&mut self) -> Result<(), FapError> {
        loop {
            let chunk = match self.reader.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(self.err(self.line + 1, e.into())),
            };
            if chunk.is_empty() {
                return Ok(());
            }
            match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    self.reader.consume(i + 1);
                    return Ok(());
                }
                None => {
                    let n = chunk.len();
                    self.reader.consume(n);
                }
            }
        }
    }

    /// After an error in the data (not I/O, not the end of input), carry on with the line
    /// after the offending one: the next significant line is read as a mask. A socket server
    /// uses this to reply `error: …` and keep serving the client. Returns whether decoding
    /// can go on.
    pub fn resume_after(&mut self, error: &FapError) -> bool {
        let recoverable = !matches!(
            error.kind,
            FapErrorKind::Io(_) | FapErrorKind::Truncated { .. }
        );
        if recoverable {
            self.done = false;
            self.pending_mask = None;
            if matches!(self.header, HeaderState::NotYetRead) {
                self.header = HeaderState::Absent;
            }
        }
        recoverable
    }

    /// Reads up to the next line that is neither blank nor a `#` comment.
    fn read_significant_line(&mut self) -> Result<bool, FapError> {
        while self.read_line()? {
            match self.buf.iter().find(|b| !b.is_ascii_whitespace()) {
                None | Some(b'#') => continue,
                Some(_) => return Ok(true),
            }
        }
        Ok(false)
    }

    fn read_header(&mut self) -> Result<(), FapError> {
        if !self.read_significant_line()? {
            self.header = HeaderState::Absent;
            return Ok(());
        }
        // A headerless stream starts with a mask. A line of only 0/1 tokens is taken as a
        // (possibly malformed) mask rather than a header so a short mask gets a mask error.
        let (count, all_flags) = tokens(&self.buf).fold((0, true), |(n, all), t| {
            (n + 1, all && (t == b"0" || t == b"1"))
        });
        if all_flags && (count == NUM_FAPS || count > 4) {
            let mask = parse_mask(&self.buf).map_err(|k| self.err(self.line, k))?;
            self.pending_mask = Some((mask, self.line));
            self.header = HeaderState::Absent;
            return Ok(());
        }
        let header = parse_header(&self.buf).map_err(|k| self.err(self.line, k))?;
        let known = matches!(header.version.as_str(), "2" | "2.0" | "2.1" | "2.2");
        if !known {
            self.warnings.push(format!(
                "{}:{}: unknown version {:?} (expected 2.0 to 2.2), decoding anyway",
                self.source, self.line, header.version
            ));
        }
        self.header = HeaderState::Present(header);
        Ok(())
    }

    fn read_frame(&mut self) -> Result<Option<FapFrame>, FapError> {
        if matches!(self.header, HeaderState::NotYetRead) {
            self.read_header()?;
        }
        let (mask, mask_line) = match self.pending_mask.take() {
            Some(m) => m,
            None => {
                if !self.read_significant_line()? {
                    self.finish();
                    return Ok(None);
                }
                let mask = parse_mask(&self.buf).map_err(|k| self.err(self.line, k))?;
                (mask, self.line)
            }
        };
        if !self.read_significant_line()? {
            return Err(self.err(mask_line, FapErrorKind::Truncated { mask_line }));
        }
        let frame = parse_values(&self.buf, mask).map_err(|k| self.err(self.line, k))?;
        self.frames_read += 1;
        Ok(Some(frame))
    }

    fn finish(&mut self) {
        if let HeaderState::Present(h) = &self.header
            && h.frame_count != self.frames_read
        {
            self.warnings.push(format!(
                "{}: header says {} frames but the stream has {}; using the frames present",
                self.source, h.frame_count, self.frames_read
            ));
        }
    }
}

impl<R: BufRead> Iterator for FapDecoder<R> {
    type Item = Result<FapFrame, FapError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame().transpose()
    }
}

/// Decodes a whole stream from `reader`; `source` names it in errors and warnings.
pub fn decode_all(reader: impl BufRead, source: impl Into<String>) -> Result<FapStream, FapError> {
    let mut dec = FapDecoder::new(reader, source);
    let header = dec.header()?.cloned();
    let frames = (&mut dec).collect::<Result<Vec<_>, _>>()?;
    Ok(FapStream {
        header,
        frames,
        warnings: dec.warnings,
    })
}

/// Reads and decodes a `.fap` file.
pub fn read_fap_file(path: &Path) -> Result<FapStream, FapError> {
    let source = path.display().to_string();
    let file = File::open(path).map_err(|e| FapError {
        source: source.clone(),
        line: 0,
        kind: e.into(),
    })?;
    decode_all(BufReader::new(file), source)
}

fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// Tokens with their byte offsets, so the header name keeps its inner spacing.
fn token_spans(line: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, b) in line.iter().enumerate() {
        match (b.is_ascii_whitespace(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, line.len()));
    }
    spans
}

fn quote(token: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(&token[..token.len().min(MAX)]).into_owned();
    if token.len() > MAX {
        text + "…"
    } else {
        text
    }
}

fn parse_header(line: &[u8]) -> Result<FapHeader, FapErrorKind> {
    let spans = token_spans(line);
    if spans.len() < 3 {
        return Err(FapErrorKind::BadHeader(format!(
            "expected `<version> <name> <fps> <frame count>`, found {} tokens",
            spans.len()
        )));
    }
    let text = |(s, e): (usize, usize)| String::from_utf8_lossy(&line[s..e]).into_owned();
    let version = text(spans[0]);
    if version.parse::<f32>().is_err() {
        return Err(FapErrorKind::BadHeader(format!(
            "version {version:?} is not a number"
        )));
    }
    let fps_span = spans[spans.len() - 2];
    let count_span = spans[spans.len() - 1];
    let fps_text = text(fps_span);
    let fps = fps_text
        .parse::<f32>()
        .ok()
        .filter(|f| f.is_finite() && *f > 0.0)
        .ok_or_else(|| {
            FapErrorKind::BadHeader(format!("fps {fps_text:?} is not a positive finite number"))
        })?;
    let count_text = text(count_span);
    let frame_count = count_text.parse::<u64>().map_err(|_| {
        FapErrorKind::BadHeader(format!(
            "frame count {count_text:?} is not a non-negative integer"
        ))
    })?;
    let name = String::from_utf8_lossy(&line[spans[0].1..fps_span.0])
        .trim()
        .to_string();
    Ok(FapHeader {
        version,
        name,
        fps,
        frame_count,
    })
}

fn parse_mask(line: &[u8]) -> Result<FapMask, FapErrorKind> {
    let found = tokens(line).count();
    if found != NUM_FAPS {
        return Err(FapErrorKind::MaskFlagCount { found });
    }
    let mut mask = FapMask::EMPTY;
    for (i, t) in tokens(line).enumerate() {
        match t {
            b"0" => {}
            b"1" => mask.set(i as u8 + 1, true),
            _ => {
                return Err(FapErrorKind::MaskToken {
                    fap: i + 1,
                    token: quote(t),
                });
            }
        }
    }
    Ok(mask)
}

fn parse_values(line: &[u8], mask: FapMask) -> Result<FapFrame, FapErrorKind> {
    let mut toks = tokens(line);
    let first = toks.next().unwrap_or_default();
    let number = std::str::from_utf8(first)
        .ok()
        .and_then(|s| s.parse::<i64>().ok())
        .ok_or_else(|| FapErrorKind::FrameNumber {
            token: quote(first),
        })?;
    let expected = mask.value_count();
    let found = tokens(line).count() - 1;
    if found != expected {
        return Err(FapErrorKind::ValueCount {
            expected,
            found,
            flags: mask.count(),
        });
    }
    let mut next = |what: &dyn Fn() -> String| -> Result<f32, FapErrorKind> {
        let t = toks.next().unwrap_or_default();
        let v = std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<f32>().ok())
            .ok_or_else(|| FapErrorKind::NotNumeric {
                what: what(),
                token: quote(t),
            })?;
        if !v.is_finite() {
            return Err(FapErrorKind::NonFinite {
                what: what(),
                token: quote(t),
            });
        }
        Ok(v)
    };
    let mut frame = FapFrame::new(number);
    frame.mask = mask;
    for fap in mask.iter() {
        match fap {
            1 => {
                let mut v = [0.0; 4];
                for (slot, name) in v.iter_mut().zip(VISEME_SLOTS) {
                    *slot = next(&|| format!("FAP 1 {name}"))?;
                }
                frame.viseme = Some(Viseme {
                    select1: v[0],
                    select2: v[1],
                    blend: v[2],
                    def: v[3],
                });
            }
            2 => {
                let mut v = [0.0; 6];
                for (slot, name) in v.iter_mut().zip(EXPRESSION_SLOTS) {
                    *slot = next(&|| format!("FAP 2 {name}"))?;
                }
                frame.expression = Some(Expression {
                    select1: v[0],
                    intensity1: v[1],
                    select2: v[2],
                    intensity2: v[3],
                    init_face: v[4],
                    def: v[5],
                });
            }
            _ => frame.values[fap as usize - 1] = next(&|| format!("FAP {fap}"))?,
        }
    }
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask_line(faps: &[u8]) -> String {
        (1..=68u8)
            .map(|f| if faps.contains(&f) { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn decode(text: &str) -> Result<FapStream, FapError> {
        decode_all(text.as_bytes(), "t.fap")
    }

    fn error(text: &str) -> String {
        decode(text).unwrap_err().to_string()
    }

    #[test]
    fn header_name_keeps_spaces_and_windows_paths() {
        let s = decode("2.1 C:\\My Files\\a  b.fap 30 0\n").unwrap();
        let h = s.header.unwrap();
        assert_eq!(h.version, "2.1");
        assert_eq!(h.name, "C:\\My Files\\a  b.fap");
        assert_eq!(h.fps, 30.0);
        assert_eq!(h.frame_count, 0);
        assert!(s.warnings.is_empty());
    }

    #[test]
    fn headerless_stream_starts_with_mask() {
        let text = format!("{}\n7 1.5\n", mask_line(&[3]));
        let mut dec = FapDecoder::new(text.as_bytes(), "sock");
        assert!(dec.header().unwrap().is_none());
        let f = dec.next_frame().unwrap().unwrap();
        assert_eq!((f.number, f.value(3)), (7, Some(1.5)));
        assert!(dec.next_frame().unwrap().is_none());
        assert!(dec.warnings().is_empty());
    }

    #[test]
    fn viseme_and_expression_take_4_and_6_values() {
        let text = format!("{}\n0 1 2 3 4 5 6 7 8 9 10 11\n", mask_line(&[1, 2, 3]));
        let f = decode(&text).unwrap().frames.remove(0);
        assert_eq!(
            f.viseme,
            Some(Viseme {
                select1: 1.0,
                select2: 2.0,
                blend: 3.0,
                def: 4.0
            })
        );
        let e = f.expression.unwrap();
        assert_eq!(
            [
                e.select1,
                e.intensity1,
                e.select2,
                e.intensity2,
                e.init_face,
                e.def
            ],
            [5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
        );
        assert_eq!(f.value(3), Some(11.0));
        assert_eq!(f.values[..2], [0.0, 0.0]);
        // Adding FAP 4 makes the same line one value short.
        let msg = error(&format!(
            "{}\n0 1 2 3 4 5 6 7 8 9 10 11\n",
            mask_line(&[1, 2, 3, 4])
        ));
        assert!(
            msg.contains("has 11 values") && msg.contains("expected 12"),
            "{msg}"
        );
    }

    #[test]
    fn errors_name_line_and_expectation() {
        let m = mask_line(&[3, 4]);
        let cases = [
            (
                "2.1 x 25 1\n0 1\n".to_string(),
                "t.fap:2: mask line has 2 flags, expected 68",
            ),
            (
                format!("2.1 x 25 1\n{}\n0 1 2\n", m.replacen('0', "2", 1)),
                "\"2\" (FAP 1) is not 0 or 1",
            ),
            (
                format!("2.1 x 25 1\n{m}\n0 1\n"),
                "t.fap:3: value line has 1 values after the frame number, expected 2",
            ),
            (
                format!("2.1 x 25 1\n{m}\n0 1 2 3\n"),
                "has 3 values after the frame number, expected 2",
            ),
            (
                format!("2.1 x 25 1\n{m}\n0 1 abc\n"),
                "t.fap:3: value \"abc\" for FAP 4 is not a number",
            ),
            (
                format!("2.1 x 25 1\n{m}\n0 1 inf\n"),
                "value \"inf\" for FAP 4 is not finite",
            ),
            (
                format!("2.1 x 25 1\n{m}\n0 1 1e39\n"),
                "value \"1e39\" for FAP 4 is not finite",
            ),
            (
                format!("2.1 x 25 1\n{m}\n1.5 1 2\n"),
                "frame number \"1.5\" is not an integer",
            ),
            (
                format!("2.1 x 25 1\n#c\n{m}\n# c\n"),
                "t.fap:3: truncated frame: the mask on line 3",
            ),
            (
                "2.1 x 0 1\n".to_string(),
                "t.fap:1: bad header: fps \"0\" is not a positive finite",
            ),
            (
                "2.1 x NaN 1\n".to_string(),
                "fps \"NaN\" is not a positive finite",
            ),
            (
                "2.1 x 25 1.5\n".to_string(),
                "frame count \"1.5\" is not a non-negative integer",
            ),
            (
                "2.1 25\n".to_string(),
                "bad header: expected `<version> <name> <fps> <frame count>`",
            ),
        ];
        for (text, want) in cases {
            let msg = error(&text);
            assert!(msg.contains(want), "{msg:?} lacks {want:?}");
        }
    }

    #[test]
    fn resumes_after_a_bad_frame_at_the_next_line() {
        let good = format!("{}\n0 7\n", mask_line(&[3]));
        let text = format!("{good}1 1 1\n{}\n{good}", "x".repeat(MAX_LINE_LEN + 10));
        let mut d = FapDecoder::new(text.as_bytes(), "tcp");
        assert_eq!(d.next_frame().unwrap().unwrap().value(3), Some(7.0));
        let e = d.next_frame().unwrap_err();
        assert!(matches!(e.kind, FapErrorKind::MaskFlagCount { .. }), "{e}");
        assert!(d.resume_after(&e));
        let e = d.next_frame().unwrap_err();
        assert!(
            matches!(e.kind, FapErrorKind::LineTooLong { .. }) && e.line == 4,
            "{e}"
        );
        assert!(d.resume_after(&e));
        assert_eq!(d.next_frame().unwrap().unwrap().value(3), Some(7.0));
        assert!(d.next_frame().unwrap().is_none());
    }

    #[test]
    fn long_line_is_an_error_not_an_allocation() {
        let text = format!("2.1 x 25 1\n{}\n", "0 ".repeat(MAX_LINE_LEN));
        let mut dec = FapDecoder::new(text.as_bytes(), "t.fap");
        let msg = dec.next_frame().unwrap_err().to_string();
        assert!(
            msg.starts_with("t.fap:2: line is longer than 65536 bytes"),
            "{msg}"
        );
        assert!(dec.buf.capacity() <= 2 * MAX_LINE_LEN);
        assert!(
            dec.next_frame().unwrap().is_none(),
            "decoder stops after an error"
        );
    }

    #[test]
    fn regression_empty_mask_value_line_is_just_the_frame_number() {
        // song/interpolation_emot.fap frame 0: all-zero mask, value line `0 ` (trailing
        // space, no values), which must not be skipped as blank nor read as a short line.
        let text = format!(
            "2.1 x 25 2\r\n{}\r\n0 \r\n{}\r\n1 5\r\n",
            mask_line(&[]),
            mask_line(&[3])
        );
        let s = decode(&text).unwrap();
        assert_eq!(s.frames.len(), 2);
        assert_eq!(
            (s.frames[0].mask.count(), s.frames[1].value(3)),
            (0, Some(5.0))
        );
    }

    #[test]
    fn unknown_version_warns() {
        let s = decode("3.0 x 25 0\n").unwrap();
        assert!(
            s.warnings[0].contains("unknown version \"3.0\""),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn missing_file_error_has_no_line() {
        let msg = read_fap_file(Path::new("/nonexistent/x.fap"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("/nonexistent/x.fap: I/O error"), "{msg}");
    }

    /// A reader that panics when asked for bytes beyond `limit`, one byte per read.
    struct Gate<'a> {
        data: &'a [u8],
        pos: usize,
        limit: usize,
    }

    impl io::Read for Gate<'_> {
        fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
            assert!(
                self.pos < self.limit,
                "decoder read past the frame it returned"
            );
            if out.is_empty() || self.pos == self.data.len() {
                return Ok(0);
            }
            out[0] = self.data[self.pos];
            self.pos += 1;
            Ok(1)
        }
    }

    #[test]
    fn reads_no_further_than_the_returned_frame() {
        let first = format!("2.1 x 25 2\n{}\n0 1\n", mask_line(&[3]));
        let text = format!("{first}{}\n1 2\n", mask_line(&[3]));
        let gate = Gate {
            data: text.as_bytes(),
            pos: 0,
            limit: first.len(),
        };
        let mut dec = FapDecoder::new(io::BufReader::with_capacity(1, gate), "sock");
        assert_eq!(dec.header().unwrap().unwrap().frame_count, 2);
        assert_eq!(dec.next_frame().unwrap().unwrap().value(3), Some(1.0));
        assert_eq!(dec.line(), 3);
    }
}
