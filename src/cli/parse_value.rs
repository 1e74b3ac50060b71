//! Value parsers for clap: sizes, colours, addresses, durations, rates arrive typed.

use std::net::SocketAddr;
use std::time::Duration;

/// A folder that exists (`--assets-root`).
pub fn existing_dir(s: &str) -> Result<std::path::PathBuf, String> {
    let p = std::path::PathBuf::from(s);
    if p.is_dir() {
        Ok(p)
    } else {
        Err(format!("{s:?}: not a folder"))
    }
}

/// An image size in pixels, `WxH`, each side 1..=8192.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

pub fn size(s: &str) -> Result<Size, String> {
    let bad = || format!("{s:?}: expected WxH, e.g. 512x512 (1..=8192 each)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (width, height): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(1..=8192).contains(&width) || !(1..=8192).contains(&height) {
        return Err(bad());
    }
    Ok(Size { width, height })
}

/// `30343b` or `#30343B` → sRGB components in 0..1.
pub fn rgb(s: &str) -> Result<[f32; 3], String> {
    let hex = s.trim().trim_start_matches('#');
    let bad = || format!("{s:?}: expected RRGGBB hex, e.g. 30343b");
    if hex.len() != 6 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let c = |i: usize| {
        u8::from_str_radix(&hex[i..i + 2], 16)
            .map(|v| v as f32 / 255.0)
            .map_err(|_| bad())
    };
    Ok([c(0)?, c(2)?, c(4)?])
}

/// `5000` → 127.0.0.1:5000; `HOST:PORT` as given (listening beyond loopback is explicit).
pub fn address(s: &str) -> Result<SocketAddr, String> {
    faplay::player::parse_listen_addr(s).map_err(|e| match e {
        faplay::player::SocketError::Address { message, .. } => format!("{s:?}: {message}"),
        other => other.to_string(),
    })
}

/// A frame rate: finite and positive.
pub fn fps(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1000.0 => Ok(v),
        _ => Err(format!("{s:?}: expected frames per second in (0, 1000]")),
    }
}

/// A positive number (support radii).
pub fn positive(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

/// Seconds, non-negative and at most a day.
pub fn seconds(s: &str) -> Result<Duration, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=86_400.0).contains(&v) => Ok(Duration::from_secs_f64(v)),
        _ => Err(format!("{s:?}: expected seconds in [0, 86400]")),
    }
}

/// Seconds that may be negative (an offset), at most a day either way.
pub fn offset(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= 86_400.0 => Ok(v),
        _ => Err(format!("{s:?}: expected seconds, e.g. -0.2 or 0.5")),
    }
}

/// A count of at least one.
pub fn count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("{s:?}: expected a whole number, at least 1")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_colours_and_rates_parse_or_say_what_they_expect() {
        assert_eq!(
            size("640x480").unwrap(),
            Size {
                width: 640,
                height: 480
            }
        );
        for bad in ["0x10", "10", "ax3", "9000x10"] {
            assert!(size(bad).unwrap_err().contains("WxH"), "{bad}");
        }
        assert_eq!(rgb("#ff0080").unwrap(), [1.0, 0.0, 128.0 / 255.0]);
        assert!(rgb("fff").is_err() && rgb("zzzzzz").is_err());
        assert_eq!(fps("25").unwrap(), 25.0);
        assert!(fps("0").is_err() && fps("nan").is_err() && fps("-3").is_err());
        assert_eq!(address("5000").unwrap().to_string(), "127.0.0.1:5000");
        assert!(address("no port").is_err());
        assert_eq!(seconds("1.5").unwrap(), Duration::from_millis(1500));
        assert!(seconds("-1").is_err() && count("0").is_err());
    }
}
