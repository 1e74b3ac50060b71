//! A talking head: festival's phones become coarticulated visemes that close the lips at
//! every p b m and open them at open vowels; the video carries the sound, in sync; bad phone
//! files and bad WAVs are clear errors.
use crate::common;

use faplay::fap::{HighLevel, MaskedPolicy, Timeline};
use faplay::rig::song;
use faplay::speech::{Coarticulation, fap_stream_from_visemes, say_with_festival};

#[test]
fn festival_speech_closes_the_lips_at_p_b_m_and_opens_them_at_open_vowels() {
    if !common::require_tool("festival") {
        return;
    }
    let dir = common::scratch("say-lips");
    let speech =
        say_with_festival("Bob met Pam at the park. My mom bought a map.", None, &dir).unwrap();
    let (segments, warnings) = speech.timing.visemes();
    assert!(warnings.is_empty(), "{warnings:?}");
    let options = Coarticulation::default();
    let stream =
        fap_stream_from_visemes(&segments, &options, HighLevel::faplay(), None, false, "t");
    let timeline = Timeline::new(&stream, MaskedPolicy::Hold, false, None);
    let rig = song(Default::default()).unwrap();
    let frame_at =
        |t: f64| timeline.values()[((t * 25.0).round() as usize).min(timeline.frame_count() - 1)];
    let gaps: Vec<f32> = timeline
        .values()
        .iter()
        .map(|v| common::lip_gap(&rig, v))
        .collect();
    let widest = gaps.iter().cloned().fold(0.0, f32::max);
    let (mut closures, mut vowels) = (0, 0);
    for s in &segments {
        let gap = common::lip_gap(&rig, &frame_at(s.centre()));
        let phone = s.phone.to_ascii_lowercase();
        if ["p", "b", "m"].contains(&phone.as_str()) {
            closures += 1;
            assert!(
                gap < 0.1 * widest,
                "{phone} at {:.3} s: gap {gap} of {widest}",
                s.centre()
            );
        }
        if ["aa", "ae"].contains(&phone.as_str()) {
            vowels += 1;
            assert!(
                gap > 0.5 * widest,
                "{phone} at {:.3} s: gap {gap} of {widest}",
                s.centre()
            );
        }
    }
    assert!(
        closures >= 6 && vowels >= 3,
        "{closures} closures, {vowels} open vowels"
    );
}

#[test]
fn say_writes_a_video_whose_sound_lasts_as_long_as_its_pictures() {
    if !(common::require_tool("festival") && common::require_tool("ffmpeg")) {
        return;
    }
    let dir = common::scratch("say-video");
    let (fap, wav, video) = (dir.join("hi.fap"), dir.join("hi.wav"), dir.join("hi.mp4"));
    common::faplay_ok(&[
        "say",
        "Hello, how are you?",
        "-o",
        fap.to_str().unwrap(),
        "--wav",
        wav.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    let probe = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "stream=codec_type,duration",
            "-of",
            "csv=p=0",
        ])
        .arg(&video)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&probe.stdout);
    let duration = |kind: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{kind},"))?.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {kind} stream: {text}"))
    };
    let (v, a) = (duration("video"), duration("audio"));
    assert!(
        (v - a).abs() <= 1.0 / 25.0 + 1e-6,
        "video {v} s, audio {a} s"
    );
    let sound = faplay::player::read_wav_info(&wav).unwrap().duration;
    assert!(
        (v - sound).abs() <= 1.0 / 25.0 + 1e-6,
        "video {v} s, speech {sound} s"
    );
    // The .fap plays back as a stream.
    let s = faplay::fap::read_fap_file(&fap).unwrap();
    assert!(s.frames.len() > 10);
}

#[test]
fn phone_files_and_wavs_that_are_broken_are_errors_naming_the_file_and_line() {
    let dir = common::scratch("say-bad");
    let out = dir.join("o.fap");
    let bad = dir.join("bad.segs");
    std::fs::write(&bad, "#\n0.2 100 pau\nzz 100 b\n").unwrap();
    let (code, _, err) = common::faplay_output(&[
        "say",
        "--phones",
        bad.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("bad.segs:3:"), "{err}");
    let phones = dir.join("ok.segs");
    std::fs::write(&phones, "#\n0.2 100 pau\n0.4 100 aa\n").unwrap();
    let not_wav = dir.join("x.wav");
    std::fs::write(&not_wav, "RIFF? no").unwrap();
    let (code, _, err) = common::faplay_output(&[
        "say",
        "--phones",
        phones.to_str().unwrap(),
        "--audio",
        not_wav.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("x.wav: not a readable WAV"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn text_with_no_word_is_a_usage_error_not_a_festival_crash() {
    let dir = common::scratch("say-empty");
    let out = dir.join("e.fap");
    for text in ["", "  ?! "] {
        let (code, _, err) = common::faplay_output(&["say", text, "-o", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("no word to speak"), "{err}");
    }
}

#[test]
fn an_unknown_phone_is_a_warning_naming_it_and_the_clip_still_plays() {
    let dir = common::scratch("say-unknown");
    let phones = dir.join("u.segs");
    std::fs::write(&phones, "#\n0.2 100 pau\n0.4 100 qq\n0.6 100 aa\n").unwrap();
    let out = dir.join("u.fap");
    let err = common::faplay_ok(&[
        "say",
        "--phones",
        phones.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("warning: unknown phone \"qq\""), "{err}");
    let s = faplay::fap::read_fap_file(&out).unwrap();
    assert_eq!(s.frames.len(), 16, "0.6 s at 25 fps, both ends");
}

#[test]
fn crystals_demo_phones_play_with_an_audio_offset() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    // The shipped Crystal phone file's timings end 0.2 s before its speech does; the offset
    // lays the sound 0.2 s earlier than the face.
    let dir = common::scratch("say-crystal");
    let video = dir.join("demo.mp4");
    common::faplay_ok(&[
        "say",
        "--phones",
        common::repo("tests/fixtures/speech/demoEnglish.txt")
            .to_str()
            .unwrap(),
        "--audio",
        common::repo("tests/fixtures/speech/demoEnglish.wav")
            .to_str()
            .unwrap(),
        "--audio-offset",
        "-0.2",
        "--video",
        video.to_str().unwrap(),
        "--size",
        "48x48",
    ]);
    let text = common::probe_video(&video);
    assert!(text.starts_with("48,48,25/1,"), "{text}");
}

/// A WAV of `seconds` of silence at 16 kHz with one loud click at `click` s.
fn click_wav(path: &std::path::Path, seconds: f64, click: f64) {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 16_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    let at = (click * 16_000.0) as usize;
    for i in 0..(seconds * 16_000.0) as usize {
        // A 2 ms burst: AAC keeps a burst, not a lone sample.
        let s = if (at..at + 32).contains(&i) {
            30_000
        } else {
            0
        };
        w.write_sample(s as i16).unwrap();
    }
    w.finalize().unwrap();
}

#[test]
fn a_click_and_the_jaw_opening_at_the_same_time_stay_within_one_frame_in_the_video() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    let dir = common::scratch("sync-click");
    let (wav, fap, video) = (dir.join("c.wav"), dir.join("j.fap"), dir.join("j.mp4"));
    let click = 0.52;
    click_wav(&wav, 1.2, click);
    // The jaw opens at frame 13 (0.52 s at 25 fps) and stays open.
    let mut text = String::from("2.1 jaw 25 30\n");
    let mut mask = vec!["0"; 68];
    mask[2] = "1";
    for k in 0..30 {
        let jaw = if k >= 13 { 900 } else { 0 };
        text += &format!("{}\n{k} {jaw}\n", mask.join(" "));
    }
    std::fs::write(&fap, text).unwrap();
    common::faplay_ok(&[
        "render",
        fap.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--audio",
        wav.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    let decode = |args: &[&str]| -> Vec<u8> {
        let out = std::process::Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(&video)
            .args(args)
            .arg("-")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let pcm = decode(&["-map", "0:a", "-f", "s16le", "-ac", "1", "-ar", "16000"]);
    let samples: Vec<i16> = pcm
        .chunks_exact(2)
        .map(|b| i16::from_le_bytes([b[0], b[1]]))
        .collect();
    let loudest = (0..samples.len())
        .max_by_key(|&i| samples[i].unsigned_abs())
        .unwrap();
    let heard = loudest as f64 / 16_000.0;
    let gray = decode(&["-map", "0:v", "-f", "rawvideo", "-pix_fmt", "gray"]);
    let frames: Vec<&[u8]> = gray.chunks_exact(64 * 64).collect();
    let differs = |a: &[u8], b: &[u8]| {
        a.iter()
            .zip(b)
            .filter(|(x, y)| x.abs_diff(**y) > 24)
            .count()
    };
    let opened = (1..frames.len())
        .find(|&k| differs(frames[k], frames[0]) > 8)
        .expect("the mouth opens");
    let seen = opened as f64 / 25.0;
    println!("click heard at {heard:.3} s, mouth open from frame {opened} ({seen:.3} s)");
    assert!((heard - click).abs() < 0.03, "the click moved to {heard}");
    assert!(
        (seen - heard).abs() <= 1.0 / 25.0 + 1e-6,
        "open at {seen} s, click at {heard} s"
    );
}

#[test]
fn without_festival_say_says_how_to_install_it_and_exits_2() {
    let dir = common::scratch("say-no-festival");
    let out = dir.join("x.fap");
    // A PATH with nothing on it: festival cannot be found.
    let run = common::faplay()
        .args(["say", "hello", "-o", out.to_str().unwrap()])
        .env("PATH", &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("apt-get install festival festvox-kallpc16k"),
        "{err}"
    );
    assert!(!out.exists());
}
