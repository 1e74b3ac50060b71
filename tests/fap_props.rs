//! Property tests: written frames read back bit-exactly, and no input makes the decoder panic.

use faplay::fap::{
    Expression, FapDecoder, FapFrame, FapHeader, FapMask, MaskedPolicy, Timeline, Viseme,
    decode_all, write_fap,
};
use proptest::prelude::*;

fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>().prop_filter("finite", |v| v.is_finite()),
        (-1000i32..1000).prop_map(|v| v as f32 / 10.0),
    ]
}

fn frame() -> impl Strategy<Value = FapFrame> {
    (
        any::<i64>(),
        any::<u128>(),
        prop::array::uniform4(finite()),
        prop::array::uniform6(finite()),
        prop::collection::vec(finite(), 68),
    )
        .prop_map(|(number, bits, vis, exp, vals)| {
            let mask = FapMask::from_bits(bits & FapMask::ALL.bits()).unwrap();
            let mut f = FapFrame::new(number);
            f.mask = mask;
            for fap in mask.iter().filter(|&n| n >= 3) {
                f.values[fap as usize - 1] = vals[fap as usize - 1];
            }
            f.viseme = mask.is_set(1).then_some(Viseme {
                select1: vis[0],
                select2: vis[1],
                blend: vis[2],
                def: vis[3],
            });
            f.expression = mask.is_set(2).then_some(Expression {
                select1: exp[0],
                intensity1: exp[1],
                select2: exp[2],
                intensity2: exp[3],
                init_face: exp[4],
                def: exp[5],
            });
            f
        })
}

fn bits(f: &FapFrame) -> Vec<u32> {
    let mut out: Vec<u32> = f.values.iter().map(|v| v.to_bits()).collect();
    if let Some(v) = f.viseme {
        out.extend(v.to_array().map(f32::to_bits));
    }
    if let Some(e) = f.expression {
        out.extend(e.to_array().map(f32::to_bits));
    }
    out
}

/// Tokens near the grammar, so random lines reach the value parser and not only the header.
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => Just("0".to_string()),
        4 => Just("1".to_string()),
        1 => Just("2.1".to_string()),
        1 => Just("#".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("1e39".to_string()),
        1 => Just("-154.8".to_string()),
        1 => Just("99999999999999999999".to_string()),
        1 => "[ -~]{0,6}",
    ]
}

fn line() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(token(), 0..80),
        prop_oneof![Just(" "), Just("\t")],
        prop_oneof![Just("\n"), Just("\r\n"), Just("")],
    )
        .prop_map(|(toks, sep, end)| toks.join(sep) + end)
}

proptest! {
    #[test]
    fn random_frames_round_trip(
        frames in prop::collection::vec(frame(), 0..8),
        name in "[ -~]{0,20}",
        fps in 0.5f32..240.0,
    ) {
        let header = FapHeader {
            version: "2.1".into(),
            name: name.trim().to_string(),
            fps,
            frame_count: frames.len() as u64,
        };
        let mut out = Vec::new();
        write_fap(&mut out, &header, &frames).unwrap();
        let back = decode_all(&out[..], "rt").unwrap();
        prop_assert_eq!(back.header.as_ref(), Some(&header));
        prop_assert!(back.warnings.is_empty());
        prop_assert_eq!(back.frames.len(), frames.len());
        for (a, b) in frames.iter().zip(&back.frames) {
            prop_assert_eq!(a.number, b.number);
            prop_assert_eq!(a.mask, b.mask);
            prop_assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn decoder_never_panics_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..2048)) {
        let mut dec = FapDecoder::new(&bytes[..], "random");
        let _ = dec.header();
        for item in &mut dec {
            let _ = item;
        }
    }

    #[test]
    fn decoder_never_panics_on_random_token_lines(lines in prop::collection::vec(line(), 0..12)) {
        let text = lines.concat();
        if let Ok(s) = decode_all(text.as_bytes(), "random") {
            let t = Timeline::new(&s, MaskedPolicy::Hold, true, None);
            let _ = t.sample(t.duration() / 2.0);
        }
    }
}
