//! Decodes every shipped stream and every fixture under `tests/fixtures/fap/`.

use std::path::{Path, PathBuf};

use faplay::fap::{
    FapErrorKind, FapStream, MaskedPolicy, Timeline, decode_all, read_fap_file, write_fap,
};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn fixture(name: &str) -> FapStream {
    read_fap_file(&repo(&format!("tests/fixtures/fap/{name}"))).unwrap()
}

fn shipped_streams() -> Vec<PathBuf> {
    let mut paths = Vec::new();
    for dir in ["fap_streams/song", "fap_streams/xface"] {
        for entry in std::fs::read_dir(repo(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "fap") {
                paths.push(path);
            }
        }
    }
    paths.sort();
    paths
}

#[test]
fn every_shipped_stream_decodes_with_its_frame_count() {
    let paths = shipped_streams();
    assert_eq!(paths.len(), 12, "{paths:?}");
    for path in paths {
        let s = read_fap_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_str().unwrap();
        let header = s.header.as_ref().expect("shipped streams have headers");
        let want = match name {
            "basic_emotion.fap" => 13,
            "7_basic_emotion.fap" => 7,
            "interpolation_emot.fap" => 224,
            _ => header.frame_count as usize,
        };
        assert_eq!(s.frames.len(), want, "{name}");
        assert_eq!(header.frame_count as usize, want, "{name}");
        assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
        assert_eq!(
            (header.version.as_str(), header.fps),
            ("2.1", 25.0),
            "{name}"
        );
        let numbers: Vec<i64> = s.frames.iter().map(|f| f.number).collect();
        assert_eq!(numbers, (0..want as i64).collect::<Vec<_>>(), "{name}");
    }
}

#[test]
fn shipped_stream_values() {
    let s = read_fap_file(&repo("fap_streams/song/basic_emotion.fap")).unwrap();
    assert_eq!(s.frames[1].value(4), Some(-154.8));
    assert_eq!(s.frames[0].value(4), Some(10.0));
    assert_eq!(s.frames[0].value(3), None);

    let s = read_fap_file(&repo("fap_streams/song/interpolation_emot.fap")).unwrap();
    assert_eq!(s.frames[0].mask.count(), 0, "frame 0 has an all-zero mask");
    assert_eq!(s.frames[1].value(4), Some(0.322581));
    assert_eq!(s.frames[1].value(5), Some(-4.61945));

    let s = read_fap_file(&repo("fap_streams/xface/anger.fap")).unwrap();
    let h = s.header.unwrap();
    assert_eq!(h.name, r"C:\Users\balci\Work\FACE\exml2fap\files\TempFile");
    assert_eq!(h.frame_count, 108);
    let f = &s.frames[50];
    assert_eq!((f.number, f.mask.count()), (50, 48));
    assert_eq!(
        [f.value(3), f.value(5), f.value(8)],
        [Some(82.0), Some(-215.0), Some(-83.0)]
    );

    let s = read_fap_file(&repo("fap_streams/xface/test.fap")).unwrap();
    assert_eq!(
        [s.frames[20].value(3), s.frames[20].value(4)],
        [Some(25.0), Some(-80.0)]
    );
}

#[test]
fn every_shipped_stream_round_trips() {
    for path in shipped_streams() {
        let s = read_fap_file(&path).unwrap();
        let mut out = Vec::new();
        write_fap(&mut out, s.header.as_ref().unwrap(), &s.frames).unwrap();
        let back = decode_all(&out[..], "rt").unwrap();
        assert_eq!(back.frames, s.frames, "{}", path.display());
        assert_eq!(back.header, s.header, "{}", path.display());
    }
}

#[test]
fn shipped_timeline_spans_the_stream() {
    let s = read_fap_file(&repo("fap_streams/song/interpolation_emot.fap")).unwrap();
    let t = Timeline::new(&s, MaskedPolicy::Hold, true, None);
    assert_eq!(t.frame_count(), 224);
    assert!((t.duration() - 223.0 / 25.0).abs() < 1e-9);
    assert_eq!(
        t.sample(0.0),
        [0.0; faplay::mpeg4::NUM_CHANNELS],
        "frame 0 is neutral"
    );
}

#[test]
fn comments_anywhere_tabs_and_version_2_0() {
    let s = fixture("comments_tabs_v20.fap");
    let h = s.header.unwrap();
    assert_eq!(
        (h.version.as_str(), h.name.as_str(), h.fps),
        ("2.0", "Tabbed Face", 30.0)
    );
    assert_eq!(s.frames.len(), 2);
    assert_eq!(
        [s.frames[0].value(3), s.frames[0].value(4)],
        [Some(12.5), Some(-3.0)]
    );
    assert_eq!(s.frames[1].value(3), Some(-154.8));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn crlf_version_2_2_and_name_with_spaces() {
    let s = fixture("crlf_v22_name_spaces.fap");
    let h = s.header.unwrap();
    assert_eq!(h.version, "2.2");
    assert_eq!(h.name, "my face  stream");
    assert_eq!((h.fps, h.frame_count), (12.5, 2));
    assert_eq!(
        [s.frames[0].value(19), s.frames[0].value(20)],
        [Some(1.0), Some(2.0)]
    );
    assert_eq!(s.frames[1].value(19), Some(-0.5));
}

#[test]
fn viseme_takes_4_values_and_expression_6() {
    let s = fixture("viseme_expression.fap");
    let f = &s.frames[0];
    let v = f.viseme.unwrap();
    assert_eq!(v.to_array(), [3.0, 7.0, 31.5, 0.0]);
    assert_eq!(
        f.expression.unwrap().to_array(),
        [1.0, 63.0, 2.0, 0.25, 0.0, 1.0]
    );
    assert_eq!([f.value(3), f.value(68)], [Some(-10.0), Some(20.0)]);
}

#[test]
fn empty_mask_and_numbers_not_from_zero_with_gaps() {
    let s = fixture("empty_mask_numbering.fap");
    let numbers: Vec<i64> = s.frames.iter().map(|f| f.number).collect();
    assert_eq!(numbers, [10, 11, 15]);
    assert_eq!(s.frames[1].mask.count(), 0);
    let t = Timeline::new(&s, MaskedPolicy::Hold, false, None);
    assert_eq!(t.times(), &[0.0, 1.0 / 25.0, 5.0 / 25.0]);
    assert_eq!(t.values()[1][2], 100.0, "the empty frame holds FAP 3");
    assert!((t.sample(3.0 / 25.0)[2] - 200.0).abs() < 1e-3);
    let z = Timeline::new(&s, MaskedPolicy::Zero, false, None);
    assert_eq!(z.values()[1][2], 0.0);
}

#[test]
fn headerless_stream() {
    let s = fixture("headerless.fap");
    assert!(s.header.is_none());
    assert_eq!(s.frames.len(), 2);
    assert_eq!(s.frames[1].value(4), Some(3.0));
}

#[test]
fn header_count_disagreeing_warns_and_frames_win() {
    let s = fixture("count_mismatch.fap");
    assert_eq!(s.frames.len(), 3);
    assert_eq!(s.warnings.len(), 1);
    let w = &s.warnings[0];
    assert!(w.contains("count_mismatch.fap") && w.contains("5 frames") && w.contains("has 3"));
}

#[test]
fn header_claiming_4_billion_frames_decodes_the_two_present() {
    let s = fixture("huge_count.fap");
    assert_eq!(s.header.unwrap().frame_count, 4_000_000_000);
    assert_eq!(s.frames.len(), 2);
    assert!(s.warnings[0].contains("4000000000"), "{:?}", s.warnings);
}

#[test]
fn each_error_names_file_line_and_expectation() {
    let cases: [(&str, usize, &str); 9] = [
        (
            "err_mask_count.fap",
            3,
            "mask line has 67 flags, expected 68",
        ),
        (
            "err_mask_token.fap",
            2,
            "mask flag \"x\" (FAP 3) is not 0 or 1",
        ),
        (
            "err_too_few_values.fap",
            3,
            "has 10 values after the frame number, expected 11 for the mask (3 flags set; \
             FAP 1 takes 4 values, FAP 2 takes 6)",
        ),
        (
            "err_too_many_values.fap",
            3,
            "has 3 values after the frame number, expected 2",
        ),
        (
            "err_not_numeric.fap",
            3,
            "value \"1,5\" for FAP 4 is not a number",
        ),
        (
            "err_non_finite.fap",
            3,
            "value \"nan\" for FAP 4 is not finite",
        ),
        (
            "err_truncated.fap",
            4,
            "truncated frame: the mask on line 4 has no value line",
        ),
        (
            "err_bad_fps.fap",
            1,
            "bad header: fps \"-25\" is not a positive finite number",
        ),
        (
            "err_bad_count.fap",
            1,
            "bad header: frame count \"lots\" is not a non-negative integer",
        ),
    ];
    for (name, line, want) in cases {
        let path = repo(&format!("tests/fixtures/fap/{name}"));
        let err = read_fap_file(&path).unwrap_err();
        assert_eq!(err.line, line, "{name}: {err}");
        assert!(!matches!(err.kind, FapErrorKind::Io(_)), "{name}: {err}");
        let msg = err.to_string();
        assert_eq!(msg, format!("{}:{line}: {}", path.display(), err.kind));
        assert!(msg.contains(want), "{name}: {msg:?} lacks {want:?}");
    }
}
