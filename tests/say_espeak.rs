//! Speech in languages festival lacks: espeak-ng speaks, its untimed phonemes are spread over
//! the sound's voiced stretches, and the lips still close at p b m and open at open vowels.
use crate::common;

use faplay::fap::{HighLevel, MaskedPolicy, Timeline};
use faplay::rig::song;
use faplay::speech::{
    Coarticulation, Timing, fap_stream_from_visemes, say_with_espeak, voiced_stretches,
};

const GERMAN: &str = "Mama malt am Meer. Papa baut ein Boot.";

#[test]
fn espeak_german_closes_the_lips_at_p_b_m_and_opens_them_at_open_vowels() {
    if !common::require_tool("espeak-ng") {
        return;
    }
    let dir = common::scratch("say-espeak-lips");
    let speech = say_with_espeak(GERMAN, Some("de"), &dir).unwrap();
    let (segments, warnings) = speech.timing.visemes();
    assert!(warnings.is_empty(), "{warnings:?}");
    let stream = fap_stream_from_visemes(
        &segments,
        &Coarticulation::default(),
        HighLevel::faplay(),
        None,
        false,
        "t",
    );
    let timeline = Timeline::new(&stream, MaskedPolicy::Hold, false, None);
    let rig = song(Default::default()).unwrap();
    let frame_at =
        |t: f64| timeline.values()[((t * 25.0).round() as usize).min(timeline.frame_count() - 1)];
    let widest = timeline
        .values()
        .iter()
        .map(|v| common::lip_gap(&rig, v))
        .fold(0.0, f32::max);
    let (mut closures, mut vowels) = (0, 0);
    for s in &segments {
        let gap = common::lip_gap(&rig, &frame_at(s.centre()));
        match s.phone.as_str() {
            "p" | "b" | "m" => {
                closures += 1;
                assert!(
                    gap < 0.1 * widest,
                    "{} at {:.3} s: gap {gap} of {widest}",
                    s.phone,
                    s.centre()
                );
            }
            "aa" => {
                vowels += 1;
                assert!(
                    gap > 0.5 * widest,
                    "aa at {:.3} s: gap {gap} of {widest}",
                    s.centre()
                );
            }
            _ => {}
        }
    }
    // Mama malt am Meer (5 m), Papa baut ein Boot (2 p, 2 b).
    assert!(
        closures >= 8 && vowels >= 5,
        "{closures} closures, {vowels} open vowels"
    );
}

#[test]
fn espeak_phones_lie_over_the_sound_they_were_spoken_into() {
    if !common::require_tool("espeak-ng") {
        return;
    }
    let dir = common::scratch("say-espeak-timing");
    let speech = say_with_espeak(GERMAN, Some("de"), &dir).unwrap();
    let Timing::Phones(phones) = &speech.timing else {
        panic!("espeak-ng gives phones");
    };
    let mut reader = hound::WavReader::open(&speech.wav).unwrap();
    let rate = reader.spec().sample_rate;
    let samples: Vec<f32> = reader
        .samples::<i16>()
        .map(|s| s.unwrap() as f32 / 32768.0)
        .collect();
    let voiced = voiced_stretches(&samples, rate);
    // The two sentences are two stretches, each clause filling one.
    assert_eq!(voiced.len(), 2, "{voiced:?}");
    let spoken: Vec<_> = phones.iter().filter(|p| p.label != "pau").collect();
    assert!((spoken[0].start - voiced[0].0).abs() < 1e-9);
    assert!((spoken.last().unwrap().end - voiced[1].1).abs() < 1e-9);
    for p in &spoken {
        let inside = voiced
            .iter()
            .any(|&(a, b)| p.start >= a - 1e-9 && p.end <= b + 1e-9);
        assert!(inside, "{p:?} lies outside {voiced:?}");
    }
    // The first clause ends in the first stretch: "Meer" before the pause, "Papa" after.
    let pause = phones
        .iter()
        .position(|p| p.label == "pau" && p.start > 0.0);
    let after = &phones[pause.expect("a pause between the sentences") + 1];
    assert_eq!(after.label, "p", "{phones:?}");
}

#[test]
fn say_with_espeak_writes_the_stream_and_the_sound_and_says_the_timing_is_approximate() {
    if !common::require_tool("espeak-ng") {
        return;
    }
    let dir = common::scratch("say-espeak-cli");
    let (fap, wav) = (dir.join("de.fap"), dir.join("de.wav"));
    let run = common::faplay()
        .args(["say", GERMAN, "--tts", "espeak-ng", "--voice", "de", "-o"])
        .arg(&fap)
        .arg("--wav")
        .arg(&wav)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("roughly"), "{err}");
    let stream = faplay::fap::read_fap_file(&fap).unwrap();
    assert!(stream.frames.len() > 25, "{} frames", stream.frames.len());
    let wav_seconds = faplay::player::read_wav_info(&wav).unwrap().duration;
    let fap_seconds = stream.frames.len() as f64 / 25.0;
    assert!(
        (fap_seconds - wav_seconds).abs() < 0.5,
        "{fap_seconds} s of FAPs, {wav_seconds} s of sound"
    );
}

#[test]
fn an_unknown_espeak_voice_is_an_error_naming_it() {
    if !common::require_tool("espeak-ng") {
        return;
    }
    let dir = common::scratch("say-espeak-voice");
    let out = dir.join("x.fap");
    let run = common::faplay()
        .args(["say", "hallo", "--tts", "espeak-ng", "--voice", "qqq", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(3), "{err}");
    assert!(err.contains("--voice qqq"), "{err}");
    assert!(!out.exists());
}

#[test]
fn without_espeak_say_says_how_to_install_it_and_exits_2() {
    let dir = common::scratch("say-no-espeak");
    let out = dir.join("x.fap");
    let run = common::faplay()
        .args(["say", "hallo", "--tts", "espeak-ng", "-o"])
        .arg(&out)
        .env("PATH", &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("apt-get install espeak-ng"), "{err}");
    assert!(!out.exists());
}

#[test]
fn without_festival_say_falls_back_to_espeak_and_says_so() {
    if !common::require_tool("espeak-ng") {
        return;
    }
    let dir = common::scratch("say-espeak-fallback");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let espeak = common::which("espeak-ng").unwrap();
    std::os::unix::fs::symlink(espeak, bin.join("espeak-ng")).unwrap();
    let out = dir.join("x.fap");
    let run = common::faplay()
        .args(["say", "hello there", "-o"])
        .arg(&out)
        .env("PATH", &bin)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(
        err.contains("festival is not installed: speaking with espeak-ng"),
        "{err}"
    );
    assert!(out.exists());
}
